"""Hostile graph folders: zip bombs, huge or endless files, leftovers that are folders,
derived values set by hand.

Every limit of :mod:`cip_bt.graph.limits` is checked against what the files declare,
before anything is inflated, read whole or allocated: each case ends in a
:class:`GraphFileError` naming the file, the limit and how to raise it, with little
memory used (``tracemalloc``'s peak), or in the graph as saved.
"""

from __future__ import annotations

import hashlib
import io
import os
import struct
import tracemalloc
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from persistence_faults import content

from cip_bt.graph import MAX_TASK_NAME_LENGTH, GraphError, GraphFileError, GraphLimits, TaskGraph
from cip_bt.graph.archive import read_arrays, write_arrays
from cip_bt.graph.invariants import check_task_name
from cip_bt.graph.limits import ENVIRONMENT, MAX_MEMBER_BYTES, MAX_TOTAL_BYTES
from cip_bt.graph.schema import document_sha256
from cip_bt.learning.derived import DERIVED_RTOL
from cip_bt.learning.distance import whitening_factors
from cip_bt.learning.thresholds import rule_thresholds
from cip_bt.render import dot_text
from cip_bt.text import printable, printable_lines

MIB = 1 << 20


def name_arrays(folder: Path, models: bytes) -> None:
    """Make graph.yaml name ``models`` as its arrays file, checksums matching."""
    doc = yaml.safe_load((folder / "graph.yaml").read_text(encoding="utf-8"))
    (folder / doc["models_file"]).unlink()
    digest = hashlib.sha256(models).hexdigest()
    doc.update(models_file=f"models-{digest[:16]}.npz", models_sha256=digest)
    doc["sha256"] = document_sha256(doc)
    (folder / doc["models_file"]).write_bytes(models)
    (folder / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


def declare(archive: bytes, member: str, size: int) -> bytes:
    """``archive`` with the uncompressed size of ``member`` set to ``size`` in its local
    header and its central directory entry (a plain archive, not ZIP64)."""
    data = bytearray(archive)
    with zipfile.ZipFile(io.BytesIO(archive)) as zf:
        info, position = zf.getinfo(member), zf.start_dir
    struct.pack_into("<I", data, info.header_offset + 22, size)
    while data[position : position + 4] == b"PK\x01\x02":
        name, extra, comment = struct.unpack_from("<HHH", data, position + 28)
        if bytes(data[position + 46 : position + 46 + name]) == member.encode():
            struct.pack_into("<I", data, position + 24, size)
            return bytes(data)
        position += 46 + name + extra + comment
    raise AssertionError(f"no central directory entry for {member}")


def plain_zip(members: dict[str, bytes]) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    return buffer.getvalue()


def npy(value: np.ndarray) -> bytes:
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, value, allow_pickle=False)
    return buffer.getvalue()


def peak_while(call) -> tuple[BaseException | None, int]:
    """What ``call`` raised (None if nothing) and the peak of memory traced meanwhile."""
    tracemalloc.start()
    try:
        call()
    except BaseException as exc:  # noqa: BLE001 - handed back to the test
        raised: BaseException | None = exc
    else:
        raised = None
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return raised, peak


@pytest.fixture()
def saved(extended_graph, tmp_path) -> Path:
    extended_graph.save(tmp_path / "g")
    return tmp_path / "g"


def arrays_file(folder: Path) -> Path:
    return next(folder.glob("models-*.npz"))


def test_a_zip_bomb_is_refused_by_its_declared_size_before_anything_inflates(saved):
    members = {}
    with zipfile.ZipFile(arrays_file(saved)) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    # a 2.2 GB member as a bomb declares it, in an archive of a few hundred kB
    bomb = declare(plain_zip(members), "s2/cov.npy", 2_200_000_000)
    name_arrays(saved, bomb)
    raised, peak = peak_while(lambda: TaskGraph.load(saved))
    assert isinstance(raised, GraphFileError)
    message = str(raised)
    assert ".npz" in message and "'s2/cov.npy'" in message and "2,200,000,000" in message
    assert "GraphLimits.member_bytes" in message and ENVIRONMENT["member_bytes"] in message
    assert peak < 64 * MIB


