"""Property-based fuzzing of saved graphs (Hypothesis, derandomized: the same cases always).

Every damaged or edited folder must end in a clean :class:`GraphFileError` or in a graph
equal to the original; a hand edit (the ``sha256`` line deleted) must load exactly what
the file says, or raise a clean error. Never another exception, never a silent change.

Each test prints its counts; to see them::

    .venv/bin/python -m pytest -s -p no:xdist tests/test_persistence_fuzz.py
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import warnings
from collections import Counter
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from persistence_faults import content
from shapes import loop_graph

from cip_bt.graph import GraphFileError, GraphFileWarning, TaskGraph
from cip_bt.graph.files import document_text
from cip_bt.graph.schema import document_sha256

CASES = 200
FUZZ = settings(
    max_examples=CASES,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.fixture(autouse=True, scope="module")
def same_cases_whatever_was_imported():
    """Hypothesis mixes literals of the project's imported modules into its draws, so the
    cases would depend on what earlier tests happened to import (under xdist, on the
    schedule). Fuzz without them: the same cases in every run. A Hypothesis without
    these internals is left as it is."""
    try:
        from hypothesis.internal.conjecture import providers

        empty, cache = providers.Constants(), providers.CONSTANTS_CACHE.cache
        providers._get_local_constants  # noqa: B018 - present in this version
    except (ImportError, AttributeError):
        yield
        return
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(providers, "_get_local_constants", lambda: empty)
        cache.clear()
        yield
    cache.clear()


class Saved:
    """A saved graph and what it should load as."""

    def __init__(self, graph: TaskGraph, folder: Path) -> None:
        graph.save(folder)
        self.folder = folder
        self.text = (folder / "graph.yaml").read_bytes()
        self.document = yaml.safe_load(self.text)
        self.models_file = self.document["models_file"]
        self.models = (folder / self.models_file).read_bytes()
        self.digest = content(TaskGraph.load(folder))

    def restore(self) -> None:
        for path in self.folder.iterdir():
            path.unlink()
        (self.folder / "graph.yaml").write_bytes(self.text)
        (self.folder / self.models_file).write_bytes(self.models)


@pytest.fixture(scope="module")
def saved(s1_model, small_anomaly, s2_model, tmp_path_factory) -> Saved:
    """A graph with every structure a file holds: a loop back to a merge node with its
    retry limit, a decision state on two modalities, a refinement."""
    graph = loop_graph(s1_model, small_anomaly, s2_model)
    anomaly = {"action": "s1B", "t_thresh": 3, "t_anomaly": 32, "modality": "wrench"}
    graph.add_branch("ds1", s2_model, anomaly=anomaly)
    graph.refine("s1B", graph.action("s1B").model.trials[0])
    return Saved(graph, tmp_path_factory.mktemp("fuzz"))


def outcome(saved: Saved, *, expected: dict | None = None) -> tuple[str, str]:
    """Load the folder: ("error" | "equal" | "faithful" | "changed" | "other", detail).

    ``expected`` is the document a hand-edited file holds: a graph that loads must
    be saved back as exactly that document (numbers compared by value).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            graph = TaskGraph.load(saved.folder)
        except GraphFileError as exc:
            return "error", str(exc)
        except Exception as exc:  # the property: never any other exception
            return "other", f"{type(exc).__name__}: {exc}"
    if content(graph) == saved.digest and not (expected and "sha256" not in expected):
        return "equal", ""
    if expected is not None:
        warned = any(issubclass(w.category, GraphFileWarning) for w in caught)
        models = (saved.folder / graph_models_file(saved.folder)).read_bytes()
        again = yaml.safe_load(document_text(graph.to_parts(), models))
        if warned and _canonical(again, drop="sha256") == _canonical(expected, drop="sha256"):
            return "faithful", ""
    return "changed", "loaded a graph that differs from the file or the original"


def graph_models_file(folder: Path) -> str:
    return yaml.safe_load((folder / "graph.yaml").read_bytes())["models_file"]


def _canonical(document: dict, *, drop: str) -> str:
    def numbers(value):
        if type(value) is int:
            return float(value)
        if isinstance(value, list):
            return [numbers(v) for v in value]
        if isinstance(value, dict):
            return {k: numbers(v) for k, v in value.items()}
        return value

    body = {k: v for k, v in document.items() if k != drop}
    return json.dumps(numbers(body), sort_keys=True, default=repr)


