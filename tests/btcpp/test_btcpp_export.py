"""The BehaviorTree.CPP v4 XML of a task graph, checked with xml.etree alone."""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET

import pytest

from cip_bt.btcpp import chosen_key, node_types, to_xml, write_xml
from cip_bt.btcpp.export import NO_BRANCH

BUILT_IN = {"Sequence", "AlwaysSuccess", "SubTree"} | {f"Switch{n}" for n in range(2, 7)}


def tree_elements(root: ET.Element, tag: str | None = None) -> list[ET.Element]:
    """The elements inside the <BehaviorTree> definitions (not the node model)."""
    return [e for tree in root.findall("BehaviorTree") for e in tree.iter(tag) if e is not tree]


def used_types(root: ET.Element) -> set[str]:
    """Every node type used in the trees: tags, and the IDs of subtrees."""
    return {e.get("ID") if e.tag == "SubTree" else e.tag for e in tree_elements(root)}


def test_box_sorting_xml_structure(box_graph):
    root = ET.fromstring(to_xml(box_graph))
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "box-sorting"
    trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
    assert set(trees) == {"box-sorting", "CipDecide.ds1"}
    assert [(e.tag, e.get("name")) for e in trees["CipDecide.ds1"]] == [
        ("CipChoose.ds1", "decide ds1")
    ]
    (task,) = list(trees["box-sorting"])
    assert (task.tag, task.get("name")) == ("Sequence", "s1A")
    track, decision = list(task)
    assert (track.tag, track.attrib) == ("CipTrack.s1A", {"name": "track s1A"})
    assert (decision.tag, decision.get("name")) == ("Sequence", "ds1")
    decide, switch = list(decision)
    assert decide.attrib == {
        "ID": "CipDecide.ds1",
        "name": "decide ds1",
        "modality": "gripper",
        "chosen": "{ds1_chosen}",
    }
    assert switch.tag == "Switch2" and switch.get("variable") == "{" + chosen_key("ds1") + "}"
    assert (switch.get("case_1"), switch.get("case_2")) == ("s1B", "s2")
    s1b, s2, default = list(switch)
    assert [c.get("name") for c in s1b] == ["track s1B", "end after s1B"]
    assert [c.get("name") for c in s2] == ["track s2", "end after s2"]
    assert default.tag == NO_BRANCH
    # every action is tracked exactly once, by its own node type
    tracked = [e.tag for e in tree_elements(root) if e.tag.startswith("CipTrack.")]
    assert sorted(tracked) == sorted(f"CipTrack.{a}" for a in box_graph.actions)


def test_node_model_covers_every_node_type_used_with_every_port(box_graph):
    root = ET.fromstring(to_xml(box_graph))
    (models,) = root.findall("TreeNodesModel")
    modelled = {m.get("ID"): m for m in models}
    used = used_types(root)
    assert used - BUILT_IN == set(modelled)
    assert set(modelled) == set(node_types(box_graph)) | {"CipDecide.ds1"}
    # the ports of every subtree instance are the ports its model declares
    for element in tree_elements(root, "SubTree"):
        declared = {p.get("name") for p in modelled[element.get("ID")] if p.tag.endswith("_port")}
        assert set(element.attrib) - {"ID", "name"} == declared
    directions = {p.get("name"): p.tag for p in modelled["CipDecide.ds1"]}
    assert directions == {"modality": "input_port", "chosen": "output_port"}
    assert [m.get("ID") for m in models] == sorted(modelled)  # as BT.CPP writes them


def test_a_decision_with_seven_branches_nests_switches(wide_graph):
    root = ET.fromstring(to_xml(wide_graph))
    outer = next(root.iter("Switch5"))
    inner = list(outer)[-1]
    assert inner.tag == "Switch2" and list(inner)[-1].tag == NO_BRANCH
    cases = [s.get(f"case_{i}") for s in (outer, inner) for i in range(1, 6) if s.get(f"case_{i}")]
    assert cases == [a.name for a in wide_graph.outgoing("ds1")]
    assert inner.get("variable") == outer.get("variable") == "{ds1_chosen}"


