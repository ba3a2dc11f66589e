"""How deep and how large a BT.CPP XML may expand, checked before anything is built.

A few hundred bytes of XML can nest elements a thousand deep (a recursive builder runs
out of stack) or use subtrees that use subtrees two by two, so that 1.7 KB expands to
131,000 behaviours. :func:`check_xml` parses the text (no DTD, so no entities) and
measures, without recursion and with each ``<BehaviorTree>`` measured once, the depth
and the number of elements the tree expands to with every subtree in place; beyond
:data:`MAX_XML_DEPTH` or :data:`MAX_XML_BEHAVIOURS` the XML is refused with
:class:`~cip_bt.errors.XmlError` before a single behaviour exists. Raise them with
:func:`~cip_bt.btcpp.from_xml`'s ``max_depth`` and ``max_behaviours`` for a task that
needs more.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from cip_bt.btcpp.export import FORMAT
from cip_bt.errors import XmlError

MAX_XML_BYTES = 4 * 1024 * 1024
"""The longest XML text read."""
MAX_XML_DEPTH = 200
"""The deepest nesting of elements, subtrees expanded: an exported task nests two
levels per action along its longest path, so this is a path of some 100 actions."""
MAX_XML_BEHAVIOURS = 20_000
"""The most elements a tree expands to, each use of a subtree counted whole."""


def check_xml(
    text: str, *, max_depth: int = MAX_XML_DEPTH, max_behaviours: int = MAX_XML_BEHAVIOURS
) -> tuple[ET.Element, dict[str, ET.Element], str]:
    """Parse BT.CPP v4 XML and refuse it if it expands beyond the limits.

    Returns:
        The root element, the ``<BehaviorTree>`` definitions by ID, and the main tree's ID.

    Raises:
        XmlError: malformed, with a DTD, not BT.CPP v4, no main tree, a subtree that
            includes itself, or deeper or larger than the limits.
    """
    if len(text) > MAX_XML_BYTES:
        raise XmlError(f"XML: {len(text):,} characters, over the limit of {MAX_XML_BYTES:,}")
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise XmlError("XML: a document type declaration; BT.CPP XML has none")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise XmlError(f"XML: {exc}") from None
    if root.tag != "root" or root.get("BTCPP_format") != FORMAT:
        raise XmlError(f'XML: expected <root BTCPP_format="{FORMAT}">, got <{root.tag}>')
    trees = {tree.get("ID") or "": tree for tree in root.findall("BehaviorTree")}
    main = root.get("main_tree_to_execute")
    if main is None or main not in trees:
        raise XmlError(f"XML: main_tree_to_execute {main!r} is not a <BehaviorTree> ID")
    depth, size = _expanded(trees, main)
    if depth > max_depth:
        raise XmlError(
            f"XML: tree {main!r} nests {depth} deep with its subtrees, over the limit "
            f"{max_depth} (from_xml(..., max_depth=N) raises it)"
        )
    if size > max_behaviours:
        raise XmlError(
            f"XML: tree {main!r} expands to {size:,} behaviours with its subtrees, over the "
            f"limit {max_behaviours:,} (from_xml(..., max_behaviours=N) raises it)"
        )
    return root, trees, main


def _expanded(trees: dict[str, ET.Element], main: str) -> tuple[int, int]:
    """(depth, elements) of ``main`` with every subtree expanded, each tree measured once.

    A depth-first walk on an explicit stack, which is the path of subtrees being measured.
    """
    uses = {tree: list(dict.fromkeys(_subtrees(element))) for tree, element in trees.items()}
    measured: dict[str, tuple[int, int]] = {}
    path = [main]
    while path:
        tree = path[-1]
        child = next((s for s in uses[tree] if s in trees and s not in measured), None)
        if child is not None:
            if child in path:
                raise XmlError(f"XML: subtree {child!r} includes itself")
            path.append(child)
            continue
        path.pop()
        measured[tree] = _measure(trees[tree], measured)
    return measured[main]


def _subtrees(tree: ET.Element) -> list[str]:
    return [e.get("ID") or "" for e in tree.iter("SubTree")]


def _measure(tree: ET.Element, measured: dict[str, tuple[int, int]]) -> tuple[int, int]:
    """Depth and size of one tree whose subtrees are measured: an explicit stack."""
    deepest, size = 0, 0
    stack = [(child, 1) for child in tree]
    while stack:
        element, depth = stack.pop()
        inner = measured.get(element.get("ID") or "", (0, 0)) if element.tag == "SubTree" else None
        if inner is not None:
            deepest, size = max(deepest, depth + inner[0]), size + 1 + inner[1]
            continue
        deepest, size = max(deepest, depth), size + 1
        stack.extend((child, depth + 1) for child in element)
    return deepest, size
