"""Saving and loading the graphs beyond the paper's: merge nodes, back edges with retry
limits, decision states on several modalities; schema 3 and the migration of schema 2."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml
from persistence_faults import content
from shapes import SmallObjectRobot

from cip_bt.graph import SCHEMA_VERSION, GraphFileError, TaskGraph
from cip_bt.graph.schema import document_sha256
from cip_bt.task_tree import TaskTree
from cip_bt.testing import FakeRobot, tick_until_done

SCHEMA_2 = Path(__file__).parent / "data" / "schema2-reach"
"""A folder saved by cip_bt before schema 3: start -> s1A -> ds1 -> {s1B, s2}."""


def document(folder: Path) -> dict:
    return yaml.safe_load((folder / "graph.yaml").read_text(encoding="utf-8"))


def write(folder: Path, doc: dict) -> None:
    doc["sha256"] = document_sha256(doc)
    (folder / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


@pytest.fixture()
def shaped(loop_graph, s2_model) -> TaskGraph:
    """The loop graph with a third branch of ds1 on another modality."""
    anomaly = {"action": "s1B", "t_thresh": 3, "t_anomaly": 32, "modality": "wrench"}
    loop_graph.add_branch("ds1", s2_model, anomaly=anomaly)
    return loop_graph


def test_merges_loops_and_modalities_round_trip_exactly(shaped, merge_graph, tmp_path):
    for k, graph in enumerate((shaped, merge_graph)):
        folder = tmp_path / str(k)
        graph.save(folder)
        loaded = TaskGraph.load(folder)
        assert content(loaded) == content(graph)
        assert dict(loaded.nodes) == dict(graph.nodes) and loaded.edits == graph.edits
        assert [a.retries for a in loaded.actions.values()] == [
            a.retries for a in graph.actions.values()
        ]
        text = (folder / "graph.yaml").read_bytes()
        loaded.save(folder)
        assert (folder / "graph.yaml").read_bytes() == text
    doc = document(tmp_path / "0")
    assert doc["schema_version"] == SCHEMA_VERSION == 5
    nodes = {n["id"]: n for n in doc["nodes"]}
    assert nodes["ds1"]["modality"] == "gripper"
    assert nodes["ds1"]["modalities"] == ["gripper", "wrench"]
    assert nodes["m1"] == {
        "id": "m1",
        "kind": "merge",
        **{k: nodes["m1"][k] for k in ("split_action", "split_step", "position")},
    }
    actions = {a["name"]: a for a in doc["actions"]}
    assert actions["s3"]["retries"] == 3 and "retries" not in actions["s1B"]


def test_a_loaded_loop_runs_as_the_saved_one(loop_graph, tmp_path):
    loop_graph.save(tmp_path)
    loaded = TaskGraph.load(tmp_path)
    runs = []
    for graph in (loop_graph, loaded):
        robot = SmallObjectRobot(graph.action("s1AA").model.mean[0], until=None)
        task = TaskTree(graph, robot)
        result = tick_until_done(task, step=robot.step)
        runs.append((result.status, result.ticks, robot.holds, task.retry_limit))
    assert runs[0] == runs[1] and runs[0][3] is not None


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            lambda d: (
                d["nodes"][2].update(kind="merge", modality=None) or d["nodes"][2].pop("modality")
            ),
            r"nodes\[2\]\.kind: a merge node in schema 2",
        ),
        (
            lambda d: d["nodes"][2].update(modalities=["pose", "wrench"]),
            r"nodes\[2\]\.modalities: in schema 2",
        ),
        (lambda d: d["actions"][1].update(retries=2), r"actions\[1\]\.retries: in schema 2"),
    ],
)
def test_schema_2_holds_none_of_the_new_structures(tmp_path, change, message):
    folder = tmp_path / "old"
    shutil.copytree(SCHEMA_2, folder)
    doc = document(folder)
    change(doc)
    write(folder, doc)
    with pytest.raises(GraphFileError, match=message):
        TaskGraph.load(folder)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["nodes"][2].update(modalities=["pose"]), "two or more modalities"),
        (lambda d: d["nodes"][2].update(modalities=["wrench", "pose"]), "begin with modality"),
        (lambda d: d["nodes"][2].update(modalities=["pose", "pose"]), "must be distinct"),
        (lambda d: d["nodes"][2].update(modalities="pose,wrench"), "two or more modalities"),
        (lambda d: d["nodes"][0].update(modalities=["pose", "wrench"]), "a start node has none"),
        (lambda d: d["actions"][1].update(retries=0), r"retries: expected an integer >= 1"),
        (lambda d: d["actions"][1].update(retries=True), r"retries: expected an integer"),
        (lambda d: d["actions"][1].update(retries=2), "leads to the end node"),
    ],
)
def test_schema_3_fields_are_read_strictly(tmp_path, change, message):
    folder = tmp_path / "new"
    TaskGraph.load(SCHEMA_2).save(folder)
    doc = document(folder)
    change(doc)
    write(folder, doc)
    with pytest.raises(GraphFileError, match=message):
        TaskGraph.load(folder)


def test_schema_2_folders_load_run_unchanged_and_migrate_by_a_save(tmp_path):
    assert document(SCHEMA_2)["schema_version"] == 2
    old = TaskGraph.load(SCHEMA_2)
    folder = tmp_path / "migrated"
    shutil.copytree(SCHEMA_2, folder)
    TaskGraph.load(folder).save(folder)  # the migration
    doc = document(folder)
    assert doc["schema_version"] == 5
    assert {a["threshold_rule"] for a in doc["actions"]} == {"eq4-floor"}
    assert sorted(p.name for p in folder.iterdir()) == ["graph.yaml", doc["models_file"]]
    migrated = TaskGraph.load(folder)
    assert content(migrated) == content(old)
    assert dict(migrated.nodes) == dict(old.nodes) and migrated.edits == old.edits
    runs = []
    for graph in (old, migrated):
        robot = FakeRobot(initial=graph.action("s1A").model.mean[0])
        robot.deviate("x", 0.003, start=20)
        task = TaskTree(graph, robot)
        result = tick_until_done(task, step=robot.step)
        runs.append((result.status, result.ticks, [d.to_dict() for d in task.trace]))
    assert runs[0] == runs[1]
