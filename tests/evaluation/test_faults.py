"""Every kind of fault, injected into a shipped task with its onset recorded, is detected
by the shipped thresholds; a nominal run of the same condition is not."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.evaluation.detect import scores
from cip_bt.evaluation.metrics import FAULT_MODALITIES, outcome
from cip_bt.evaluation.plan import onset_steps
from cip_bt.evaluation.runs import RunSpec, load_tree, run
from cip_bt.sim.faults import FAULT_KINDS, MAGNITUDES, FaultSpec

# box-sorting was taught boxes of both weights: a heavier box is nominal there, so the
# mass fault runs on reorientation, whose block was taught at one weight; a colour
# only a camera sees, on the graph taught with one
TREES = {kind: "box-sorting" for kind in FAULT_KINDS} | {
    "mass": "reorientation",
    "unseen-colour": "colour-sorting",
}
CONDITION = {"box-sorting": "wide-light", "reorientation": "aligned", "colour-sorting": "red"}
# A heavier object also sags the hand under the impedance law (pose), and an obstacle
# can knock the fingers (gripper) before the wrist feels it.
MOVES_MORE = {"mass": ("wrench", "pose"), "obstacle": ("wrench", "pose", "gripper")}


@pytest.fixture(scope="module")
def pilots():
    return {tree: run(RunSpec(tree, CONDITION[tree], seed=3)) for tree in set(TREES.values())}


def _detect(record):
    graph = load_tree(record.spec.tree)
    models = {name: action.model for name, action in graph.actions.items()}
    eps = {n: np.array([m.thresholds[k] for k in m.layout.modalities]) for n, m in models.items()}
    return outcome(record, scores(record.actions, record.steps, record.states, models), eps, 30)


@pytest.mark.slow
def test_a_nominal_run_raises_nothing(pilots):
    for record in pilots.values():
        assert record.error == "" and record.success
        assert not _detect(record)["alarm"]


@pytest.mark.slow
@pytest.mark.parametrize("kind", FAULT_KINDS)
def test_each_fault_is_injected_at_its_onset_and_detected(pilots, kind):
    tree = TREES[kind]
    fault = FaultSpec(kind, MAGNITUDES[kind][-1], seed=5)
    onset = None
    if not fault.make().at_reset:
        where = onset_steps(load_tree(tree), pilots[tree], kind)
        onset = where[len(where) // 3]
    record = run(RunSpec(tree, CONDITION[tree], seed=3, fault=fault, onset=onset))
    assert record.onset_tick is not None
    if onset is not None:
        # the first tick under the fault follows the tick that measured the onset step
        action, step = record.actions[record.onset_tick - 1], record.steps[record.onset_tick - 1]
        assert action == onset[0] and step == onset[1]
    row = _detect(record)
    assert row["detected"], row
    if kind in MOVES_MORE:
        # the report counts only the fault's own modality as attributed; the one that
        # fired here must at least be one the fault moves physically
        assert row["modality"] in MOVES_MORE[kind], row["modality"]
    else:
        assert row["attributed"], (row["modality"], FAULT_MODALITIES[kind])
    assert row["delay_s"] < 4.0


@pytest.mark.slow
def test_the_same_seed_injects_the_same_fault(pilots):
    where = onset_steps(load_tree("box-sorting"), pilots["box-sorting"], "push")
    spec = RunSpec(
        "box-sorting", "wide-light", seed=3, fault=FaultSpec("push", 20.0, 9), onset=where[0]
    )
    first, second = run(spec), run(spec)
    assert first.onset_tick == second.onset_tick
    np.testing.assert_array_equal(first.states, second.states)


def test_fault_specs_are_checked():
    with pytest.raises(ValueError, match="unknown fault kind 'quake'"):
        FaultSpec("quake", 1.0, 0)
    with pytest.raises(ValueError, match="magnitude must be finite and > 0"):
        FaultSpec("push", -1.0, 0)


@pytest.mark.slow
def test_a_fault_leaves_nothing_behind_for_the_next_run(pilots):
    # the world is kept from run to run: an obstacle must go with its run
    where = onset_steps(load_tree("box-sorting"), pilots["box-sorting"], "obstacle")
    fault = FaultSpec("obstacle", 0.06, seed=2)
    run(RunSpec("box-sorting", "wide-light", seed=3, fault=fault, onset=where[0]))
    again = run(RunSpec("box-sorting", "wide-light", seed=3))
    np.testing.assert_array_equal(again.states, pilots["box-sorting"].states)
