"""The task graphs shipped in trees/ stay loadable, savable and runnable."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from persistence_faults import content

from cip_bt.data import shipped_trees
from cip_bt.graph import SCHEMA_VERSION, TaskGraph

SHIPPED = list(shipped_trees().values())


def test_box_sorting_ships():
    assert "box-sorting" in [p.name for p in SHIPPED]


@pytest.mark.parametrize("folder", SHIPPED, ids=lambda p: p.name)
def test_shipped_graph_loads_and_saves_with_the_current_schema(folder, tmp_path):
    document = yaml.safe_load((folder / "graph.yaml").read_text())
    # older shipped folders load by migration; saving writes the current schema
    assert document["schema_version"] <= SCHEMA_VERSION
    graph = TaskGraph.load(folder)
    assert graph.name == folder.name and graph.decisions
    # saving it again writes the same structure: the files are in step with the code
    graph.save(tmp_path)
    again = yaml.safe_load((tmp_path / "graph.yaml").read_text())
    assert again["schema_version"] == SCHEMA_VERSION
    for key in ("nodes", "parameters", "revision", "edits"):
        assert again[key] == document[key], key
    # the migration marks each action with the rule its arrays were made with
    migrated = [{**a, "threshold_rule": "eq4-floor"} for a in document["actions"]]
    assert again["actions"] == (migrated if document["schema_version"] < 4 else document["actions"])
    assert content(TaskGraph.load(tmp_path)) == content(graph)


@pytest.mark.slow
@pytest.mark.parametrize("folder", SHIPPED, ids=lambda p: p.name)
def test_shipped_graph_solves_every_condition(folder):
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import execute

    graph = TaskGraph.load(folder)
    with make_world(folder.name, seed=123) as world:
        for condition in world.conditions:
            world.reset(condition, 123)
            run = execute(TaskTree(graph, world.robot), world)
            assert run.success and run.anomaly is None, run.describe()


SCHEMA1 = Path(__file__).parent / "data" / "schema1-box-sorting"


def test_a_schema_1_folder_as_first_shipped_loads_by_migration(tmp_path):
    document = yaml.safe_load((SCHEMA1 / "graph.yaml").read_text())
    assert document["schema_version"] == 1
    graph = TaskGraph.load(SCHEMA1)
    assert sorted(graph.actions) == ["s1A", "s1B", "s2"] and [n.id for n in graph.decisions] == [
        "ds1"
    ]
    graph.save(tmp_path)
    assert content(TaskGraph.load(tmp_path)) == content(graph)


@pytest.mark.slow
def test_a_schema_1_folder_still_sorts_every_box():
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import execute

    graph = TaskGraph.load(SCHEMA1)
    with make_world("box-sorting", seed=123) as world:
        for condition in world.conditions:
            world.reset(condition, 123)
            run = execute(TaskTree(graph, world.robot), world)
            assert run.success and run.anomaly is None, run.describe()
