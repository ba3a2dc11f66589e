"""The learned task in BehaviorTree.CPP v4: XML export, node types, and the way back.

* :func:`to_xml` / :func:`write_xml`: the compiled tree as BT.CPP v4 XML (Groot2 opens
  it with every node type known); needs only the standard library.
* :func:`register`: the CIP node types in a ``behaviortreepy.BehaviorTreeFactory``, so
  ``factory.create_tree_from_text(to_xml(graph))`` runs the task in BT.CPP with the
  py_trees behaviours inside (needs the ``btcpp`` extra: ``pip install cip-bt[btcpp]``).
* :func:`from_xml`: the py_trees tree of an exported (or edited) XML.
"""

from __future__ import annotations

import importlib
from typing import Any

from cip_bt.btcpp.export import chosen_key, node_types, to_xml, write_xml
from cip_bt.btcpp.load import from_xml

_LAZY = {"register": "cip_bt.btcpp.nodes", "CipNodes": "cip_bt.btcpp.nodes"}

__all__ = ["CipNodes", "chosen_key", "from_xml", "node_types", "register", "to_xml", "write_xml"]


def __getattr__(name: str) -> Any:
    # behaviortreepy is optional: import the node types only when asked for
    if name in _LAZY:
        try:
            module = importlib.import_module(_LAZY[name])
        except ModuleNotFoundError as exc:
            if exc.name != "behaviortreepy":
                raise
            raise ModuleNotFoundError(
                f"cip_bt.btcpp.{name} needs BehaviorTree.CPP's Python bindings: "
                "pip install 'cip-bt[btcpp]'",
                name=exc.name,
            ) from exc
        value = getattr(module, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cip_bt.btcpp' has no attribute {name!r}")
