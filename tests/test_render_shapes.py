"""Pictures of merge nodes, loops and decision states on several modalities."""

from __future__ import annotations

import re

from cip_bt import render


def test_a_loop_is_drawn_as_a_dashed_back_edge_into_one_merge_node(loop_graph, tmp_path):
    files = render.render_task_graph(loop_graph, tmp_path / "loop")
    source = files[0].read_text()
    step = loop_graph.nodes["m1"].split_step
    assert re.search(rf'm1 \[label="m1\ns1A @ {step}".*lightskyblue', source)
    edges = re.findall(r"(\w+) -> (\w+) \[([^\]]*)\]", source)
    into_m1 = [attributes for _, target, attributes in edges if target == "m1"]
    assert len(into_m1) == 2  # one node, two incoming edges
    (back,) = [attributes for source_, target, attributes in edges if source_ == "ds1"
               and target == "m1"]  # fmt: skip
    assert "style=dashed" in back and "constraint=false" in back
    assert "back, <= 3 retries" in back
    assert files[2].read_bytes()[:4] == b"\x89PNG"


def test_a_shared_rest_is_one_node_with_two_incoming_solid_edges(merge_graph, tmp_path):
    source = render.task_graph_source(merge_graph).source
    edges = re.findall(r"(\w+) -> (\w+) \[([^\]]*)\]", source)
    into_m1 = [attributes for _, target, attributes in edges if target == "m1"]
    assert len(into_m1) == 2 and not any("dashed" in a for a in into_m1)


def test_a_decision_on_several_modalities_names_them(extended_graph, s2_model):
    anomaly = {"action": "s2", "t_thresh": 2, "t_anomaly": 31, "modality": "pose"}
    extended_graph.add_branch("ds1", s2_model, anomaly=anomaly)
    source = render.task_graph_source(extended_graph).source
    assert "ds1\ngripper+pose\ns1 @" in source


def test_the_compiled_loop_is_drawn_with_its_loop_and_back_leaf(loop_graph, tmp_path):
    source = render.render_tree(loop_graph, tmp_path / "tree")[0].read_text()
    for name in ("m1", "back to m1", "guard s3", "ds1"):
        assert name in source
