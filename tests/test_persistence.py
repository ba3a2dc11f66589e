"""Tests of saving and loading task graphs: layout, strict loading, atomic saves, schema 1."""

from __future__ import annotations

import hashlib
import io
import shutil
import warnings
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from persistence_faults import content

from cip_bt.graph import (
    SCHEMA_VERSION,
    Edit,
    GraphError,
    GraphFileError,
    GraphFileWarning,
    TaskGraph,
    saved_files,
)
from cip_bt.graph.archive import write_arrays
from cip_bt.graph.schema import document_sha256
from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot, tick_until_done

# box-sorting as first shipped: schema 1, graph.yaml + models.npz
SCHEMA1 = Path(__file__).parent / "data" / "schema1-box-sorting"


def decisions(graph: TaskGraph, condition: str):
    robot = grasp_robot(graph.action("s1A").model, condition)
    task = TaskTree(graph, robot)
    result = tick_until_done(task, step=robot.step)
    return result.status, result.ticks, [d.to_dict() for d in task.trace]


def document(folder: Path) -> dict:
    return yaml.safe_load((folder / "graph.yaml").read_text(encoding="utf-8"))


def write(folder: Path, doc: dict, *, restamp: bool = True) -> None:
    """Write ``doc`` as graph.yaml; with ``restamp`` its sha256 matches the new content."""
    if restamp and "sha256" in doc:
        try:
            doc["sha256"] = document_sha256(doc)
        except ValueError:  # NaN or inf: the loader refuses the field before the checksum
            pass
    (folder / "graph.yaml").write_text(
        yaml.safe_dump(doc, sort_keys=False, allow_unicode=True), encoding="utf-8"
    )


def corrupt(folder: Path, change, *, restamp: bool = True) -> None:
    doc = document(folder)
    change(doc)
    write(folder, doc, restamp=restamp)


def replace_arrays(folder: Path, models: bytes) -> None:
    """Swap in another arrays file and make graph.yaml name it, checksums matching."""
    doc = document(folder)
    (folder / doc["models_file"]).unlink()
    digest = hashlib.sha256(models).hexdigest()
    doc.update(models_file=f"models-{digest[:16]}.npz", models_sha256=digest)
    (folder / doc["models_file"]).write_bytes(models)
    write(folder, doc)


def arrays_of(folder: Path) -> dict[str, np.ndarray]:
    with np.load(folder / document(folder)["models_file"], allow_pickle=False) as npz:
        return dict(npz)


def test_round_trip_keeps_arrays_structure_and_decisions(extended_graph, tmp_path):
    extended_graph.save(tmp_path / "g")
    loaded = TaskGraph.load(tmp_path / "g")
    assert loaded.revision == extended_graph.revision
    assert loaded.edits == extended_graph.edits
    assert dict(loaded.nodes) == dict(extended_graph.nodes)
    assert list(loaded.actions) == list(extended_graph.actions)
    for name, action in extended_graph.actions.items():
        other = loaded.action(name)
        for key, value in action.model.to_arrays().items():
            assert np.array_equal(other.model.to_arrays()[key], value), (name, key)
        assert np.array_equal(other.model.whitening, action.model.whitening)
        assert other.model.thresholds == action.model.thresholds
    assert content(loaded) == content(extended_graph)
    for condition in ("wide", "small"):
        assert decisions(loaded, condition) == decisions(extended_graph, condition)


