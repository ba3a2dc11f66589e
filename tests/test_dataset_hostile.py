"""Hostile demonstration files: data outside the file, sizes beyond the limits,
malformed attributes, types and graphs. Each is refused with a DatasetError naming the
file and the key; none reads elsewhere, allocates what it declares or escapes as
another exception."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest

h5py = pytest.importorskip("h5py")

from cip_bt.data import shipped_tree  # noqa: E402
from cip_bt.dataset import DatasetError, DatasetLimits, export_dataset, read_dataset  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402

POS = "data/demo_0/obs/robot0_eef_pos"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    graph = TaskGraph.load(shipped_tree("box-sorting"))
    return export_dataset(graph, tmp_path_factory.mktemp("hostile") / "box.h5")


@pytest.fixture()
def copy(exported, tmp_path):
    """A fresh copy of the export in a folder of its own, tmp_path/files/box.h5."""
    folder = tmp_path / "files"
    folder.mkdir()
    path = folder / "box.h5"
    path.write_bytes(exported.read_bytes())
    return path


def replace_with_external(path, target, *, key=POS):
    """``key`` rewritten with its raw data in ``target`` (HDF5's external storage)."""
    with h5py.File(path, "a") as f:
        shape = f[key].shape
        del f[key]
        segment = (str(target), 0, 8 * int(np.prod(shape)))
        f.create_dataset(key, shape=shape, dtype="<f8", external=[segment])


def test_external_storage_is_refused_and_never_read_outside_the_folder(copy, tmp_path):
    secret = tmp_path / "passwd"  # beside the folder, as the system's password file would be
    secret.write_bytes(b"root:x:0:0:root:/root:/bin/bash\n" * 200)
    replace_with_external(copy, secret)
    with pytest.raises(DatasetError, match="allow_external=True") as refused:
        read_dataset(copy)
    assert str(refused.value).startswith(f"{copy}: {POS}: a dataset whose data lies in")
    with pytest.raises(DatasetError, match=f"outside {copy.parent}"):
        read_dataset(copy, allow_external=True)
    replace_with_external(copy, "/etc/passwd")
    with pytest.raises(DatasetError, match="outside"):
        read_dataset(copy, allow_external=True)


def test_external_storage_inside_the_folder_reads_when_allowed(exported, copy):
    with h5py.File(exported, "r") as f:
        values = f[POS][()]
    values.astype("<f8").tofile(copy.parent / "pos.bin")
    replace_with_external(copy, "pos.bin")
    with pytest.raises(DatasetError, match="allow_external"):
        read_dataset(copy)
    recording = read_dataset(copy, allow_external=True)
    assert np.array_equal(recording.demonstrations[0].states[:, :3], values)


def make_virtual(path, source_file, *, key=POS):
    with h5py.File(path, "a") as f:
        shape = f[key].shape
        del f[key]
        layout = h5py.VirtualLayout(shape=shape, dtype="f8")
        layout[:] = h5py.VirtualSource(str(source_file), "x", shape=shape)
        f.create_virtual_dataset(key, layout, fillvalue=0.0)
    return shape


def test_a_virtual_dataset_with_a_missing_source_is_refused(copy):
    make_virtual(copy, "missing.h5")
    with h5py.File(copy, "r") as f:  # what h5py itself would read: zeros
        assert not f[POS][()].any()
    with pytest.raises(DatasetError, match="virtual dataset reading missing.h5:x.*allow_external"):
        read_dataset(copy)
    with pytest.raises(DatasetError, match="missing.h5 does not exist"):
        read_dataset(copy, allow_external=True)


def test_a_virtual_dataset_in_the_folder_reads_when_allowed(exported, copy):
    with h5py.File(exported, "r") as f:
        values = f[POS][()]
    with h5py.File(copy.parent / "source.h5", "w") as f:
        f["x"] = values
    make_virtual(copy, "source.h5")
    recording = read_dataset(copy, allow_external=True)
    assert np.array_equal(recording.demonstrations[0].states[:, :3], values)


def test_external_links_are_refused_followed_in_the_folder_and_broken_ones_named(exported, copy):
    with h5py.File(copy.parent / "other.h5", "w") as f:
        with h5py.File(exported, "r") as source:
            source.copy("data/demo_0/obs", f, name="obs")
    with h5py.File(copy, "a") as f:
        del f["data/demo_0/obs"]
        f["data/demo_0/obs"] = h5py.ExternalLink("other.h5", "/obs")
    with pytest.raises(DatasetError, match="an external link to other.h5:/obs.*allow_external"):
        read_dataset(copy)
    assert read_dataset(copy, allow_external=True).to_graph().name == "box-sorting"
    with h5py.File(copy, "a") as f:
        del f["data/demo_0/obs"]
        f["data/demo_0/obs"] = h5py.ExternalLink("other.h5", "/nothing")
    with pytest.raises(DatasetError, match="a broken external link: '/nothing'"):
        read_dataset(copy, allow_external=True)
    with h5py.File(copy, "a") as f:
        del f["data/demo_0/obs"]
        f["data/demo_0/obs"] = h5py.SoftLink("/nowhere")
    with pytest.raises(DatasetError, match="a soft link to '/nowhere', which is missing"):
        read_dataset(copy)


def test_a_huge_declared_dataset_is_refused_before_it_is_allocated(copy):
    with h5py.File(copy, "a") as f:
        del f[POS]
        f.create_dataset(POS, shape=(400_000_000, 3), dtype="f8", chunks=(65536, 3),
                         compression="gzip")
        f["data/demo_0"].attrs["num_samples"] = 400_000_000
    assert copy.stat().st_size < 4_000_000  # the export itself is 3 MB
    tracemalloc.start()
    try:
        with pytest.raises(DatasetError, match="over the limit max_samples=500,000") as refused:
            read_dataset(copy)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50_000_000  # what was declared is 9.6 GB
    assert str(refused.value).startswith(f"{copy}: data/demo_0: 400,000,000 samples")
    assert "limits=DatasetLimits(max_samples=...)" in str(refused.value)


def test_a_raised_limit_reads_what_the_default_refuses(copy):
    with pytest.raises(DatasetError, match="max_total_samples=100"):
        read_dataset(copy, limits=DatasetLimits(max_total_samples=100))
    with pytest.raises(DatasetError, match="max_elements=1,000"):
        read_dataset(copy, limits=DatasetLimits(max_elements=1000))
    assert read_dataset(copy, limits=DatasetLimits(max_demos=9)).exact
    with pytest.raises(DatasetError, match="max_demos=8"):
        read_dataset(copy, limits=DatasetLimits(max_demos=8))
    with pytest.raises(ValueError, match="expected an int >= 1"):
        DatasetLimits(max_demos=0)
    assert DatasetLimits().raised({"max_demos": "20"}).max_demos == 20
    with pytest.raises(ValueError, match="not one of"):
        DatasetLimits().raised({"max_nothing": 1})


def set_attr(path, key, value, where="data"):
    with h5py.File(path, "a") as f:
        f[where].attrs[key] = value


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("graph", "[" * 100_000 + "]" * 100_000, "over the limit max_json_depth=64"),
        ("graph", "[]", r"data.attrs\['graph'\]: expected a JSON object, got list"),
        ("graph", '{"nodes": 5}', r"graph'\]: missing field 'name'"),
        ("env_args", "[1, 2]", r"env_args'\]: expected a JSON object"),
        ("env_args", '{"env_kwargs": []}', "env_kwargs: expected an object"),
        ("edits", '{"a": 1}', r"edits'\]: expected a JSON array"),
        ("edits", "[1]", r"edits'\]\[0\]: expected an object"),
        ("env_args", b"\xff\xfe", "is not JSON"),
        ("cip_bt_format_version", "two", r"cip_bt_format_version'\]: expected an integer"),
    ],
)
def test_malformed_attributes_name_the_file_and_key(copy, key, value, message):
    set_attr(copy, key, value)
    with pytest.raises(DatasetError, match=message) as refused:
        read_dataset(copy)
    assert str(refused.value).startswith(str(copy))


