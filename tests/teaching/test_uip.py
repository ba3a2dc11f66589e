"""UIP's decision states: where the user pressed, and the modality they decide on."""

from __future__ import annotations

import pytest
from py_trees.common import Status

from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.uip import decision_modality, modality_differences
from cip_bt.testing import SMALL_FROM, grasp_robot, tick_until_done


def branch_from(first: ActionModel, step: int, *, small: bool) -> ActionModel:
    """A new action demonstrated from ``step``: the first action's rest, fingers on a small
    object from SMALL_FROM when ``small``."""
    trials = [t[step:].copy() for t in first.trials]
    if small:
        for t in trials:
            t[max(SMALL_FROM - step, 0) :, 13] = 0.025
    return ActionModel.fit(trials)


def test_modality_differences_in_resolution_units(s1_model):
    tail = s1_model.split(150)[1]
    small = branch_from(s1_model, 150, small=True)
    differences = modality_differences([tail, small])
    # fingers 1.5-2 cm apart at the first step: tens of millimetre floors, over sqrt(2)
    assert differences["gripper"] > 5.0
    assert differences["gripper"] > differences["pose"]
    assert decision_modality([tail, small]) == "gripper"
    with pytest.raises(ValueError, match="at least two branches"):
        modality_differences([tail])


@pytest.mark.parametrize(("press", "sensed"), [(140, True), (60, False)])
def test_a_press_before_the_robot_can_sense_makes_a_blind_decision(s1_model, press, sensed):
    graph = TaskGraph.from_action(s1_model, task_name="uip")
    tail = s1_model.split(press)[1]
    new = branch_from(s1_model, press, small=True)
    modality = decision_modality([tail, new])
    decision = graph.split("s1", press, modality=modality)
    graph.add_action(decision, new)
    assert graph.nodes[decision].split_step == press
    outcomes = {}
    for condition in ("wide", "small"):
        robot = grasp_robot(s1_model, condition)
        task = TaskTree(graph, robot)
        result = tick_until_done(task, step=robot.step)
        outcomes[condition] = (result.status, [d.chosen for d in task.trace])
    if sensed:  # pressed after the fingers closed: the decision sees the width
        assert modality == "gripper"
        assert outcomes == {
            "wide": (Status.SUCCESS, ["s1B"]),
            "small": (Status.SUCCESS, ["s2"]),
        }
    else:  # pressed long before: both conditions look alike, one branch for both
        chosen = {tuple(path) for _, path in outcomes.values()}
        assert len(chosen) == 1
        assert Status.FAILURE in {status for status, _ in outcomes.values()}


def _at_tick(tick):
    """A user who presses at one tick of the execution, whatever they see."""
    seen = []

    def presses(world):
        seen.append(len(seen))
        return seen[-1] >= tick

    return presses


@pytest.mark.slow
def test_a_press_at_any_tick_splits_the_action_running_there():
    from cip_bt.sim import make_world
    from cip_bt.teaching import ScriptedTeacher
    from cip_bt.teaching.uip import UipSession

    with make_world("reorientation", seed=3) as world:
        session = UipSession(world, ScriptedTeacher(seed=3), seed=3)
        session.teach("aligned")
        sensed = session.sense("rotated", seed=77)
        assert sensed is not None and sensed.action == "s1" and sensed.modality == "gripper"
        assert len(sensed.position) == 3
        first = session.press("rotated", _at_tick(sensed.tick + 20), seed=77)
        assert (first.action, first.tick) == ("s1", sensed.tick + 20)
        assert first.step == first.tick  # in the first action a tick is a step
        assert (
            first.modality == "gripper"
            and session.graph.nodes[first.decision].split_step == first.step
        )
        # later in the rotated run the robot is in the branch the decision chose: its split
        second = session.press("rotated", _at_tick(first.tick + 100), seed=78)
        assert second.action in ("s1B", "s2") and second.action != first.action
        assert len(session.graph.decisions) == 2
        assert session.graph.nodes[second.decision].split_action == second.action
        # a user whose cue never comes does not press: the graph stays as it was
        revision = session.graph.revision
        assert session.press("aligned", lambda world: False) is None
        assert session.graph.revision == revision
        # checks and evaluations are not monitored: the scene alone judges them
        (check,) = [session.check("aligned")]
        assert check.anomaly is None