def test_the_folder_holds_the_manifest_and_the_arrays_file_it_names(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    doc = document(tmp_path)
    assert doc["schema_version"] == SCHEMA_VERSION == 5
    models = (tmp_path / doc["models_file"]).read_bytes()
    assert doc["models_sha256"] == hashlib.sha256(models).hexdigest()
    assert doc["models_file"] == f"models-{doc['models_sha256'][:16]}.npz"
    assert doc["sha256"] == document_sha256(doc)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["graph.yaml", doc["models_file"]]
    assert [n["kind"] for n in doc["nodes"]] == ["start", "end", "decision"]
    ds = doc["nodes"][2]
    assert ds["modality"] == "gripper" and ds["split_action"] == "s1"
    assert {a["name"] for a in doc["actions"]} == {"s1A", "s1B", "s2"}
    assert doc["edits"][-1]["kind"] == "extend"
    with np.load(tmp_path / doc["models_file"], allow_pickle=False) as npz:
        assert "s2/mean" in npz.files  # a standard .npz


def test_saving_is_deterministic_and_replaces_older_arrays_files(
    extended_graph, s1_model, tmp_path
):
    TaskGraph.from_action(s1_model).save(tmp_path / "a")
    first = document(tmp_path / "a")["models_file"]
    extended_graph.save(tmp_path / "a")
    extended_graph.save(tmp_path / "b")
    files = {p.name: p.read_bytes() for p in (tmp_path / "a").iterdir()}
    assert files == {p.name: p.read_bytes() for p in (tmp_path / "b").iterdir()}
    assert first not in files and len(files) == 2


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.update(schema_version=99), "schema_version 99 is not known"),
        (lambda d: d.update(schema_version="2"), r"schema_version: expected an integer"),
        (
            lambda d: d["nodes"][2].update(kind="junction"),
            r"nodes\[2\]\.kind: unknown node kind 'junction'",
        ),
        (
            lambda d: d["actions"][0].update(target="ds9"),
            r"actions\[0\]\.target: dangling node id 'ds9'",
        ),
        (lambda d: d.pop("nodes"), "graph.yaml: nodes: missing"),
        (lambda d: d["actions"][1].update(n_steps=3), r"actions\[1\]\.n_steps: 3 disagrees"),
        (
            lambda d: d["actions"][1]["thresholds"].update(pose=9.0),
            r"actions\[1\]\.thresholds: .*disagrees",
        ),
        (lambda d: d["actions"][2].update(name="s7"), "no arrays for action 's7'"),
        (lambda d: d.update(models_sha256="0" * 64), "models_file: .* is not models-"),
        (
            lambda d: d["nodes"][2].update(modality="smell"),
            r"nodes\[2\]\.modality: unknown modality 'smell' \(expected one of pose",
        ),
        (lambda d: d["nodes"][2].update(modality=["pose"]), r"nodes\[2\]\.modality: unknown"),
        (
            lambda d: d["nodes"][2].update(split_step="x"),
            r"nodes\[2\]\.split_step: expected an integer, got str 'x'",
        ),
        (lambda d: d["nodes"][2].update(split_step=True), r"nodes\[2\]\.split_step: expected an"),
        (lambda d: d["nodes"][2].update(split_step=0), r"nodes\[2\]\.split_step: .*>= 1, got 0"),
        (lambda d: d["nodes"][2].pop("split_step"), r"nodes\[2\]\.split_step: missing"),
        (
            lambda d: d["nodes"][2].update(split_step=d["nodes"][2]["split_step"] - 1),
            "decision state 'ds1' has split_step .* fewer than the .* steps of its incoming",
        ),
        (
            lambda d: d["nodes"][2].update(position=["abc", 0, 0]),
            r"nodes\[2\]\.position\[0\]: expected a finite number, got str 'abc'",
        ),
        (
            lambda d: d["nodes"][2].update(position=[0.1, float("nan"), 0]),
            r"nodes\[2\]\.position\[1\]: expected a finite number, got float nan",
        ),
        (lambda d: d["nodes"][2].update(position=[0.1, 0.2]), r"nodes\[2\]\.position: expected"),
        (lambda d: d["nodes"][0].update(modality="pose"), r"nodes\[0\]\.modality: a start node"),
        (
            lambda d: d["actions"][0].update(origin="bogus"),
            r"actions\[0\]\.origin: unknown origin 'bogus' \(expected one of demonstration",
        ),
        (
            lambda d: d["parameters"].update(c8nsecutive=30.0),
            r"parameters\.c8nsecutive: unknown key \(expected consecutive, alpha\)",
        ),
        (lambda d: d["parameters"].pop("alpha"), r"parameters\.alpha: missing"),
        (lambda d: d["parameters"].update(alpha=1.5), r"parameters\.alpha must be in \(0, 1\)"),
        (lambda d: d.update(colour="red"), r"graph.yaml: colour: unknown key \(expected"),
        (lambda d: d["nodes"][1].update(size=3), r"nodes\[1\]\.size: unknown key"),
        (lambda d: d["actions"][2].update(speed=1), r"actions\[2\]\.speed: unknown key"),
        (
            lambda d: d["actions"][2]["thresholds"].update(vision=3.0),
            r"actions\[2\]\.thresholds\.vision: unknown key",
        ),
        (lambda d: d["edits"][0].update(when="now"), r"edits\[0\]\.when: unknown key"),
        (lambda d: d["edits"][0].update(kind="undo"), r"edits\[0\]\.kind: unknown edit kind"),
        (lambda d: d["edits"][1].update(revision=1), r"edits\[1\]\.revision must be in \(1, 2\]"),
        (lambda d: d["edits"][1].update(details=[1]), r"edits\[1\]\.details: expected a mapping"),
        (
            lambda d: d["edits"][1]["anomaly"]["ratios"].update(pose=float("inf")),
            r"edits\[1\]\.anomaly\['ratios'\]\['pose'\]: inf is not finite",
        ),
        (lambda d: d.update(revision=-1), r"revision: expected an integer >= 0, got -1"),
        (lambda d: d.update(name=7), r"graph.yaml: name: expected a string, got int 7"),
    ],
)
def test_malformed_files_give_clear_errors(extended_graph, tmp_path, change, message):
    extended_graph.save(tmp_path)
    corrupt(tmp_path, change)
    with pytest.raises(GraphFileError, match=message) as info:
        TaskGraph.load(tmp_path)
    text = str(info.value)
    assert "graph.yaml" in text or ".npz" in text
    assert "\n" not in text