def edit_graph(path, change):
    with h5py.File(path, "a") as f:
        graph = json.loads(f["data"].attrs["graph"])
        change(graph)
        f["data"].attrs["graph"] = json.dumps(graph)


def test_a_graph_no_action_leaves_start_from_is_refused(copy):
    def detach(graph):
        for action in graph["actions"]:
            if action["source"] == "start":
                action["source"] = "ds1"

    edit_graph(copy, detach)
    with pytest.raises(DatasetError, match="no action leaves the start node 'start'"):
        read_dataset(copy)


def test_a_dangling_source_is_refused(copy):
    edit_graph(copy, lambda g: g["actions"][1].update(source="ds9"))
    with pytest.raises(DatasetError, match=r"actions\[1\].source: dangling node id 'ds9'"):
        read_dataset(copy)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ("group", f"{POS}: a group where a dataset belongs"),
        ("text", f"{POS}: holds"),
        ("obs_dataset", "data/demo_0/obs is a dataset; a group belongs there"),
        ("num_samples", "num_samples'\\]: expected an integer >= 1"),
        ("rate", "rate_hz'\\]: expected a positive number"),
        ("wide", "expected shape \\(N, 3\\), got \\(164, 300\\)"),
    ],
)
def test_wrong_kinds_and_shapes_name_the_key(copy, change, message):
    with h5py.File(copy, "a") as f:
        if change == "group":
            del f[POS]
            f.create_group(POS)
        if change == "text":
            del f[POS]
            f[POS] = np.array([b"x"] * 164)
        if change == "obs_dataset":
            del f["data/demo_0/obs"]
            f["data/demo_0/obs"] = np.zeros(3)
        if change == "num_samples":
            f["data/demo_0"].attrs["num_samples"] = -5
        if change == "rate":
            f["data/demo_0"].attrs["rate_hz"] = "fast"
        if change == "wide":
            del f["data/demo_1/obs/robot0_eef_pos"]
            f["data/demo_1/obs/robot0_eef_pos"] = np.zeros((164, 300))
    with pytest.raises(DatasetError, match=message):
        read_dataset(copy)


