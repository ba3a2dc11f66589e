"""Tests of the task graph: construction, edits, validation, the edit log."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.graph import Action, Edit, GraphError, Node, TaskGraph
from cip_bt.learning.synthetic import grasp_and_lift
from cip_bt.state import CONTROL_RATE_HZ


def snapshot(graph: TaskGraph):
    return (
        graph.revision,
        len(graph.edits),
        dict(graph.nodes),
        {name: (a.source, a.target, id(a.model)) for name, a in graph.actions.items()},
    )


def test_from_action_makes_start_action_end(s1_model):
    graph = TaskGraph.from_action(s1_model)
    assert [n.kind for n in graph.nodes.values()] == ["start", "end"]
    assert graph.paths() == [["s1"]]
    assert graph.revision == 1
    assert graph.edits[0].kind == "create"
    assert graph.action("s1").duration == pytest.approx(s1_model.n_steps / CONTROL_RATE_HZ)


def test_split_makes_two_parts_around_a_decision_state(s1_model):
    graph = TaskGraph.from_action(s1_model)
    decision = graph.split("s1", 100, modality="gripper")
    node = graph.nodes[decision]
    assert (node.kind, node.modality, node.split_action, node.split_step) == (
        "decision",
        "gripper",
        "s1",
        100,
    )
    assert np.allclose(node.position, s1_model.mean[100, :3])
    assert graph.paths() == [["s1A", "s1B"]]
    head, tail = graph.action("s1A"), graph.action("s1B")
    assert (head.source, head.target, tail.source, tail.target) == (
        "start",
        decision,
        decision,
        "end",
    )
    assert head.n_steps == 100 and tail.n_steps == s1_model.n_steps - 100
    assert np.array_equal(tail.model.mean, s1_model.mean[100:])
    assert graph.revision == 2 and graph.edits[-1].kind == "split"


def test_extend_splits_at_t_alpha_and_attaches_new_action(
    s1_model, small_anomaly, s2_model, extended_graph
):
    graph = extended_graph
    t_alpha = small_anomaly.t_thresh + 10  # alpha * e = 30 / 3
    assert small_anomaly.t_alpha == t_alpha
    (decision,) = graph.decisions
    assert decision.modality == "gripper" == small_anomaly.modality
    assert decision.split_step == t_alpha
    assert sorted(graph.paths()) == [["s1A", "s1B"], ["s1A", "s2"]]
    assert graph.action("s1A").n_steps == t_alpha
    assert graph.action("s2").model is s2_model
    assert [a.name for a in graph.outgoing(decision.id)] == ["s1B", "s2"]
    edit = graph.edits[-1]
    assert edit.kind == "extend" and graph.revision == 2
    assert edit.anomaly["t_thresh"] == small_anomaly.t_thresh
    assert edit.anomaly["modality"] == "gripper"


def test_add_action_names_next_free_number(extended_graph, s2_model):
    name = extended_graph.add_action("ds1", s2_model)
    assert name == "s3"
    assert extended_graph.action("s3").source == "ds1"


def test_refine_replaces_model_and_logs(s1_model):
    graph = TaskGraph.from_action(s1_model)
    heavy = grasp_and_lift(width=0.04, load_kg=1.0, seed=3)
    graph.refine("s1", heavy)
    refined = graph.action("s1").model
    assert len(refined.trials) == len(s1_model.trials) + 1
    assert refined.n_steps == s1_model.n_steps
    assert graph.action("s1").origin == "refinement"
    assert graph.edits[-1].kind == "refine" and graph.revision == 2


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda g, m: g.split("s9", 10, modality="pose"), "unknown action 's9'"),
        (lambda g, m: g.split("s1B", 0, modality="pose"), r"t must be in \(0, \d+\)"),
        (lambda g, m: g.split("s1B", 10**6, modality="pose"), r"t must be in \(0, \d+\)"),
        (lambda g, m: g.split("s1B", 10, modality="vision"), "modality must be one of"),
        (lambda g, m: g.add_action("start", m), "is a start node, not a decision state"),
        (lambda g, m: g.add_action("ds7", m), "unknown node 'ds7'"),
        (lambda g, m: g.add_action("ds1", "model"), "model must be an ActionModel"),
        (lambda g, m: g.add_action("ds1", m, name="s1A"), "exists already"),
        (lambda g, m: g.add_action("ds1", m, name="2 bad"), "must start with a letter"),
        (lambda g, m: g.extend("s1B", {"modality": "pose"}, m), "must carry 't_thresh'"),
        (
            lambda g, m: g.extend("s1B", {"t_thresh": 10**6, "modality": "pose"}, m),
            r"t must be in \(0, \d+\)",
        ),
        (lambda g, m: g.refine("s1B", np.zeros((3, 15))), "quaternion|at least"),
    ],
)
def test_invalid_edits_raise_and_change_nothing(extended_graph, s2_model, edit, message):
    before = snapshot(extended_graph)
    with pytest.raises(ValueError, match=message):
        edit(extended_graph, s2_model)
    assert snapshot(extended_graph) == before


@pytest.mark.parametrize("t", [1.5, "10", True, None])
def test_split_at_a_step_that_is_no_int_raises_type_error_and_changes_nothing(extended_graph, t):
    before = snapshot(extended_graph)
    with pytest.raises(TypeError, match="t must be an int, got"):
        extended_graph.split("s1B", t, modality="pose")
    assert snapshot(extended_graph) == before


def test_extend_rejects_anomaly_of_another_action(extended_graph, small_anomaly, s2_model):
    before = snapshot(extended_graph)
    with pytest.raises(GraphError, match="sensed in action 's1', not in 's1B'"):
        extended_graph.extend("s1B", small_anomaly, s2_model)
    assert snapshot(extended_graph) == before


def test_validation_rejects_bad_structures(s1_model):
    start, end = Node("start", "start"), Node("end", "end")
    with pytest.raises(GraphError, match="exactly one start node"):
        TaskGraph([end], [])
    with pytest.raises(GraphError, match="unknown target node 'nowhere'"):
        TaskGraph([start, end], [Action("s1", "start", "nowhere", s1_model)])
    with pytest.raises(GraphError, match="has no outgoing action"):
        TaskGraph([start, end], [])
    ds, ds2 = Node("ds1", "decision", modality="pose"), Node("ds2", "decision", modality="pose")
    with pytest.raises(GraphError, match="cycle through node 'ds1' with no back edge"):
        TaskGraph(
            [start, end, ds],
            [
                Action("s1", "start", "ds1", s1_model),
                Action("s2", "ds1", "ds1", s1_model),
                Action("s3", "ds1", "end", s1_model),
            ],
        )
    with pytest.raises(GraphError, match=r"not reachable from the start: \['ds1', 'ds2'\]"):
        TaskGraph(
            [start, end, ds, ds2],
            [
                Action("s1", "start", "end", s1_model),
                Action("s2", "ds1", "ds2", s1_model),
                Action("s3", "ds2", "ds1", s1_model),
                Action("s4", "ds2", "end", s1_model),
            ],
        )
    with pytest.raises(GraphError, match="has no modality"):
        TaskGraph(
            [start, end, Node("ds1", "decision")],
            [Action("s1", "start", "ds1", s1_model), Action("s2", "ds1", "end", s1_model)],
        )
    with pytest.raises(GraphError, match="duplicate node ids"):
        TaskGraph([start, start, end], [Action("s1", "start", "end", s1_model)])


def test_summary_lists_paths_and_decisions(extended_graph):
    text = extended_graph.summary()
    assert "start -> s1A -> s1B -> end" in text
    assert "start -> s1A -> s2 -> end" in text
    assert "ds1: decides on gripper" in text


def resampled(model, **changes):
    """A copy of ``model`` with some of its fields replaced (no refit)."""
    from cip_bt.learning import ActionModel

    fields = {
        "mean": model.mean,
        "cov": model.cov,
        "thresholds": model.thresholds,
        "trials": model.trials,
        "rate_hz": model.rate_hz,
        "components_per_second": model.components_per_second,
        "seed": model.seed,
        "noise_floor": model.noise_floor,
        "whitening": model.whitening,
    }
    fields.update(changes)
    return ActionModel(**fields)


def fourteen_d(model):
    return resampled(
        model,
        mean=model.mean[:, :14],
        cov=model.cov[:, :14, :14],
        trials=[t[:, :14] for t in model.trials],
        noise_floor=model.noise_floor[:14],
        whitening=model.whitening[:, :14, :14],
    )


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (fourteen_d, r"model has a mean of shape \(\d+, 14\); expected \(N, 15\)"),
        (lambda m: resampled(m, rate_hz=100.0), "model is sampled at 100.0 Hz; the graph's"),
        (
            lambda m: resampled(m, noise_floor=m.noise_floor * 2),
            r"model has another noise floor than the graph's action 's1A' \(dimensions \[0,",
        ),
        (
            lambda m: resampled(m, mean=np.where(np.arange(15) == 2, np.nan, m.mean)),
            "model mean holds NaN or inf",
        ),
        (
            lambda m: resampled(m, thresholds={**m.thresholds, "pose": float("nan")}),
            "model threshold pose must be finite and > 0",
        ),
        (
            lambda m: resampled(m, mean=m.mean.astype(np.float32)),
            "model mean must be float64",
        ),
        (lambda m: resampled(m, trials=[]), "model must hold a non-empty sequence of trials"),
    ],
)
def test_add_action_refuses_models_that_do_not_fit_the_graph(
    extended_graph, s2_model, make, message
):
    before = snapshot(extended_graph)
    with pytest.raises(GraphError, match=message):
        extended_graph.add_action("ds1", make(s2_model))
    assert snapshot(extended_graph) == before


def test_extend_and_from_action_refuse_models_that_do_not_fit(s1_model, small_anomaly, s2_model):
    graph = TaskGraph.from_action(s1_model)
    before = snapshot(graph)
    with pytest.raises(GraphError, match="model is sampled at 100.0 Hz"):
        graph.extend("s1", small_anomaly, resampled(s2_model, rate_hz=100.0))
    assert snapshot(graph) == before
    with pytest.raises(GraphError, match=r"model has a mean of shape"):
        TaskGraph.from_action(fourteen_d(s1_model))


def test_the_constructor_refuses_models_of_different_rates(s1_model):
    start, end, ds = Node("start", "start"), Node("end", "end"), Node("ds1", "decision", "pose")
    with pytest.raises(GraphError, match="action 's3' model is sampled at 100.0 Hz; action 's1'"):
        TaskGraph(
            [start, end, ds],
            [
                Action("s1", "start", "ds1", s1_model),
                Action("s2", "ds1", "end", s1_model),
                Action("s3", "ds1", "end", resampled(s1_model, rate_hz=100.0)),
            ],
        )


class _Opaque:
    pass


@pytest.mark.parametrize(
    ("anomaly", "message"),
    [
        ({"t_thresh": 150, "modality": "pose", "seen": {1, 2}}, r"anomaly\['seen'\]: a set"),
        ({"t_thresh": 150, "modality": "pose", "who": _Opaque()}, r"anomaly\['who'\]: a _Opaque"),
        (
            {"t_thresh": 150, "modality": "pose", "ratios": {"pose": float("nan")}},
            r"anomaly\['ratios'\]\['pose'\]: nan is not finite",
        ),
        ({"t_thresh": 150, "modality": "pose", "at": np.float64(np.inf)}, "inf is not finite"),
        ({"t_thresh": "150", "modality": "pose"}, "anomaly t_thresh must be an int, got str"),
        ({"t_thresh": 150, "modality": "pose", "who": "\ud800"}, "not valid Unicode text"),
        ([("t_thresh", 150)], "anomaly must carry 't_thresh'"),
    ],
)
def test_edits_refuse_anomalies_that_cannot_be_saved(extended_graph, s2_model, anomaly, message):
    before = snapshot(extended_graph)
    with pytest.raises(GraphError, match=message):
        extended_graph.extend("s1B", anomaly, s2_model)
    if isinstance(anomaly, dict) and isinstance(anomaly["t_thresh"], int):
        with pytest.raises(GraphError, match=message):
            extended_graph.add_action("ds1", s2_model, anomaly=anomaly)
        with pytest.raises(GraphError, match=message):
            extended_graph.split("s1B", 50, modality="pose", anomaly=anomaly)
        with pytest.raises(GraphError, match=message):
            extended_graph.refine("s1B", np.zeros((3, 15)), anomaly=anomaly)  # before the fit
    assert snapshot(extended_graph) == before


def test_the_edit_log_keeps_the_plain_form_of_an_anomaly(extended_graph, s2_model):
    anomaly = {"t_thresh": np.int64(150), "modality": "pose", "ratios": (np.float64(1.5), 2)}
    extended_graph.add_action("ds1", s2_model, anomaly=anomaly)
    kept = extended_graph.edits[-1].anomaly
    assert kept == {"t_thresh": 150, "modality": "pose", "ratios": [1.5, 2]}
    assert type(kept["t_thresh"]) is int and type(kept["ratios"][0]) is float


@pytest.mark.parametrize(
    ("nodes", "message"),
    [
        (
            lambda: [Node("start", "start", modality="pose"), Node("end", "end")],
            "start node 'start' has modality; only decision states have one",
        ),
        (lambda: [Node("start", "start"), Node("the end", "end")], "node id must start with"),
    ],
)
def test_the_constructor_checks_node_fields(s1_model, nodes, message):
    with pytest.raises(GraphError, match=message):
        TaskGraph(nodes(), [Action("s1", "start", "end", s1_model)])


@pytest.mark.parametrize(
    ("decision", "message"),
    [
        (dict(split_step=1.5), "split_step must be an int >= 1, got 1.5"),
        (dict(split_step=0), "split_step must be an int >= 1, got 0"),
        (dict(split_step=5), r"has split_step 5, fewer than the \d+ steps of its incoming"),
        (dict(position=(0.1, float("inf"), 0.0)), "position must be three finite numbers"),
        (dict(position=(0.1, 0.2)), "position must be three finite numbers"),
        (dict(modality=["pose"]), "modality must be one of"),
        (dict(split_action="2x"), "split_action must start with a letter"),
    ],
)
def test_the_constructor_checks_decision_states(s1_model, decision, message):
    fields = {"modality": "pose", **decision}
    with pytest.raises(GraphError, match=message):
        TaskGraph(
            [Node("start", "start"), Node("end", "end"), Node("ds1", "decision", **fields)],
            [Action("s1", "start", "ds1", s1_model), Action("s2", "ds1", "end", s1_model)],
        )


def test_the_constructor_checks_parameters_origins_and_the_edit_log(s1_model):
    nodes = [Node("start", "start"), Node("end", "end")]
    act = Action("s1", "start", "end", s1_model)
    with pytest.raises(GraphError, match=r"parameters: unknown key 'c8nsecutive'"):
        TaskGraph(nodes, [act], parameters={"c8nsecutive": 30})
    with pytest.raises(TypeError, match="parameters.alpha must be a number, got str '0.3'"):
        TaskGraph(nodes, [act], parameters={"alpha": "0.3"})
    with pytest.raises(GraphError, match=r"parameters.alpha must be in \(0, 1\), got 1.0"):
        TaskGraph(nodes, [act], parameters={"alpha": 1.0})
    with pytest.raises(GraphError, match="parameters.consecutive must be finite, got inf"):
        TaskGraph(nodes, [act], parameters={"consecutive": float("inf")})
    with pytest.raises(GraphError, match="origin must be one of"):
        TaskGraph(nodes, [Action("s1", "start", "end", s1_model, origin="bogus")])
    with pytest.raises(GraphError, match="action name must start with a letter"):
        TaskGraph(nodes, [Action("1s", "start", "end", s1_model)])
    with pytest.raises(GraphError, match="revision must be >= 0, got -1"):
        TaskGraph(nodes, [act], revision=-1)
    for revision in ("3", 3.0, True):
        with pytest.raises(TypeError, match="revision must be an int, got"):
            TaskGraph(nodes, [act], revision=revision)
    edits = [Edit(2, "create", "a"), Edit(2, "refine", "b")]
    with pytest.raises(GraphError, match=r"edits\[1\].revision must be in \(2, 3\]"):
        TaskGraph(nodes, [act], revision=3, edits=edits)
    with pytest.raises(GraphError, match=r"edits\[0\].kind must be one of"):
        TaskGraph(nodes, [act], revision=3, edits=[Edit(1, "undo", "a")])
    with pytest.raises(GraphError, match=r"edits\[0\].details\['x'\]: nan is not finite"):
        TaskGraph(nodes, [act], revision=3, edits=[Edit(1, "create", "a", {"x": float("nan")})])
