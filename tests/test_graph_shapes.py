"""Decision states with many branches, merges and loops: the edits, the rules of
cip_bt.graph.edits and the checks at the door."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest
from shapes import HOVER, REJOIN, rejoining

from cip_bt.graph import (
    DEFAULT_PARAMETERS,
    DEFAULT_RETRIES,
    MERGE_THRESHOLD,
    Action,
    GraphError,
    Node,
    TaskGraph,
)
from cip_bt.graph.edits import end_state, step_ratios

E = int(DEFAULT_PARAMETERS["consecutive"])


def snapshot(graph: TaskGraph):
    return (dict(graph.nodes), dict(graph.actions), graph.revision, list(graph.edits))


def early(action: str, t_thresh: int, modality: str = "gripper") -> dict:
    return {
        "action": action,
        "t_thresh": t_thresh,
        "t_anomaly": t_thresh + E - 1,
        "modality": modality,
    }


# -- a new branch, or a split ------------------------------------------------------------


@pytest.mark.parametrize(
    ("action", "t_thresh", "expected"),
    [("s2", 0, "ds1"), ("s2", E - 1, "ds1"), ("s2", E, None), ("s1B", 3, "ds1"), ("s1A", 3, None)],
)
def test_an_anomaly_early_in_a_branch_calls_for_a_new_branch_later_ones_for_a_split(
    extended_graph, action, t_thresh, expected
):
    assert extended_graph.branch_decision(early(action, t_thresh)) == expected


def test_a_new_branch_joins_the_decision_state_instead_of_splitting(extended_graph, s2_model):
    before = dict(extended_graph.nodes)
    name = extended_graph.add_branch("ds1", s2_model, anomaly=early("s2", 5))
    assert name == "s3"
    assert [a.name for a in extended_graph.outgoing("ds1")] == ["s1B", "s2", "s3"]
    assert extended_graph.decisions == [before["ds1"]]  # no new decision state
    assert extended_graph.nodes["ds1"].modalities == ("gripper",)
    assert extended_graph.action("s3").target == "end"
    assert extended_graph.action("s3").origin == "extension"
    edit = extended_graph.edits[-1]
    assert edit.kind == "add_branch" and edit.anomaly["action"] == "s2"
    assert edit.details["branches"] == ["s1B", "s2", "s3"]
    assert "as branch 3 of ds1 (gripper)" in edit.summary


def test_an_anomaly_of_another_modality_adds_it_to_the_state(extended_graph, s2_model):
    extended_graph.add_branch("ds1", s2_model, anomaly=early("s1B", 2, "wrench"))
    node = extended_graph.nodes["ds1"]
    assert node.modalities == ("gripper", "wrench") and node.modality == "gripper"
    assert node.to_dict()["modalities"] == ["gripper", "wrench"]
    assert "ds1: decides on gripper+wrench" in extended_graph.summary()
    extended_graph.add_branch("ds1", s2_model, anomaly=early("s2", 2, "wrench"))
    assert extended_graph.nodes["ds1"].modalities == ("gripper", "wrench")  # once


@pytest.mark.parametrize(
    ("anomaly", "message"),
    [
        (early("s1A", 3), "not in a branch of 'ds1'"),
        (early("nowhere", 3), "not in a branch of 'ds1'"),
        (early("s2", 3, "vision"), "anomaly modality"),
        ({"t_thresh": 3}, "must carry 'modality'"),
    ],
)
def test_add_branch_refuses_and_changes_nothing(extended_graph, s2_model, anomaly, message):
    before = snapshot(extended_graph)
    with pytest.raises(GraphError, match=message):
        extended_graph.add_branch("ds1", s2_model, anomaly=anomaly)
    assert snapshot(extended_graph) == before


# -- the merge test ----------------------------------------------------------------------


def test_the_merge_test_finds_the_state_a_back_off_returns_to(extended_graph, s1_model, s2_model):
    back = rejoining(s2_model.mean, s1_model.mean[HOVER], seed=3)
    extended_graph.add_action("ds1", back, name="s3")
    match = extended_graph.merge_match("s3")
    assert match is not None and match.into == "s1A" and match.loop and match.node is None
    assert abs(match.step - HOVER) <= 5  # the mean of the last samples, at rest there
    assert set(match.ratios) == {"pose", "wrench", "gripper"}
    assert match.distance == max(match.ratios.values()) <= MERGE_THRESHOLD
    # The match is the step whose largest ratio is smallest, among the steps allowed.
    worst = step_ratios(extended_graph.action("s1A"), end_state(extended_graph.action("s3")))
    allowed = worst.max(axis=1)[E : extended_graph.action("s1A").n_steps - E]
    assert match.distance == pytest.approx(allowed.min())
    assert "s3 ends where s1A step" in match.describe() and "a loop back" in match.describe()


def test_the_merge_test_finds_a_state_downstream(extended_graph, small_anomaly, s2_model):
    tail = extended_graph.action("s1B").model.mean
    extended_graph.add_action("ds1", rejoining(s2_model.mean, tail[REJOIN], seed=4), name="s4")
    match = extended_graph.merge_match("s4")
    assert match is not None and match.into == "s1B" and not match.loop
    assert abs(match.step - REJOIN) <= 5


def test_an_action_that_ends_where_the_task_ends_is_offered_no_merge(extended_graph):
    assert extended_graph.merge_match("s2") is None  # the end state matches: end node
    assert extended_graph.merge_match("s1B") is None


def test_no_merge_is_offered_where_no_state_is_within_the_thresholds(
    extended_graph, s1_model, s2_model
):
    far = s1_model.mean[HOVER].copy()
    far[:3] += [0.0, 0.0, 0.05]  # 5 cm above anything the task has been
    extended_graph.add_action("ds1", rejoining(s2_model.mean, far, seed=5), name="s3")
    assert extended_graph.merge_match("s3") is None


def test_neither_the_start_nor_steps_too_near_a_split_qualify(extended_graph, s1_model, s2_model):
    home = rejoining(s2_model.mean, s1_model.mean[2], seed=6)  # back where the task began
    extended_graph.add_action("ds1", home, name="s3")
    match = extended_graph.merge_match("s3")
    assert match is None or match.step >= E


# -- merging ---------------------------------------------------------------------------


def test_merging_into_an_earlier_state_makes_a_loop_with_the_default_limit(loop_graph):
    graph = loop_graph
    m1 = graph.nodes["m1"]
    assert m1.kind == "merge" and m1.split_action == "s1A" and m1.modality is None
    assert m1.modalities == () and len(m1.position) == 3
    assert [a.name for a in graph.incoming("m1")] == ["s1AA", "s3"]
    assert graph.action("s3").retries == DEFAULT_RETRIES and graph.action("s3").back_edge
    assert graph.back_edges == [graph.action("s3")] and graph.merges == [m1]
    assert graph.action("s1AB").target == "ds1" and graph.action("s1AB").retries is None
    assert graph.paths() == [["s1AA", "s1AB", "s1B"], ["s1AA", "s1AB", "s3"]]
    text = graph.summary()
    assert "start -> s1AA -> s1AB -> s3 -> back to m1" in text
    assert "m1: merges s1AA, s3 (split of s1A at step" in text
    assert "s3 leads back to m1 (up to 3 retries)" in text
    edit = graph.edits[-1]
    assert edit.kind == "merge" and edit.details["loop"] is True
    assert edit.details["retries"] == DEFAULT_RETRIES and edit.details["node"] == "m1"
    assert re.search(r"s1AA -> m1 -> s1AB; s3 -> m1 \(back edge, up to 3 retries\)", edit.summary)


def test_merging_downstream_shares_the_rest_of_the_task(merge_graph):
    graph = merge_graph
    assert [a.name for a in graph.incoming("m1")] == ["s1BA", "s4"]
    assert graph.action("s4").retries is None and graph.back_edges == []
    assert graph.paths() == [["s1A", "s1BA", "s1BB"], ["s1A", "s4", "s1BB"]]
    assert graph.edits[-1].details["loop"] is False


def test_merging_at_step_0_of_a_branch_ends_at_its_decision_state(extended_graph, s2_model):
    extended_graph.add_action("ds1", s2_model, name="s3")
    assert extended_graph.merge("s3", "s2", 0) == "ds1"
    assert extended_graph.action("s3").target == "ds1"
    assert extended_graph.action("s3").retries == DEFAULT_RETRIES  # ds1 comes before s3
    assert len(extended_graph.nodes) == 3


@pytest.mark.parametrize(
    ("merge", "message"),
    [
        (lambda g: g.merge("s2", "s2", 50), "into itself"),
        (lambda g: g.merge("s1A", "s1B", 50), "only an action that ends the task"),
        (lambda g: g.merge("s2", "nowhere", 50), "unknown action 'nowhere'"),
        (lambda g: g.merge("s2", "s1B", 10**6), r"t must be in \(0, \d+\)"),
        (lambda g: g.merge("s2", "s1A", 0), r"t must be in \(0, \d+\)"),  # the start
        (lambda g: g.merge("s2", "s1B", 50, retries=2), "makes no loop"),
        (lambda g: g.merge("s2", "s1A", 50, retries=0), "retries must be None or an int >= 1"),
    ],
)
def test_invalid_merges_raise_and_change_nothing(extended_graph, merge, message):
    before = snapshot(extended_graph)
    with pytest.raises(GraphError, match=message):
        merge(extended_graph)
    assert snapshot(extended_graph) == before


def test_a_back_edge_extended_keeps_its_limit_on_the_tail(loop_graph, s2_model):
    before = snapshot(loop_graph)
    with pytest.raises(GraphError, match="decision state 'ds2' has only back edges leaving"):
        loop_graph.split("s3", 40, modality="pose")  # nothing would lead on from ds2
    assert snapshot(loop_graph) == before
    loop_graph.extend("s3", early("s3", 40, "pose"), s2_model, name="s5")
    assert loop_graph.action("s3A").retries is None and loop_graph.action("s3A").target == "ds2"
    assert loop_graph.action("s3B").retries == DEFAULT_RETRIES
    assert loop_graph.action("s3B").target == "m1"
    assert loop_graph.action("s5").target == "end"


# -- the checks at the door ------------------------------------------------------------


def _rebuilt(graph: TaskGraph, *, nodes=None, actions=None) -> TaskGraph:
    return TaskGraph(
        nodes if nodes is not None else graph.nodes.values(),
        actions if actions is not None else graph.actions.values(),
    )


def test_the_checks_accept_what_the_edits_made(loop_graph, merge_graph):
    for graph in (loop_graph, merge_graph):
        assert _rebuilt(graph).paths() == graph.paths()


def test_cycles_are_accepted_only_through_bounded_back_edges(loop_graph, merge_graph):
    actions = dict(loop_graph.actions)
    unbounded = {**actions, "s3": replace(actions["s3"], retries=None)}
    with pytest.raises(GraphError, match="cycle through node .* with no back edge"):
        _rebuilt(loop_graph, actions=unbounded.values())
    only_back = {**actions, "s1B": replace(actions["s1B"], target="m1", retries=1)}
    with pytest.raises(GraphError, match="only back edges leaving it"):
        _rebuilt(loop_graph, actions=only_back.values())
    onward = {**merge_graph.actions, "s4": replace(merge_graph.action("s4"), retries=2)}
    with pytest.raises(GraphError, match="back edge 's4' .* which does not come before it"):
        _rebuilt(merge_graph, actions=onward.values())


def test_a_loop_must_enclose_its_back_edge(s1_model):
    # start -a-> d1 -{b-> m -y-> x, c-> x}, x -z-> end: m comes before x, but the path
    # through c reaches x without m, so a back edge from x to m encloses nothing.
    nodes = [
        Node("start", "start"),
        Node("end", "end"),
        Node("d1", "decision", modality="pose"),
        Node("m", "merge"),
        Node("x", "decision", modality="pose"),
    ]
    links = [("a", "start", "d1"), ("b", "d1", "m"), ("c", "d1", "x"), ("y", "m", "x")]
    actions = [Action(n, s, t, s1_model) for n, s, t in [*links, ("z", "x", "end")]]
    with pytest.raises(GraphError, match="merge node 'm' must have two or more incoming"):
        TaskGraph(nodes, actions)
    back = Action("w", "x", "m", s1_model, retries=1)
    with pytest.raises(GraphError, match="reaches 'x' without passing 'm'; a loop must enclose"):
        TaskGraph(nodes, [*actions, back])
    # start -a-> m -y-> x -z-> end, x -w-> m: m comes before x on every path.
    nodes = [nodes[0], nodes[1], Node("m", "merge"), Node("x", "decision", modality="pose")]
    ahead = [Action(n, s, t, s1_model) for n, s, t in [("a", "start", "m"), ("y", "m", "x")]]
    ahead.append(Action("z", "x", "end", s1_model))
    graph = TaskGraph(nodes, [*ahead, back])
    assert graph.back_edges == [back] and graph.paths() == [["a", "y", "z"], ["a", "y", "w"]]
    with pytest.raises(GraphError, match="back edge 'w' .* leads to the end node 'end'"):
        TaskGraph(
            nodes[:2] + [Node("m", "decision", modality="pose"), nodes[3]],
            [*ahead, replace(back, target="end")],
        )


@pytest.mark.parametrize(
    ("node", "message"),
    [
        (Node("m1", "merge", modality="pose"), "merge node 'm1' has modality"),
        (Node("start", "start", modalities=("pose",)), "start node 'start' has modality"),
        (Node("ds1", "decision", modalities=("pose", "pose")), "names a modality twice"),
        (Node("ds1", "decision", modality="pose", modalities=("wrench", "pose")), "first of"),
        (Node("ds1", "decision", modalities=("pose", "taste")), "modality must be one of"),
    ],
)
def test_bad_nodes_are_refused(extended_graph, node, message):
    nodes = {**extended_graph.nodes, node.id: node}
    with pytest.raises(GraphError, match=message):
        _rebuilt(extended_graph, nodes=nodes.values())


def test_a_merge_node_joins_two_actions_or_more(merge_graph):
    actions = [a for a in merge_graph.actions.values() if a.name != "s4"]
    actions = [replace(a, target="end") if a.name == "s1BA" else a for a in actions]
    actions.append(replace(merge_graph.action("s4"), target="end"))
    with pytest.raises(GraphError, match="merge node 'm1' must have two or more incoming"):
        _rebuilt(
            merge_graph,
            actions=[a for a in actions if a.name != "s1BA"]
            + [replace(merge_graph.action("s1BA"), target="m1")],
        )


def test_retries_must_be_a_positive_int(loop_graph):
    for bad in (0, -1, 1.5, True, "3"):
        actions = {**loop_graph.actions, "s3": replace(loop_graph.action("s3"), retries=bad)}
        with pytest.raises(GraphError, match="retries must be None or an int >= 1"):
            _rebuilt(loop_graph, actions=actions.values())


def test_node_keeps_modality_and_modalities_in_step():
    assert Node("ds1", "decision", modality="pose").modalities == ("pose",)
    assert Node("ds1", "decision", modalities=("pose", "wrench")).modality == "pose"
    assert Node("ds1", "decision", modality="pose").to_dict()["modality"] == "pose"
    assert "modalities" not in Node("ds1", "decision", modality="pose").to_dict()
    node = Node("ds1", "decision", modalities=("gripper", "pose"), split_step=3)
    assert Node.from_dict(node.to_dict()) == node
    merge = Node("m1", "merge", split_action="s1", split_step=3, position=(0.1, 0.2, 0.3))
    assert merge.to_dict() == {
        "id": "m1",
        "kind": "merge",
        "split_action": "s1",
        "split_step": 3,
        "position": [0.1, 0.2, 0.3],
    }
    assert Node.from_dict(merge.to_dict()) == merge


def test_action_writes_retries_only_for_a_back_edge(loop_graph):
    assert "retries" not in loop_graph.action("s1B").to_dict()
    back = loop_graph.action("s3")
    assert back.to_dict()["retries"] == DEFAULT_RETRIES
    assert Action.from_dict(back.to_dict(), back.model) == back
    assert np.shares_memory(back.model.mean, loop_graph.action("s3").model.mean)