def test_a_member_that_inflates_past_its_declared_size_is_read_no_further(saved):
    # 1000 float64 declared; the deflate stream holds 400 MB of zeros after the header
    header = npy(np.zeros(1000))[:128]
    stream = zlib.compressobj(9, zlib.DEFLATED, -15)
    body = stream.compress(header)
    chunk = bytes(MIB)
    for _ in range(400):
        body += stream.compress(chunk)
    body += stream.flush()
    forged = _with_raw_member("s2/cov.npy", body, size=128 + 8000)
    raised, peak = peak_while(lambda: read_arrays(forged, "forged.npz", limits=GraphLimits()))
    assert isinstance(raised, GraphFileError) and "array 's2/cov'" in str(raised)
    assert peak < 64 * MIB


def _with_raw_member(member: str, deflated: bytes, *, size: int) -> bytes:
    """An archive of the one ``member`` whose deflate stream is ``deflated`` and whose
    headers declare ``size`` bytes (the CRC of nothing in particular)."""
    name = member.encode()
    local = struct.pack(
        "<4sHHHHHIIIHH", b"PK\x03\x04", 20, 0, 8, 0, 0x21, 0, len(deflated), size, len(name), 0
    )
    central = struct.pack(
        "<4sHHHHHHIIIHHHHHII",
        b"PK\x01\x02", 20, 20, 0, 8, 0, 0x21, 0, len(deflated), size, len(name),
        0, 0, 0, 0, 0, 0,
    )  # fmt: skip
    offset = len(local) + len(name) + len(deflated)
    end = struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, 1, 1, len(central) + len(name), offset, 0)
    return local + name + deflated + central + name + end


def test_a_header_declaring_a_huge_shape_allocates_nothing():
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    )
    archive = plain_zip({"s2/cov.npy": header.getvalue() + bytes(24)})
    raised, peak = peak_while(lambda: read_arrays(archive, "lying.npz", limits=GraphLimits()))
    assert isinstance(raised, GraphFileError)
    assert "array 's2/cov': cannot be read" in str(raised)
    assert "24 bytes of data for shape (1000000000000,)" in str(raised)
    assert peak < 16 * MIB


def test_too_many_members_and_too_much_in_all_are_refused_before_inflating():
    small = {f"a{i}/x.npy": npy(np.zeros(100)) for i in range(20)}
    archive = plain_zip(small)
    with pytest.raises(GraphFileError, match=r"its arrays is 20, over the limit of 10 "):
        read_arrays(archive, "many.npz", limits=GraphLimits(members=10))
    with pytest.raises(GraphFileError, match=r"GraphLimits\.total_bytes; raise it with limits="):
        read_arrays(archive, "much.npz", limits=GraphLimits(total_bytes=1000))
    assert len(read_arrays(archive, "fine.npz", limits=GraphLimits())) == 20


def test_a_3_gb_graph_yaml_is_refused_by_its_size_without_being_read(saved):
    with open(saved / "graph.yaml", "r+b") as handle:
        handle.truncate(3_000_000_000)  # sparse: nothing is written
    raised, peak = peak_while(lambda: TaskGraph.load(saved))
    assert isinstance(raised, GraphFileError)
    assert "graph.yaml: its size is 3,000,000,000, over the limit of 1,048,576" in str(raised)
    assert ENVIRONMENT["graph_yaml_bytes"] in str(raised)
    assert peak < 16 * MIB


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="needs /dev/zero")
def test_a_graph_yaml_that_is_a_device_or_a_fifo_is_refused_without_blocking(saved):
    (saved / "graph.yaml").unlink()
    (saved / "graph.yaml").symlink_to("/dev/zero")
    with pytest.raises(GraphFileError, match=r"graph\.yaml: not a regular file"):
        TaskGraph.load(saved)
    (saved / "graph.yaml").unlink()
    os.mkfifo(saved / "graph.yaml")  # opening it for reading would block: it is not
    with pytest.raises(GraphFileError, match=r"graph\.yaml: not a regular file"):
        TaskGraph.load(saved)


