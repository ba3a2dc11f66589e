"""Tests of saving and loading task graphs."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from cip_bt.graph import TaskGraph
from cip_bt.persistence import GraphFileError, load_graph, save_graph
from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot, tick_until_done


def decisions(graph: TaskGraph, condition: str):
    robot = grasp_robot(graph.action("s1A").model, condition)
    task = TaskTree(graph, robot)
    result = tick_until_done(task, step=robot.step)
    return result.status, result.ticks, [d.to_dict() for d in task.trace]


def test_round_trip_keeps_arrays_structure_and_decisions(extended_graph, tmp_path):
    extended_graph.save(tmp_path / "g")
    loaded = TaskGraph.load(tmp_path / "g")
    assert loaded.revision == extended_graph.revision
    assert [e.summary for e in loaded.edits] == [e.summary for e in extended_graph.edits]
    assert dict(loaded.nodes) == dict(extended_graph.nodes)
    assert list(loaded.actions) == list(extended_graph.actions)
    for name, action in extended_graph.actions.items():
        other = loaded.action(name)
        for key, value in action.model.to_arrays().items():
            assert np.array_equal(other.model.to_arrays()[key], value), (name, key)
        assert other.model.thresholds == action.model.thresholds
    for condition in ("wide", "small"):
        assert decisions(loaded, condition) == decisions(extended_graph, condition)


def test_graph_yaml_is_readable(extended_graph, tmp_path):
    save_graph(extended_graph, tmp_path)
    doc = yaml.safe_load((tmp_path / "graph.yaml").read_text())
    assert doc["schema_version"] == 1
    assert [n["kind"] for n in doc["nodes"]] == ["start", "end", "decision"]
    ds = doc["nodes"][2]
    assert ds["modality"] == "gripper" and ds["split_action"] == "s1"
    assert {a["name"] for a in doc["actions"]} == {"s1A", "s1B", "s2"}
    assert doc["edits"][-1]["kind"] == "extend"
    assert not list(tmp_path.glob(".*.tmp")), "no temporary files are left behind"


def corrupt(folder, change):
    doc = yaml.safe_load((folder / "graph.yaml").read_text())
    change(doc)
    (folder / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(schema_version=99), "schema_version 99 is not known"),
        (
            lambda d: d["nodes"][2].update(kind="junction"),
            r"nodes\[2\].kind: unknown node kind 'junction'",
        ),
        (
            lambda d: d["actions"][0].update(target="ds9"),
            r"actions\[0\].target: dangling node id 'ds9'",
        ),
        (lambda d: d.pop("nodes"), "nodes: missing"),
        (lambda d: d["actions"][1].update(n_steps=3), r"actions\[1\].n_steps: 3 disagrees"),
        (lambda d: d["actions"][2].update(name="s7"), "no arrays for action 's7'"),
        (lambda d: d.update(models_sha256="0" * 64), "do not belong together"),
        (lambda d: d["nodes"][2].update(modality="smell"), "modality must be one of"),
    ],
)
def test_malformed_files_give_clear_errors(extended_graph, tmp_path, change, message):
    save_graph(extended_graph, tmp_path)
    corrupt(tmp_path, change)
    with pytest.raises(GraphFileError, match=message) as info:
        load_graph(tmp_path)
    assert "graph.yaml" in str(info.value) or "models.npz" in str(info.value)


def test_wrong_array_shape_names_the_key(extended_graph, tmp_path):
    save_graph(extended_graph, tmp_path)
    with np.load(tmp_path / "models.npz", allow_pickle=False) as npz:
        arrays = dict(npz)
    arrays["s2/cov"] = arrays["s2/cov"][:, :3, :3]
    np.savez(tmp_path / "models.npz", **arrays)
    corrupt(
        tmp_path,
        lambda d: d.update(
            models_sha256=__import__("hashlib")
            .sha256((tmp_path / "models.npz").read_bytes())
            .hexdigest()
        ),
    )
    with pytest.raises(GraphFileError, match=r"models.npz: action 's2': .*cov"):
        load_graph(tmp_path)


def test_missing_folder_and_files(tmp_path):
    with pytest.raises(GraphFileError, match="no such graph folder"):
        load_graph(tmp_path / "nowhere")
    with pytest.raises(GraphFileError, match="graph.yaml: missing"):
        load_graph(tmp_path)
    (tmp_path / "graph.yaml").write_text("nodes: [unclosed")
    (tmp_path / "models.npz").write_bytes(b"")
    with pytest.raises(GraphFileError, match="not valid YAML"):
        load_graph(tmp_path)


def test_failed_save_keeps_previous_files(extended_graph, s1_model, tmp_path, monkeypatch):
    first = TaskGraph.from_action(s1_model)
    save_graph(first, tmp_path)
    before = (tmp_path / "graph.yaml").read_bytes(), (tmp_path / "models.npz").read_bytes()

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("cip_bt.persistence.os.replace", broken)
    with pytest.raises(OSError, match="disk full"):
        save_graph(extended_graph, tmp_path)
    after = (tmp_path / "graph.yaml").read_bytes(), (tmp_path / "models.npz").read_bytes()
    assert after == before
    assert not list(tmp_path.glob(".*.tmp"))