def test_a_single_branch_follows_its_decision_without_switch(single_graph):
    root = ET.fromstring(to_xml(single_graph))
    decision = next(e for e in root.iter("Sequence") if e.get("name") == "ds1")
    assert [c.get("ID") or c.get("name") for c in decision] == ["CipDecide.ds1", "s1B"]
    assert not [e for e in root.iter() if e.tag.startswith("Switch")]


def test_wrong_type_is_refused():
    with pytest.raises(TypeError, match="TaskGraph"):
        to_xml("box-sorting")


def test_write_xml_replaces_whole_file(box_graph, tmp_path):
    path = write_xml(box_graph, tmp_path / "sub" / "task.xml")
    assert path.read_text(encoding="utf-8") == to_xml(box_graph)
    with pytest.raises(TypeError):
        write_xml(None, path)
    assert path.read_text(encoding="utf-8") == to_xml(box_graph)
    assert [p.name for p in path.parent.iterdir()] == ["task.xml"]


def test_a_failed_write_leaves_the_previous_file(box_graph, single_graph, tmp_path, monkeypatch):
    path = write_xml(box_graph, tmp_path / "task.xml")

    def refuse(*args):
        raise OSError("disk full")

    monkeypatch.setattr("cip_bt.atomic.os.replace", refuse)
    with pytest.raises(OSError, match="disk full"):
        write_xml(single_graph, path)
    assert path.read_text(encoding="utf-8") == to_xml(box_graph)
    assert [p.name for p in tmp_path.iterdir()] == ["task.xml"]


def test_without_the_extra_register_says_what_to_install(monkeypatch):
    import sys

    import cip_bt.btcpp

    monkeypatch.setitem(sys.modules, "behaviortreepy", None)
    monkeypatch.delitem(sys.modules, "cip_bt.btcpp.nodes", raising=False)
    if "register" in vars(cip_bt.btcpp):  # cached by an earlier import
        monkeypatch.delattr(cip_bt.btcpp, "register")
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'cip-bt\[btcpp\]'"):
        cip_bt.btcpp.register  # noqa: B018


def test_the_written_xml_is_as_readable_as_any_new_file(box_graph, tmp_path):
    old = os.umask(0o022)
    try:
        path = write_xml(box_graph, tmp_path / "task.xml")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


# BehaviorTree.CPP 4.8.2's writeTreeNodesModelXML (xml_parsing.cpp, addNodeModelToXML):
# one element per node type, named by its kind, with the attribute ID; one element per
# port, named by its direction, with name, type and (if any) default, the description as
# its text; metadata as <MetadataFields><Metadata key="value"/>...</MetadataFields>.
MODEL_KINDS = {"Action", "Condition", "Control", "Decorator", "SubTree"}
PORT_DIRECTIONS = {"input_port", "output_port", "inout_port"}
PORT_ATTRIBUTES = {"name", "type", "default"}


@pytest.mark.parametrize("graph_name", ["box_graph", "wide_graph", "single_graph"])
def test_the_node_model_is_written_as_btcpp_writes_it_for_groot2(request, graph_name):
    root = ET.fromstring(to_xml(request.getfixturevalue(graph_name)))
    (models,) = root.findall("TreeNodesModel")
    assert root[-1] is models and len(models) > 0
    for model in models:
        assert model.tag in MODEL_KINDS and set(model.attrib) == {"ID"}
        for child in model:
            if child.tag == "MetadataFields":
                assert all(m.tag == "Metadata" and len(m.attrib) == 1 for m in child)
                continue
            assert child.tag in PORT_DIRECTIONS and "name" in child.attrib
            assert set(child.attrib) <= PORT_ATTRIBUTES and len(child) == 0 and child.text
    defined = {t.get("ID") for t in root.findall("BehaviorTree")}
    subtrees = {m.get("ID") for m in models if m.tag == "SubTree"}
    assert subtrees <= defined  # Groot2 opens each subtree model as a tree of its own
