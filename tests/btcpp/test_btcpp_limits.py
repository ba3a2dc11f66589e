"""Hostile BT.CPP XML: depth and expansion are measured before anything is built."""

from __future__ import annotations

import pytest

from cip_bt.btcpp import from_xml, to_xml
from cip_bt.btcpp.compare import box_robot
from cip_bt.errors import CipBtError, XmlError

HEAD = '<root BTCPP_format="4" main_tree_to_execute="T0">'


def doubling(levels: int) -> str:
    """Each subtree uses the next twice: a few hundred bytes, 2**levels leaves."""
    trees = [
        f'<BehaviorTree ID="T{k}"><Sequence><SubTree ID="T{k + 1}"/><SubTree ID="T{k + 1}"/>'
        "</Sequence></BehaviorTree>"
        for k in range(levels)
    ]
    trees.append(f'<BehaviorTree ID="T{levels}"><AlwaysSuccess/></BehaviorTree>')
    return HEAD + "".join(trees) + "</root>"


def test_deep_nesting_is_refused_without_recursion(box_graph):
    text = HEAD + '<BehaviorTree ID="T0">' + "<Sequence>" * 1000 + "<AlwaysSuccess/>"
    text += "</Sequence>" * 1000 + "</BehaviorTree></root>"
    with pytest.raises(XmlError, match="nests 1001 deep with its subtrees, over the limit 200"):
        from_xml(text, box_graph, box_robot(box_graph, "wide-light"))


def test_subtrees_doubling_are_refused_before_they_are_built(box_graph):
    text = doubling(16)
    assert len(text) < 2000
    with pytest.raises(XmlError, match="expands to 262,141 behaviours") as refused:
        from_xml(text, box_graph, box_robot(box_graph, "wide-light"))
    assert isinstance(refused.value, CipBtError) and "max_behaviours=N" in str(refused.value)
    small = from_xml(doubling(5), box_graph, box_robot(box_graph, "wide-light"))
    assert sum(1 for b in small.iterate() if b.name == "AlwaysSuccess") == 32
    with pytest.raises(XmlError, match="over the limit 50"):
        from_xml(doubling(5), box_graph, box_robot(box_graph, "wide-light"), max_behaviours=50)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (HEAD + '<!DOCTYPE r [<!ENTITY a "aaaa">]><BehaviorTree ID="T0"/></root>',
         "document type declaration"),
        (HEAD + '<BehaviorTree ID="T0"><SubTree ID="T1"/></BehaviorTree>'
         '<BehaviorTree ID="T1"><SubTree ID="T0"/></BehaviorTree></root>', "'T0' includes itself"),
        ("<root", "XML: "),
    ],
)
def test_malformed_xml_is_an_xml_error(box_graph, text, message):
    with pytest.raises(XmlError, match=message):
        from_xml(text, box_graph, box_robot(box_graph, "wide-light"))


def test_the_export_is_well_within_the_limits(box_graph):
    assert from_xml(to_xml(box_graph), box_graph, box_robot(box_graph, "wide-light"))
