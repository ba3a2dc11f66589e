"""Unattended shifts on the running belt: under reject-and-continue nothing is lost and
every question is kept; under hold the parts the feeder sends while the robot stands
are lost; the inbox answered, a new shift asks nothing and loses nothing; no command
ever comes after a fired monitor that nothing released."""

from __future__ import annotations

import copy

import pytest

from cip_bt.cli import EXIT_OK, main
from cip_bt.conveyor import run_shift
from cip_bt.conveyor.experiment import copy_graph, policies_for
from cip_bt.inbox import Inbox, load_inbox, save_inbox
from cip_bt.sim import make_world
from cip_bt.teaching import CipSession, ScriptedTeacher
from cip_bt.teaching.later import clear_inbox

pytestmark = pytest.mark.slow

SHIFT = [("wide-light", 11), ("small-heavy", 12), ("wide-heavy", 13)]
AGAIN = [("wide-light", 21), ("wide-heavy", 22), ("small-heavy", 23)]


@pytest.fixture(scope="module")
def taught():
    with make_world("conveyor", seed=0) as world:
        session = CipSession(world, ScriptedTeacher(seed=0), seed=0, task_name="conveyor")
        first = session.teach("wide-light")
        poses = world.scene_object().named_poses()
        yield world, session, first, poses


def test_reject_keeps_every_part_and_after_the_inbox_a_new_shift_asks_nothing(taught, tmp_path):
    world, session, first, poses = taught
    graph, inbox = copy_graph(first), Inbox("conveyor")
    policies = policies_for("reject", poses)
    shift = run_shift(world, graph, schedule=SHIFT, policies=policies, inbox=inbox)
    assert shift.counts == {"sorted": 1, "rejected": 2, "dropped": 0, "lost": 0, "unfinished": 0}
    assert [(o.condition, o.outcome) for o in shift.outcomes] == [
        ("wide-light", "sorted"), ("small-heavy", "rejected"), ("wide-heavy", "rejected")]
    assert shift.safety_events == 0 and shift.held_s == 0 and graph.revision == 1
    kept = inbox.open()
    assert [(q.modality, q.policy, q.context["condition"]) for q in kept] == [
        ("gripper", "reject", "small-heavy"), ("wrench", "reject", "wide-heavy")]
    assert all(len(q.after) > 100 and q.snapshot["seed"] == s for q, (_, s) in
               zip(kept, SHIFT[1:], strict=True))
    save_inbox(inbox, tmp_path)
    graph.save(tmp_path)
    answering = CipSession(world, copy.deepcopy(session.teacher), seed=0, task_name="conveyor")
    answering.resume(graph)
    cleared = clear_inbox(answering, inbox)
    assert len(cleared.answers) == 2 and cleared.demonstrations >= 1 and not inbox.open()
    again = run_shift(world, graph, schedule=AGAIN, policies=policies, inbox=inbox)
    assert again.counts["sorted"] == 3 and again.questions == []
    assert again.safety_events == 0
    # the same inbox answered from its folder, by the command line
    assert main(["inbox", "answer", str(tmp_path), "q2", "refine_auto"]) == EXIT_OK
    assert load_inbox(tmp_path, graph="conveyor").get("q2").status == "answered"


def test_hold_loses_the_parts_the_feeder_sends_while_the_robot_stands(taught):
    world, _, first, poses = taught
    inbox = Inbox("conveyor")
    schedule = [("wide-light", 31), ("small-light", 32), ("wide-light", 33), ("wide-light", 34)]
    shift = run_shift(world, copy_graph(first), schedule=schedule,
                      policies=policies_for("hold", poses), inbox=inbox, operator_s=30.0)
    (question,) = inbox.open()
    assert question.policy == "hold" and len(question.after) == 0
    assert shift.held_s == pytest.approx(30.0)
    # the takts while it stood: the belt did not index, the feeder's parts overflowed
    assert shift.skipped_takts >= 1 and shift.counts["lost"] == shift.skipped_takts
    assert shift.counts["rejected"] == 1  # by the operator's button, through the robot
    assert shift.safety_events == 0  # the operator released it; nothing else moved it