def test_an_edited_file_is_refused_and_a_hand_edit_accepted_without_its_checksum(
    extended_graph, tmp_path
):
    extended_graph.save(tmp_path)
    corrupt(tmp_path, lambda d: d.update(name="renamed"), restamp=False)
    with pytest.raises(GraphFileError, match=r"graph.yaml: sha256: .*delete the sha256 line"):
        TaskGraph.load(tmp_path)
    corrupt(tmp_path, lambda d: d.pop("sha256"), restamp=False)
    with pytest.warns(GraphFileWarning, match="no sha256 line; loaded as edited by hand"):
        graph = TaskGraph.load(tmp_path)
    assert graph.name == "renamed"
    graph.save(tmp_path)  # checksummed again
    assert document(tmp_path)["sha256"] == document_sha256(document(tmp_path))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert TaskGraph.load(tmp_path).name == "renamed"


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            b"schema_version: 2\nname: \xff\xfe\n",
            r"graph.yaml: not UTF-8 text \(byte 24: invalid start byte\)",
        ),
        (b"nodes: [unclosed", r"graph.yaml: line 1, column 17: not valid YAML: expected ','"),
        (b"a: &x 1\nb: *x\n", "aliases .* are not allowed"),
        (b"a: 1\na: 2\n", "duplicate key 'a'"),
        (b"<<: {a: 1}\n", r"merge keys \(<<\) are not allowed"),
        (b"- 1\n- 2\n", "expected a mapping at the top level"),
        (b"schema_version: 2\n", "sha256: missing|name: missing"),
        (b"name: x\n", "schema_version: missing"),
        (b"\x00", "not valid YAML"),
    ],
)
def test_undecodable_documents_give_clear_errors(extended_graph, tmp_path, data, message):
    extended_graph.save(tmp_path)
    (tmp_path / "graph.yaml").write_bytes(data)
    with pytest.raises(GraphFileError, match=message) as info:
        TaskGraph.load(tmp_path)
    assert "\n" not in str(info.value)


