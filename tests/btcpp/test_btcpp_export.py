"""The BehaviorTree.CPP v4 XML of a task graph, checked with xml.etree alone."""

from __future__ import annotations

import os
import stat
import xml.etree.ElementTree as ET

import pytest

from cip_bt.btcpp import NODE_TYPES, chosen_key, to_xml, write_xml
from cip_bt.btcpp.export import ACTION, DECIDE, NO_BRANCH

BUILT_IN = {"Sequence", "AlwaysSuccess", "SubTree"} | {f"Switch{n}" for n in range(2, 7)}


def tree_elements(root: ET.Element, tag: str | None = None) -> list[ET.Element]:
    """The elements inside the <BehaviorTree> definitions (not the node model)."""
    return [e for tree in root.findall("BehaviorTree") for e in tree.iter(tag) if e is not tree]


def node_types(root: ET.Element) -> set[str]:
    """Every node type used in the trees: tags, and the IDs of subtrees."""
    return {e.get("ID") if e.tag == "SubTree" else e.tag for e in tree_elements(root)}


def test_box_sorting_xml_structure(box_graph):
    root = ET.fromstring(to_xml(box_graph))
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "box-sorting"
    trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
    assert set(trees) == {"box-sorting", ACTION, DECIDE}
    (task,) = list(trees["box-sorting"])
    assert (task.tag, task.get("name")) == ("Sequence", "s1A")
    track, decision = list(task)
    assert track.attrib == {"ID": ACTION, "name": "track s1A", "action": "s1A"}
    assert (decision.tag, decision.get("name")) == ("Sequence", "ds1")
    decide, switch = list(decision)
    assert decide.attrib == {
        "ID": DECIDE,
        "name": "decide ds1",
        "decision": "ds1",
        "modality": "gripper",
        "chosen": "{ds1_chosen}",
    }
    assert switch.tag == "Switch2" and switch.get("variable") == "{" + chosen_key("ds1") + "}"
    assert (switch.get("case_1"), switch.get("case_2")) == ("s1B", "s2")
    s1b, s2, default = list(switch)
    assert [c.get("name") for c in s1b] == ["track s1B", "end after s1B"]
    assert [c.get("name") for c in s2] == ["track s2", "end after s2"]
    assert default.tag == NO_BRANCH
    # every action is tracked exactly once
    tracked = [e.get("action") for e in tree_elements(root, "SubTree") if e.get("ID") == ACTION]
    assert sorted(tracked) == sorted(box_graph.actions)


def test_node_model_covers_every_node_type_used(box_graph):
    root = ET.fromstring(to_xml(box_graph))
    (models,) = root.findall("TreeNodesModel")
    modelled = {m.get("ID"): m for m in models}
    used = node_types(root)
    assert used - BUILT_IN == set(modelled)
    assert set(NODE_TYPES) <= set(modelled)
    # the ports of every subtree instance are the ports its model declares
    for element in tree_elements(root, "SubTree"):
        declared = {p.get("name") for p in modelled[element.get("ID")]}
        assert set(element.attrib) - {"ID", "name"} == declared
    directions = {p.get("name"): p.tag for p in modelled[DECIDE]}
    assert directions == {
        "decision": "input_port",
        "modality": "input_port",
        "chosen": "output_port",
    }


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
    assert [c.get("ID") or c.get("name") for c in decision] == [DECIDE, "s1B"]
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
