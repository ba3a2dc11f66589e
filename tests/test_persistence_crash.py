"""A save killed at any instant leaves the old graph or the new one, never a mix.

Run with ``-s`` to see the counts, e.g.
``.venv/bin/python -m pytest -s -p no:xdist -m slow tests/test_persistence_crash.py``.
"""

from __future__ import annotations

import shutil

import pytest
from persistence_faults import cut_at_every_step, kill_during_save, load_while_saving

from cip_bt.data import TREES_DIR
from cip_bt.graph import TaskGraph

TREES = TREES_DIR


@pytest.fixture()
def first_graph(s1_model) -> TaskGraph:
    return TaskGraph.from_action(s1_model, task_name="grasp")


def test_a_save_cut_before_any_step_leaves_the_old_or_the_new_graph(
    first_graph, extended_graph, tmp_path
):
    first_graph.save(tmp_path / "old")
    report = cut_at_every_step(tmp_path / "old", extended_graph, tmp_path)
    print(
        f"\ncut at every step: {report.kills} cuts, {report.losses} losses "
        f"({report.old} old, {report.new} new)"
    )
    assert report.losses == 0, report.failures
    # every step of the save was cut once, on both sides of the rename of graph.yaml
    assert report.kills >= 5 and report.old >= 4 and report.new >= 1


def test_a_schema_1_folder_cut_during_its_migration_stays_loadable(extended_graph, tmp_path):
    old = tmp_path / "box-sorting"
    shutil.copytree(TREES / "box-sorting", old)
    report = cut_at_every_step(old, extended_graph, tmp_path)
    assert report.losses == 0, report.failures
    assert report.old >= 4 and report.new >= 1


@pytest.mark.slow
def test_kills_at_random_instants_of_slow_saves_lose_nothing(first_graph, extended_graph, tmp_path):
    report = kill_during_save((first_graph, extended_graph), tmp_path, kills=60, seed=0)
    print("\n" + report.describe())
    assert report.kills == 60
    assert report.losses == 0, report.failures
    assert report.old + report.new == report.kills


def test_loads_during_saves_of_another_process_see_one_whole_graph(
    first_graph, extended_graph, tmp_path
):
    loads, failures = load_while_saving((first_graph, extended_graph), tmp_path, saves=20)
    print(f"\nloads while saving: {loads} loads, {len(failures)} failures")
    assert loads > 0 and failures == []