def _members(folder: Path) -> dict[str, bytes]:
    doc = document(folder)
    with zipfile.ZipFile(folder / doc["models_file"]) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def _zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def _npy(value) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, value, allow_pickle=True)
    return buffer.getvalue()


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda m, a: b"not a zip archive", r"\.npz: not a readable \.npz archive"),
        (lambda m, a: m[: len(m) // 2], r"\.npz: not a readable \.npz archive"),
        (
            lambda m, a: m[:200] + bytes([m[200] ^ 0x10]) + m[201:],
            r"\.npz: array 's1A/[a-z_]+': cannot be read \((BadZipFile|error)",
        ),
        (lambda m, a: _zip({**a, "s2/cov.npy": a["s2/cov.npy"][:-8]}), r"array 's2/cov': cannot"),
        (
            lambda m, a: _zip({**a, "s2/mean.npy": _npy(np.array([object()]))}),
            r"array 's2/mean': cannot be read \(ValueError: dtype object",
        ),
        (
            lambda m, a: _zip({**a, "s2/seed.npy": _npy(np.float32(0.0))}),
            r"array 's2/seed': cannot be read \(ValueError: dtype float32",
        ),
        (
            lambda m, a: _zip({**a, "s2/seed.npy": _npy(np.float64(0.0))}),
            r"action 's2': .*seed must be an int",
        ),
        (
            lambda m, a: _zip({**a, "s2/version.npy": _npy(np.int32(1))}),
            r"array s2/version: int32 \(\), expected int64 \(\)",
        ),
        (lambda m, a: _zip({**a, "s2/extra.npy": _npy(np.zeros(3))}), r"array s2/extra: unknown"),
        (lambda m, a: _zip({**a, "s9/mean.npy": _npy(np.zeros(3))}), r"arrays s9/\*: no action"),
        (lambda m, a: _zip({**a, "s2/mean": a["s2/mean.npy"]}), "not an .npy member"),
        (
            lambda m, a: _zip({k: v for k, v in a.items() if k != "s1B/cov.npy"}),
            r"action 's1B': arrays is missing key 'cov'",
        ),
        (
            lambda m, a: _zip({**a, "s2/cov.npy": _npy(np.full((3, 15, 15), np.nan))}),
            r"action 's2': arrays\['cov'\] must have shape",
        ),
    ],
)
def test_corrupt_arrays_with_matching_checksums_give_clear_errors(
    extended_graph, tmp_path, damage, message
):
    extended_graph.save(tmp_path)
    models = (tmp_path / document(tmp_path)["models_file"]).read_bytes()
    replace_arrays(tmp_path, damage(models, _members(tmp_path)))
    with pytest.raises(GraphFileError, match=message) as info:
        TaskGraph.load(tmp_path)
    assert ".npz" in str(info.value) and "\n" not in str(info.value)


