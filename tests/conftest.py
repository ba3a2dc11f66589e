"""Shared fixtures: the synthetic two-branch grasp task of :func:`cip_bt.testing.grasp_task`,
a fake robot at its start, and models fitted on a synthetic grasp-and-lift demonstration.

Condition "wide": the object is as wide as in the first demonstration.
Condition "small": a small object; the fingers close further, which the gripper senses.
"""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.graph import TaskGraph
from cip_bt.learning import ActionModel, synthetic
from cip_bt.testing import FakeRobot, grasp_task


@pytest.fixture(scope="session")
def taught():
    """The task as taught once per test session (the fixtures below hand out parts)."""
    return grasp_task(seed=0)


@pytest.fixture(scope="session")
def s1_model(taught):
    """The first action, encoded from a demonstration and a repetition (wide object)."""
    return taught.first


@pytest.fixture(scope="session")
def small_anomaly(taught):
    """The anomaly record of s1 executed on the small object."""
    return taught.anomaly


@pytest.fixture(scope="session")
def s2_model(taught):
    """The new action for the small object, from t_alpha on (Eq. 5)."""
    return taught.new


@pytest.fixture()
def robot(s1_model) -> FakeRobot:
    """A fresh :class:`FakeRobot` at the first mean sample of s1, for each test (the
    robot of the status-transition tables, tests/status_table.py)."""
    return FakeRobot(initial=s1_model.mean[0])


@pytest.fixture()
def extended_graph(s1_model, small_anomaly, s2_model) -> TaskGraph:
    """A fresh start -> s1A -> ds1 -> {s1B, s2} -> end for each test."""
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    graph.extend("s1", small_anomaly, s2_model)
    return graph


@pytest.fixture()
def loop_graph(s1_model, small_anomaly, s2_model) -> TaskGraph:
    """start -> s1AA -> m1 -> s1AB -> ds1 -> {s1B, s3 -> back to m1}, fresh per test
    (see tests/shapes.py)."""
    from shapes import loop_graph

    return loop_graph(s1_model, small_anomaly, s2_model)


@pytest.fixture()
def merge_graph(s1_model, small_anomaly, s2_model) -> TaskGraph:
    """start -> s1A -> ds1 -> {s1BA, s4} -> m1 -> s1BB -> end, fresh per test."""
    from shapes import merge_graph

    return merge_graph(s1_model, small_anomaly, s2_model)


# Models fitted on synthetic demonstrations, once per test session (learning, evaluation).


@pytest.fixture(scope="session")
def lift_trials() -> tuple[np.ndarray, np.ndarray]:
    """A grasp-and-lift demonstration (0.5 kg) and its robot repetition."""
    return synthetic.demonstration_and_repetition(synthetic.grasp_and_lift, seed=0)


@pytest.fixture(scope="session")
def lift_model(lift_trials) -> ActionModel:
    """The model of the grasp-and-lift action; tests must not modify it."""
    return ActionModel.fit(list(lift_trials))


@pytest.fixture(scope="session")
def coarse_model(lift_trials) -> ActionModel:
    """The same action as one Gaussian (one component per five seconds of a six-second
    action): the mean is a straight line in time through the grasp, so the trials set
    the gripper threshold rather than its floor."""
    return ActionModel.fit(list(lift_trials), components_per_second=1 / 5)