class Tally:
    """The outcomes of fuzz cases, and the cases that broke the property."""

    def __init__(self) -> None:
        self.counts: Counter = Counter()
        self.broken: list[str] = []

    def add(self, result: tuple[str, str], case: str) -> None:
        kind, detail = result
        self.counts[kind] += 1
        if kind in ("other", "changed"):
            self.broken.append(f"{case}: {detail}")

    def report(self, name: str) -> None:
        """Print the counts; fail on too few cases or on any broken one."""
        counts = self.counts
        cases = sum(counts.values())
        kinds = ("error", "equal", "faithful", "changed")
        parts = ", ".join(f"{counts[k]} {k}" for k in kinds)
        print(f"\n{name}: {cases} cases: {parts}, {counts['other']} other exceptions")
        assert cases >= CASES
        assert counts["other"] == 0 and counts["changed"] == 0, self.broken[:5]


# -- byte flips ------------------------------------------------------------------------


def _byte_flips(saved: Saved, original: bytes, write) -> Tally:
    """Flip one byte of ``original`` per case; ``write(damaged)`` puts it into the folder."""
    tally = Tally()

    @FUZZ
    @given(position=st.integers(0, len(original) - 1), mask=st.integers(1, 255))
    def flip(position: int, mask: int) -> None:
        saved.restore()
        data = bytearray(original)
        data[position] ^= mask
        write(bytes(data))
        tally.add(outcome(saved), f"byte {position} ^ {mask}")

    flip()
    saved.restore()
    return tally


def test_byte_flips_of_graph_yaml_give_clean_errors_or_the_original(saved):
    tally = _byte_flips(saved, saved.text, (saved.folder / "graph.yaml").write_bytes)
    tally.report("graph.yaml byte flips")
    assert tally.counts["error"] > 0.9 * CASES


def test_byte_flips_of_the_arrays_file_with_matching_checksums(saved):
    """The checksums are made to match the damaged arrays: the archive reader's turn."""

    def write(data: bytes) -> None:
        digest = hashlib.sha256(data).hexdigest()
        document = copy.deepcopy(saved.document)
        document.update(models_file=f"models-{digest[:16]}.npz", models_sha256=digest)
        document["sha256"] = document_sha256(document)
        (saved.folder / saved.models_file).unlink()
        (saved.folder / document["models_file"]).write_bytes(data)
        (saved.folder / "graph.yaml").write_text(yaml.safe_dump(document, sort_keys=False))

    _byte_flips(saved, saved.models, write).report("arrays byte flips (checksums matching)")


# -- field mutations -------------------------------------------------------------------

_WORDS = ["start", "end", "ds1", "s1A", "s1B", "s2", "pose", "wrench", "gripper", "split"]
_WORDS += ["refine", "extension", "decision", "consecutive", "alpha", "sha256"]
_WORDS += ["merge", "m1", "s3", "s4", "modalities", "retries", "add_branch", "s1AA", "s1AB"]
_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=6),
    st.sampled_from(_WORDS),
)
_VALUES = st.recursive(
    _SCALARS,
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=4), inner),
    max_leaves=5,
)
_MUTATIONS = ("replace", "delete", "add_key", "rename_key", "nudge", "duplicate", "swap")


def _paths(value, prefix=()):
    yield prefix
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _paths(item, (*prefix, index))


def _nudge(value, data):
    if type(value) is int:
        return value + data.draw(st.sampled_from([-100, -1, 1, 100]))
    if type(value) is float:
        step = data.draw(st.sampled_from(["up", "down", "negate", "int"]))
        if step == "int":
            return int(value) if math.isfinite(value) else 0
        return (
            -value if step == "negate" else math.nextafter(value, math.inf * (step == "up" or -1))
        )
    if type(value) is str:
        return value + "x" if data.draw(st.booleans()) or not value else value[:-1]
    return data.draw(_VALUES)