def test_wrong_array_shape_names_the_key(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    arrays = arrays_of(tmp_path)
    arrays["s2/cov"] = arrays["s2/cov"][:, :3, :3]
    replace_arrays(tmp_path, write_arrays(arrays))
    with pytest.raises(GraphFileError, match=r"models-[0-9a-f]{16}\.npz: action 's2': .*cov"):
        TaskGraph.load(tmp_path)


def test_arrays_that_do_not_belong_to_the_document_are_refused(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    doc = document(tmp_path)
    path = tmp_path / doc["models_file"]
    path.write_bytes(path.read_bytes() + b"\0")
    with pytest.raises(GraphFileError, match="checksum differs .* do not belong together"):
        TaskGraph.load(tmp_path)
    path.unlink()
    with pytest.raises(GraphFileError, match=r"\.npz: missing \(graph.yaml names it"):
        TaskGraph.load(tmp_path)


def test_missing_folder_and_files(tmp_path):
    with pytest.raises(GraphFileError, match="no such graph folder"):
        TaskGraph.load(tmp_path / "nowhere")
    with pytest.raises(GraphFileError, match="graph.yaml: missing"):
        TaskGraph.load(tmp_path)


def test_failed_save_keeps_previous_files(extended_graph, s1_model, tmp_path, monkeypatch):
    first = TaskGraph.from_action(s1_model)
    first.save(tmp_path)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr("cip_bt.atomic.os.replace", broken)
    with pytest.raises(OSError, match="disk full"):
        extended_graph.save(tmp_path)
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    monkeypatch.undo()
    assert content(TaskGraph.load(tmp_path)) == content(first)


def test_a_graph_that_would_not_load_is_not_saved(extended_graph, tmp_path):
    # Fields changed in place, past the edits' checks: the save refuses before writing.
    extended_graph.edits.append(
        Edit(revision=9, kind="refine", summary="", details={"ratio": float("nan")})
    )
    with pytest.raises(GraphError, match="edits"):
        extended_graph.save(tmp_path / "g")
    extended_graph.edits.pop()
    extended_graph.parameters["c8nsecutive"] = 30
    with pytest.raises(GraphError, match="unknown key 'c8nsecutive'"):
        extended_graph.save(tmp_path / "g")
    assert not (tmp_path / "g").exists()


def test_stale_temporaries_are_removed_by_the_next_load_and_save(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    names = sorted(p.name for p in tmp_path.iterdir())
    stale = [".graph.yaml.k2j3.tmp", ".models-0123456789abcdef.npz.x1.tmp"]
    for name in stale:
        (tmp_path / name).write_bytes(b"half a file")
    (tmp_path / "notes.txt").write_text("mine")
    TaskGraph.load(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*names, "notes.txt"])
    for name in stale:
        (tmp_path / name).write_bytes(b"half a file")
    extended_graph.save(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*names, "notes.txt"])


@pytest.fixture()
def box_sorting_v1(tmp_path) -> Path:
    folder = tmp_path / "box-sorting"
    shutil.copytree(SCHEMA1, folder)
    assert document(folder)["schema_version"] == 1
    return folder


def test_schema_1_folders_load_and_migrate_by_a_save(box_sorting_v1):
    shipped = TaskGraph.load(SCHEMA1)
    old = TaskGraph.load(box_sorting_v1)
    assert content(old) == content(shipped)
    old.save(box_sorting_v1)  # the migration
    doc = document(box_sorting_v1)
    assert doc["schema_version"] == 5
    # marked with the rule the shipped arrays were made with: Eq. 4 and the floors
    assert {a["threshold_rule"] for a in doc["actions"]} == {"eq4-floor"}
    assert sorted(p.name for p in box_sorting_v1.iterdir()) == ["graph.yaml", doc["models_file"]]
    migrated = TaskGraph.load(box_sorting_v1)
    assert content(migrated) == content(shipped)
    assert migrated.edits == shipped.edits and dict(migrated.nodes) == dict(shipped.nodes)


def test_schema_1_documents_are_read_strictly(box_sorting_v1):
    corrupt(box_sorting_v1, lambda d: d["nodes"][2].update(split_step="x"))
    with pytest.raises(GraphFileError, match=r"nodes\[2\]\.split_step: expected an integer"):
        TaskGraph.load(box_sorting_v1)
    corrupt(box_sorting_v1, lambda d: d.update(sha256="0" * 64, models_file="models.npz"))
    with pytest.raises(GraphFileError, match="(sha256|models_file): unknown key"):
        TaskGraph.load(box_sorting_v1)


def test_saved_files_names_the_manifest_and_its_arrays_file(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    files = saved_files(tmp_path)
    assert [p.name for p in files] == ["graph.yaml", document(tmp_path)["models_file"]]
    assert all(p.is_file() for p in files)
    assert [p.name for p in saved_files(SCHEMA1)] == ["graph.yaml", "models.npz"]


def test_saved_files_get_the_permissions_of_any_new_file(extended_graph, tmp_path):
    extended_graph.save(tmp_path / "g")
    (tmp_path / "plain.txt").write_text("x")
    mode = (tmp_path / "plain.txt").stat().st_mode & 0o777
    assert {p.stat().st_mode & 0o777 for p in saved_files(tmp_path / "g")} == {mode}


def _as_schema_3(doc: dict) -> None:
    doc["schema_version"] = 3
    del doc["state"]
    for action in doc["actions"]:
        del action["threshold_rule"]


def test_each_action_records_the_rule_that_made_its_thresholds(extended_graph, tmp_path):
    graph = extended_graph
    graph.save(tmp_path)
    rules = {a["name"]: a["threshold_rule"] for a in document(tmp_path)["actions"]}
    assert rules == {name: "eq4-floor" for name in graph.actions}
    # a rule that disagrees with the arrays is refused, as any learned value is
    corrupt(tmp_path, lambda d: d["actions"][0].update(threshold_rule="eq4"))
    with pytest.raises(GraphFileError, match=r"actions\[0\]\.threshold_rule: eq4 disagrees"):
        TaskGraph.load(tmp_path)
    corrupt(tmp_path, lambda d: d["actions"][0].update(threshold_rule="largest"))
    with pytest.raises(GraphFileError, match=r"actions\[0\]\.threshold_rule: unknown rule"):
        TaskGraph.load(tmp_path)
    corrupt(tmp_path, lambda d: d["actions"][0].pop("threshold_rule"))
    with pytest.raises(GraphFileError, match=r"actions\[0\]\.threshold_rule: missing"):
        TaskGraph.load(tmp_path)


def test_schema_3_folders_are_marked_with_their_rule_by_a_save(extended_graph, tmp_path):
    extended_graph.save(tmp_path)
    corrupt(tmp_path, _as_schema_3)
    old = TaskGraph.load(tmp_path)
    assert {a.model.threshold_rule for a in old.actions.values()} == {"eq4-floor"}
    old.save(tmp_path)  # the migration
    doc = document(tmp_path)
    assert doc["schema_version"] == 5
    assert {a["threshold_rule"] for a in doc["actions"]} == {"eq4-floor"}
    # schema 3 never names a rule
    corrupt(tmp_path, lambda d: (_as_schema_3(d), d["actions"][0].update(threshold_rule="eq4")))
    with pytest.raises(GraphFileError, match=r"threshold_rule: in schema 3"):
        TaskGraph.load(tmp_path)
