"""Walking a compiled tree in py_trees' order without a generator per level.

``Behaviour.iterate`` yields every node after its children, recursively: a node at
depth d passes through d generators, so a walk costs the sum of the depths. A host
``BehaviourTree`` walks its whole tree so after every tick (for its visitors, even when
it has none), and a compiled task is deep: an action's sequence holds the subtree of
what follows it. :class:`FlatIterate` gives the behaviours of compiled trees an
``iterate`` that yields the same nodes in the same order from one list, built with a
stack in time linear in the number of nodes.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import cast

import py_trees

_DEFAULT = py_trees.behaviour.Behaviour.iterate


def post_order(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    """Every node of ``root``'s subtree in ``Behaviour.iterate``'s order (children
    first, left to right, then the node); a node with an ``iterate`` of its own keeps
    it for its subtree."""
    backwards = []
    stack = [root]
    while stack:
        node = stack.pop()
        walk = type(node).iterate
        if walk is _DEFAULT or walk is FlatIterate.iterate or node is root:
            backwards.append(node)
            stack.extend(node.children)
        else:
            backwards.extend(reversed(list(node.iterate())))
    backwards.reverse()
    return backwards


class FlatIterate:
    """Mixin for py_trees behaviours: ``iterate`` as py_trees', from one list."""

    children: list[py_trees.behaviour.Behaviour]

    def iterate(self, direct_descendants: bool = False) -> Iterator[py_trees.behaviour.Behaviour]:
        """This node's subtree, children first, as ``Behaviour.iterate`` yields it.

        Args:
            direct_descendants: only the children, then this node.
        """
        node = cast(py_trees.behaviour.Behaviour, self)
        if direct_descendants:
            return iter([*node.children, node])
        return iter(post_order(node))