# -- property: any mutation of a valid file is read, or refused with a DatasetError -----

from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_JSON = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 10**6) | st.floats(allow_nan=True)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)
_ARRAYS = st.sampled_from(
    [np.zeros((0, 3)), np.zeros((5,)), np.ones((164, 3)), np.full((164, 4), np.nan),
     np.zeros((2, 2, 2)), np.array([b"ab", b"cd"]), np.array(3.0), np.zeros((164, 3), "i4"),
     np.ones((7, 15)), np.zeros((9, 1), bool)]
)
_MUTATION = st.one_of(
    st.tuples(st.just("delete"), st.integers(0, 10**6)),
    st.tuples(st.just("group"), st.integers(0, 10**6)),
    st.tuples(st.just("array"), st.integers(0, 10**6), _ARRAYS),
    st.tuples(st.just("attr-json"), st.integers(0, 10**6), _JSON),
    st.tuples(st.just("attr-value"), st.integers(0, 10**6),
              st.one_of(st.integers(-3, 10**9), st.floats(), st.text(max_size=5), _ARRAYS)),
    st.tuples(st.just("attr-delete"), st.integers(0, 10**6)),
    st.tuples(st.just("graph"), st.sampled_from(["nodes", "actions", "name", "revision",
                                                  "parameters"]), _JSON),
)


@pytest.fixture(scope="module")
def small_export(tmp_path_factory):
    """The synthetic two-branch grasp task, exported: small enough to read 200 times."""
    from cip_bt.testing import grasp_task

    return export_dataset(grasp_task().graph, tmp_path_factory.mktemp("fuzz") / "grasp.h5")


def _paths(handle) -> tuple[list[str], list[tuple[str, str]]]:
    objects: list[str] = []
    handle.visit(objects.append)
    attributes = [(name, k) for name in objects for k in handle[name].attrs]
    return objects or ["data"], attributes or [("/", "graph")]


def _mutate(handle, mutation) -> None:
    objects, attributes = _paths(handle)
    kind, index, *rest = mutation
    if kind == "graph":
        if "data" not in handle or "graph" not in handle["data"].attrs:
            return
        graph = json.loads(handle["data"].attrs["graph"])
        graph[index] = rest[0]
        handle["data"].attrs["graph"] = json.dumps(graph)
        return
    if kind.startswith("attr"):
        where, key = attributes[index % len(attributes)]
        if kind == "attr-delete":
            del handle[where].attrs[key]
        else:
            handle[where].attrs[key] = json.dumps(rest[0]) if kind == "attr-json" else rest[0]
        return
    where = objects[index % len(objects)]
    if where in handle:
        del handle[where]
    if kind == "group":
        handle.create_group(where)
    if kind == "array":
        handle[where] = rest[0]


@settings(max_examples=150, derandomize=True, database=None, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(mutations=st.lists(_MUTATION, min_size=1, max_size=3))
def test_any_mutation_is_read_or_refused_with_a_dataset_error(small_export, tmp_path, mutations):
    path = tmp_path / "mutated.h5"
    path.write_bytes(small_export.read_bytes())
    with h5py.File(path, "a") as handle:
        for mutation in mutations:
            _mutate(handle, mutation)
    try:
        recording = read_dataset(path, fill={"wrench": 0.0, "g": 0.0, "h": -1.0})
        recording.first_demonstration()
        recording.to_graph()
    except DatasetError as exc:
        assert str(exc).startswith(str(path)), exc


def test_the_command_refuses_external_data_and_says_how_to_allow_it(exported, copy, capsys):
    from cip_bt.cli import main

    with h5py.File(exported, "r") as f:
        f[POS][()].astype("<f8").tofile(copy.parent / "pos.bin")
    replace_with_external(copy, "pos.bin")
    out = copy.parent / "graph"
    assert main(["dataset", "import", str(copy), "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "a dataset whose data lies in pos.bin" in error and "--allow-external" in error
    assert not out.exists()
    assert main(["dataset", "import", str(copy), "--out", str(out), "--allow-external"]) == 0
    assert TaskGraph.load(out).name == "box-sorting"
    # a graph is there now: replacing it is asked for, and the limit refuses first
    args = ["dataset", "import", str(copy), "--out", str(out), "--limit", "max_demos=3"]
    assert main([*args, "--existing", "replace"]) == 2
    assert "over the limit max_demos=3" in capsys.readouterr().err
    assert main([*args[:-1], "max_dems=3"]) == 2
    assert "--limit: limit 'max_dems' is not one of" in capsys.readouterr().err
