"""A kept question: what a recorded run gives it, and what the current graph makes of
it (replayed through the graph as edited since): still unknown, covered, or refused."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ask, pushed

from cip_bt.errors import InboxError
from cip_bt.graph import TaskGraph
from cip_bt.inbox import Inbox, ReplayRobot, group_questions, replay
from cip_bt.testing import grasp_robot


@pytest.fixture()
def graph(s1_model):
    return TaskGraph.from_action(s1_model, task_name="grasp")


def test_a_question_keeps_the_run_up_to_the_anomaly(graph, s1_model):
    inbox = Inbox("grasp")
    question = ask(inbox, graph, pushed(s1_model), part=3)
    assert question is inbox.get("q1") and inbox.open() == [question]
    assert (question.action, question.modality, question.t_thresh, question.t_anomaly) == (
        "s1", "wrench", 50, 79)
    assert question.samples.shape == (80, 15) and question.action_start == 0
    assert question.revision == graph.revision and question.policy == "hold"
    assert question.snapshot == {"tick": 79} and question.context == {"part": 3}
    assert question.after.shape == (0, 15)
    # D/epsilon per step: over 1 in wrench for the last e steps, as the monitor saw
    wrench = question.ratio_series[:, 1]
    assert np.all(wrench[50:] > 1.0) and np.all(wrench[:50] <= 1.0)
    assert question.ratio_series[-1] == pytest.approx(list(question.ratios.values()))
    np.testing.assert_array_equal(question.anomaly().measurements, question.samples)
    assert ask(inbox, graph, grasp_robot(s1_model, "wide")) is None  # no anomaly


def test_replayed_on_its_own_graph_it_stands_unchanged(graph, s1_model):
    question = ask(Inbox("grasp"), graph, pushed(s1_model))
    found = replay(graph, question)
    assert found.still_unknown and found.refusal() is None and found.passes == 1
    anomaly = found.anomaly()
    assert (anomaly.action, anomaly.t_thresh, anomaly.t_anomaly, anomaly.t_alpha) == (
        question.action, question.t_thresh, question.t_anomaly, question.t_alpha)
    np.testing.assert_array_equal(anomaly.measurements, question.samples)


def test_after_a_split_it_is_asked_of_the_part_the_step_is_in(extended_graph, s1_model):
    inbox = Inbox("grasp")
    original = TaskGraph.from_action(s1_model, task_name="grasp")
    early = ask(inbox, original, pushed(s1_model))            # step 79: before the split
    late = ask(inbox, original, pushed(s1_model, start=200))  # step 229: after it
    t = extended_graph.nodes["ds1"].split_step
    assert early.t_anomaly < t < late.t_thresh
    head = replay(extended_graph, early).anomaly()
    assert (head.action, head.t_anomaly) == ("s1A", early.t_anomaly)
    tail = replay(extended_graph, late).anomaly()
    # s1B starts in the tick s1A measures its last step (t - 1) in, as the tree runs it
    assert (tail.action, tail.t_thresh, tail.t_anomaly) == (
        "s1B", late.t_thresh - (t - 1), late.t_anomaly - (t - 1))
    np.testing.assert_array_equal(tail.measurements, late.samples[t - 1 :])


def test_a_situation_the_graph_now_knows_is_refused(extended_graph, s1_model):
    original = TaskGraph.from_action(s1_model, task_name="grasp")
    small = ask(Inbox("grasp"), original, grasp_robot(s1_model, "small"))
    assert small.modality == "gripper"
    found = replay(extended_graph, small)  # the extension taught the small object
    assert not found.still_unknown
    with pytest.raises(InboxError, match="q1 is no longer unknown: replayed on revision 2"):
        found.anomaly()


def test_refined_with_its_own_completion_the_graph_knows_it(graph, s1_model):
    question = ask(Inbox("grasp"), graph, pushed(s1_model))
    rest = pushed(s1_model)
    rest.t = question.t_anomaly + 1
    completion = []
    for step in range(question.t_anomaly + 1, s1_model.n_steps):
        rest.command(s1_model.mean[step])
        completion.append(rest.measure())
        rest.step()
    graph.refine("s1", np.vstack([question.samples, completion]))
    assert "no longer unknown" in replay(graph, question).refusal()


def test_questions_of_one_situation_are_grouped(graph, s1_model):
    inbox = Inbox("grasp")
    a = ask(inbox, graph, pushed(s1_model, -30.0))
    b = ask(inbox, graph, pushed(s1_model, -30.5, start=52))
    c = ask(inbox, graph, pushed(s1_model, +30.0))  # pulled up, not down: another one
    d = ask(inbox, graph, grasp_robot(s1_model, "small"))  # the gripper: another one
    grouping = group_questions(graph, inbox.open())
    assert [g.ids for g in grouping.groups] == [[a.id, b.id], [c.id], [d.id]]
    assert grouping.refused == ()


def test_the_replay_robot_measures_the_samples_and_follows_nothing():
    samples = np.arange(30.0).reshape(2, 15)
    robot = ReplayRobot(samples)
    robot.command(samples[1] * 0)
    assert robot.measure()[0] == 0.0 and robot.commands == 1
    robot.step()
    assert robot.measure()[0] == 15.0


def test_under_a_policy_the_question_keeps_what_the_robot_did_after(graph, s1_model):
    from py_trees.common import Status

    from cip_bt.inbox import QuestionKeeper
    from cip_bt.policies import NamedPose, TaskPolicies
    from cip_bt.task_tree import TaskTree

    robot = pushed(s1_model)
    chosen = TaskPolicies(default="reject", poses={"reject": NamedPose((0.3, 0.2, 0.15))})
    inbox = Inbox("grasp")
    with TaskTree(graph, robot, policies=chosen) as tree:
        keeper = QuestionKeeper(inbox, tree)
        keeper.begin()
        while tree.status in (Status.RUNNING, Status.INVALID) and robot.t < 2000:
            tree.tick_once()
            keeper.after_tick()
            robot.step()
        question = keeper.finish()
    assert question.policy == "reject" and question.samples.shape == (80, 15)
    assert len(question.after) == len(tree.policy.measurements) > 100
    np.testing.assert_allclose(question.after[-1, :7], s1_model.mean[0, :7], atol=1e-9)
