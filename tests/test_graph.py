"""Tests of the task graph: construction, edits, validation, the edit log."""

from __future__ import annotations

import numpy as np
import pytest

from cip_bt.graph import Action, GraphError, Node, TaskGraph
from cip_bt.learning.synthetic import grasp_and_lift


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
    assert graph.action("s1").duration == pytest.approx(s1_model.n_steps / 50.0)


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
        (lambda g, m: g.split("s1B", 1.5, modality="pose"), "t must be an integer"),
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
    with pytest.raises(GraphError, match="exactly one incoming action, has"):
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