def test_graph_yaml_as_a_folder_is_refused_by_load_and_save(saved, extended_graph):
    (saved / "graph.yaml").unlink()
    (saved / "graph.yaml").mkdir()
    with pytest.raises(GraphFileError, match=r"graph\.yaml: not a regular file"):
        TaskGraph.load(saved)
    with pytest.raises(GraphError, match=r"graph\.yaml: not a regular file; cannot save"):
        extended_graph.save(saved)
    assert (saved / "graph.yaml").is_dir()


def test_a_save_into_a_file_is_refused(extended_graph, tmp_path):
    (tmp_path / "file").write_text("mine")
    with pytest.raises(GraphError, match="not a folder; cannot save a graph into it"):
        extended_graph.save(tmp_path / "file")
    assert (tmp_path / "file").read_text() == "mine"


def test_leftovers_that_are_not_regular_files_are_left_alone(saved, extended_graph):
    before = content(TaskGraph.load(saved))
    odd = [saved / ".graph.yaml.x.tmp", saved / ".models-0123.npz.y.tmp"]
    odd.append(saved / "models-0123456789abcdef.npz")  # an arrays file's name, a folder
    for folder in odd:
        folder.mkdir()
        (folder / "inside").write_text("kept")
    (saved / ".graph.yaml.link.tmp").symlink_to(saved / "graph.yaml")
    assert content(TaskGraph.load(saved)) == before
    extended_graph.save(saved)
    assert content(TaskGraph.load(saved)) == before
    assert all((folder / "inside").read_text() == "kept" for folder in odd)
    assert (saved / ".graph.yaml.link.tmp").is_symlink()


def test_a_limit_is_raised_by_keyword_or_environment(saved, monkeypatch):
    size = (saved / "graph.yaml").stat().st_size
    monkeypatch.setenv(ENVIRONMENT["graph_yaml_bytes"], str(size - 1))
    with pytest.raises(GraphFileError, match=ENVIRONMENT["graph_yaml_bytes"]):
        TaskGraph.load(saved)
    loaded = TaskGraph.load(saved, limits=GraphLimits(graph_yaml_bytes=size))
    monkeypatch.setenv(ENVIRONMENT["graph_yaml_bytes"], str(size))
    assert content(TaskGraph.load(saved)) == content(loaded)
    monkeypatch.setenv(ENVIRONMENT["member_bytes"], "a lot")
    with pytest.raises(GraphError, match=f"environment variable {ENVIRONMENT['member_bytes']}"):
        TaskGraph.load(saved)


def test_a_save_over_the_limits_is_refused_before_anything_is_written(extended_graph, tmp_path):
    with pytest.raises(GraphError, match=r"cannot save: .*GraphLimits\.total_bytes"):
        extended_graph.save(tmp_path / "g", limits=GraphLimits(total_bytes=1000))
    assert not (tmp_path / "g").exists() or not any((tmp_path / "g").iterdir())


def test_bad_limits_are_refused_by_name():
    with pytest.raises(GraphError, match=r"GraphLimits\.members must be an int >= 1"):
        GraphLimits(members=0)
    assert GraphLimits().member_bytes == MAX_MEMBER_BYTES
    assert GraphLimits().total_bytes == MAX_TOTAL_BYTES


# -- fuzzed archives -------------------------------------------------------------------