def mutate(document: dict, data) -> dict:
    """One drawn mutation of a copy of ``document``."""
    document = copy.deepcopy(document)
    paths = [p for p in _paths(document) if p]
    path = data.draw(st.sampled_from(paths))
    parent = document
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    kind = data.draw(st.sampled_from(_MUTATIONS))
    if kind == "replace":
        parent[key] = data.draw(_VALUES)
    elif kind == "delete":
        del parent[key]
    elif kind == "add_key" and isinstance(parent, dict):
        parent[data.draw(st.sampled_from(_WORDS) | st.text(min_size=1, max_size=6))] = data.draw(
            _VALUES
        )
    elif kind == "rename_key" and isinstance(parent, dict):
        value = parent.pop(key)
        parent[data.draw(st.sampled_from([f"{key}x", str(key)[:-1], str(key).upper()]))] = value
    elif kind == "duplicate" and isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))
    elif kind == "swap" and isinstance(parent, list) and len(parent) > 1:
        other = data.draw(st.integers(0, len(parent) - 1))
        parent[key], parent[other] = parent[other], parent[key]
    else:
        parent[key] = _nudge(parent[key], data)
    return document


def _field_mutations(saved: Saved, *, hand_edit: bool) -> Tally:
    tally = Tally()

    @FUZZ
    @given(data=st.data())
    def edit(data) -> None:
        saved.restore()
        original = copy.deepcopy(saved.document)
        if hand_edit:
            del original["sha256"]
        document = mutate(original, data)
        text = yaml.safe_dump(document, sort_keys=False, allow_unicode=True)
        (saved.folder / "graph.yaml").write_text(text, encoding="utf-8")
        expected = yaml.safe_load(text) if hand_edit else None
        if hand_edit and type(expected) is dict and "sha256" in expected:
            expected = None  # the mutation wrote a sha256 line back: checked, not a hand edit
        tally.add(outcome(saved, expected=expected), text[:2000])

    edit()
    saved.restore()
    return tally


def test_field_mutations_give_clean_errors_or_the_original(saved):
    _field_mutations(saved, hand_edit=False).report("graph.yaml field mutations")


def test_hand_edits_load_exactly_what_the_file_says_or_give_clean_errors(saved):
    tally = _field_mutations(saved, hand_edit=True)
    tally.report("graph.yaml hand edits (no sha256 line)")
    assert tally.counts["faithful"] > 0 and tally.counts["error"] > 0


# -- round trips -----------------------------------------------------------------------

_EDITS = st.lists(
    st.tuples(
        st.sampled_from(["split", "add_action", "extend", "add_branch", "merge"]),
        st.integers(0, 10**6),
        st.sampled_from(["pose", "wrench", "gripper"]),
        st.dictionaries(st.text(max_size=5), _VALUES, max_size=3),
        st.one_of(st.none(), st.text(max_size=4)),
    ),
    max_size=4,
)


@settings(FUZZ, max_examples=40)
@given(edits=_EDITS, alpha=st.floats(0.05, 0.95))
def test_whatever_the_edits_accept_saves_and_loads_equal(
    s1_model, s2_model, tmp_path_factory, edits, alpha
):
    """Graphs grown by drawn edits (arguments and anomaly records the door may refuse),
    merges and new branches among them."""
    graph = TaskGraph.from_action(s1_model, task_name="grasp", parameters={"alpha": alpha})
    for kind, number, modality, extra, name in edits:
        actions = list(graph.actions)
        action = actions[number % len(actions)]
        n_steps = graph.action(action).n_steps
        anomaly = {"t_thresh": number % n_steps, "modality": modality, **extra}
        try:
            if kind == "split":
                graph.split(action, number % n_steps, modality=modality, anomaly=extra or None)
            elif kind in ("add_action", "add_branch") and graph.decisions:
                decision = graph.decisions[number % len(graph.decisions)].id
                if kind == "add_action":
                    graph.add_action(decision, s2_model, name=name, anomaly=anomaly)
                else:
                    branch = graph.outgoing(decision)[number % len(graph.outgoing(decision))]
                    anomaly = {**anomaly, "action": branch.name, "t_thresh": number % 30}
                    graph.add_branch(decision, s2_model, anomaly=anomaly, name=name)
            elif kind == "merge":
                into = actions[(number // 7) % len(actions)]
                graph.merge(action, into, number % graph.action(into).n_steps)
            else:
                graph.extend(action, anomaly, s2_model, name=name)
        except ValueError:  # GraphError: refused at the door, the graph unchanged
            continue
    folder = tmp_path_factory.mktemp("round-trip")
    graph.save(folder)
    loaded = TaskGraph.load(folder)
    assert content(loaded) == content(graph)
    assert loaded.edits == graph.edits and dict(loaded.nodes) == dict(graph.nodes)
    text = (folder / "graph.yaml").read_bytes()
    loaded.save(folder)
    assert (folder / "graph.yaml").read_bytes() == text  # the same bytes again
