"""Shared fixtures of the BehaviorTree.CPP tests: the shipped box-sorting graph."""

from __future__ import annotations

import pytest

from cip_bt.data import shipped_tree
from cip_bt.graph import TaskGraph


@pytest.fixture()
def box_graph() -> TaskGraph:
    """The shipped box-sorting graph: start -> s1A -> ds1 (gripper) -> {s1B, s2} -> end."""
    return TaskGraph.load(shipped_tree("box-sorting"))


@pytest.fixture()
def wide_graph(s1_model, s2_model) -> TaskGraph:
    """A graph whose decision state has seven branches (BT.CPP switches take six)."""
    graph = TaskGraph.from_action(s1_model, task_name="wide")
    decision = graph.split("s1", 150, modality="gripper")
    for _ in range(6):
        graph.add_action(decision, s2_model)
    return graph


@pytest.fixture()
def single_graph(s1_model) -> TaskGraph:
    """A graph whose decision state has a single branch."""
    graph = TaskGraph.from_action(s1_model, task_name="single")
    graph.split("s1", 150, modality="pose")
    return graph