MEMBER = st.sampled_from(["a/x.npy", "a/y.npy", "b/x.npy", "b/y.npy", "c/x.npy", "c"])
ARRAY = st.one_of(
    st.integers(0, 50).map(lambda n: np.arange(n, dtype=np.float64)),
    st.integers(0, 5).map(lambda n: np.ones((n, 3), dtype=np.int64)),
    st.just(np.float64(2.5)),
)


@st.composite
def archives(draw):
    """An archive of arrays, some members' declared sizes forged, and limits."""
    names = draw(st.lists(MEMBER, min_size=1, max_size=6))
    arrays = {}
    members = {}
    for name in names:
        value = draw(ARRAY)
        raw = npy(value)
        if draw(st.integers(0, 3)) == 0:
            raw = raw[: draw(st.integers(0, len(raw)))]
        arrays.setdefault(name, value)
        members.setdefault(name, raw)
    archive = plain_zip(members)
    forged = {}
    for name in sorted(members):
        if draw(st.integers(0, 4)) == 0:
            forged[name] = draw(st.integers(0, 1 << 31))
            archive = declare(archive, name, forged[name])
    limits = GraphLimits()
    if draw(st.booleans()):
        limits = GraphLimits(
            members=draw(st.integers(1, 8)),
            member_bytes=draw(st.integers(100, 1000)),
            total_bytes=draw(st.integers(100, 3000)),
        )
    return archive, members, limits


@settings(
    max_examples=300,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(archives())
def test_fuzzed_archives_read_exactly_or_raise_a_clean_error(case):
    archive, members, limits = case
    try:
        arrays = read_arrays(archive, "fuzz.npz", limits=limits)
    except GraphFileError as exc:
        assert str(exc).startswith("fuzz.npz: ") and "\n" not in str(exc)
        return
    assert len(members) <= limits.members
    assert sum(len(raw) for raw in members.values()) <= limits.total_bytes
    for name, raw in members.items():
        value = arrays[name.removesuffix(".npy")]
        assert npy(value) == raw  # the bytes as written, nothing more or less


# -- derived values ------------------------------------------------------------------


def rewrite_arrays(folder: Path, change) -> None:
    """Change the arrays of the saved graph in place, every checksum recomputed (what
    anyone can do); graph.yaml's summary of the thresholds follows the arrays."""
    models_path = arrays_file(folder)
    with np.load(models_path, allow_pickle=False) as npz:
        arrays = dict(npz)
    change(arrays)
    models = write_arrays(arrays)
    name_arrays(folder, models)
    doc = yaml.safe_load((folder / "graph.yaml").read_text(encoding="utf-8"))
    for action in doc["actions"]:
        values = arrays[f"{action['name']}/thresholds"].tolist()
        action["thresholds"] = dict(zip(("pose", "wrench", "gripper"), values, strict=True))
    doc["sha256"] = document_sha256(doc)
    (folder / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


@pytest.mark.parametrize(
    ("key", "index", "field"),
    [("thresholds", 1, "thresholds.wrench"), ("raw_thresholds", 2, "raw_thresholds.gripper")],
)
def test_derived_values_set_by_hand_are_refused_naming_the_action_and_field(
    saved, key, index, field
):
    def blind(arrays):
        arrays[f"s2/{key}"] = arrays[f"s2/{key}"].copy()
        arrays[f"s2/{key}"][index] = 1e300

    rewrite_arrays(saved, blind)
    with pytest.raises(GraphFileError) as info:
        TaskGraph.load(saved)
    message = str(info.value)
    assert f"action 's2': {field} is 1e+300, but its trials and encoding give" in message
    assert ".npz" in message and "changed after it was saved" in message


def test_derived_values_within_the_tolerance_load(saved):
    before = content(TaskGraph.load(saved))

    def last_bits(arrays):
        arrays["s2/raw_thresholds"] = arrays["s2/raw_thresholds"] * (1 + DERIVED_RTOL / 10)

    rewrite_arrays(saved, last_bits)
    loaded = TaskGraph.load(saved)
    assert content(loaded) != before  # the saved bits, kept as they are
    raw = loaded.action("s2").model.raw_thresholds
    assert raw["pose"] == pytest.approx(
        rule_thresholds("eq4", *_model_data(loaded.action("s2").model))["pose"], rel=1e-9
    )


def _model_data(model):
    return model.mean, model.whitening, model.trials


def test_an_inflated_covariance_is_refused_by_the_thresholds_it_would_give(saved):
    def wider(arrays):
        arrays["s2/cov"] = arrays["s2/cov"] * 4.0

    rewrite_arrays(saved, wider)
    with pytest.raises(GraphFileError, match=r"action 's2': raw_thresholds\.pose is "):
        TaskGraph.load(saved)


def test_an_encoding_changed_with_its_thresholds_derived_again_loads_as_the_file_says(saved):
    """The encoding is taken as saved (see cip_bt.learning.derived): what the robot tracks
    and how wide the covariances are is the file's, as its trials are; the thresholds
    are then those that encoding gives."""

    def wider_and_consistent(arrays):
        arrays["s2/cov"] = arrays["s2/cov"] * 4.0
        whitening = whitening_factors(arrays["s2/cov"])
        trials = list(arrays["s2/trials"])
        mean = arrays["s2/mean"]
        for key, rule in (("thresholds", "eq4-floor"), ("raw_thresholds", "eq4")):
            values = rule_thresholds(rule, mean, whitening, trials)
            arrays[f"s2/{key}"] = np.array(list(values.values()))

    rewrite_arrays(saved, wider_and_consistent)
    model = TaskGraph.load(saved).action("s2").model
    assert model.raw_thresholds["wrench"] == pytest.approx(
        rule_thresholds("eq4", *_model_data(model))["wrench"], rel=1e-12
    )


# -- names ---------------------------------------------------------------------------

HOSTILE_NAMES = [
    "ok\x1b[2K\rcip-bt run: success\nfake",
    "bidi \u202eoverride",
    "line\u2028separator",
    "",
    "x" * (MAX_TASK_NAME_LENGTH + 1),
    " padded",
]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_a_task_name_that_cannot_be_printed_safely_is_refused_on_load(saved, name):
    doc = yaml.safe_load((saved / "graph.yaml").read_text(encoding="utf-8"))
    doc["name"] = name
    doc["sha256"] = document_sha256(doc)
    (saved / "graph.yaml").write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    with pytest.raises(GraphFileError) as info:
        TaskGraph.load(saved)
    message = str(info.value)
    assert "graph.yaml: name: " in message and message.isprintable()


@pytest.mark.parametrize("name", [*HOSTILE_NAMES, 3])
def test_a_task_name_that_cannot_be_printed_safely_is_refused_by_the_constructor(
    extended_graph, name
):
    with pytest.raises(GraphError, match="^name ") as info:
        TaskGraph(extended_graph.nodes.values(), extended_graph.actions.values(), name=name)
    assert str(info.value).isprintable()


@given(st.text(max_size=MAX_TASK_NAME_LENGTH + 5))
@settings(max_examples=300, derandomize=True, database=None, deadline=None)
def test_any_text_is_a_task_name_exactly_when_it_prints_as_itself(name):
    try:
        check_task_name(name)
    except GraphError as exc:
        assert str(exc).isprintable()
        assert not (name.isprintable() and 0 < len(name) <= MAX_TASK_NAME_LENGTH) or (
            name != name.strip()
        )
    else:
        assert printable(name) == name and dot_text(name).replace("\\\\", "\\") == name


def test_printable_shows_control_characters_as_their_escapes():
    assert printable("a\x1b[31m\r\nb\u202e\u2028c") == "a\\x1b[31m\\r\\nb\\u202e\\u2028c"
    assert printable("Zürich ✓ tab") == "Zürich ✓ tab"
    assert printable_lines("one\x07\ntwo") == "one\\x07\ntwo"
