"""Files that ship inside the package: robot descriptions and learned task graphs.

They are package data, so they are found the same way in a source checkout, an editable
install and a regular (wheel) install.
"""

from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent
"""The folder of the shipped files."""

ROBOTS_DIR = DATA_DIR / "robots"
"""Robot descriptions (``<robot>.yaml``)."""

TREES_DIR = DATA_DIR / "trees"
"""Learned task graphs, one folder (``graph.yaml`` + ``models.npz``) per scene."""


def shipped_trees() -> dict[str, Path]:
    """The shipped task graphs by name (the name of the scene they solve), sorted."""
    if not TREES_DIR.is_dir():
        return {}
    return {
        folder.name: folder
        for folder in sorted(TREES_DIR.iterdir())
        if (folder / "graph.yaml").is_file()
    }


def shipped_tree(name: str) -> Path:
    """The folder of the shipped task graph ``name``.

    Raises:
        ValueError: no shipped graph has that name (the message lists the names).
    """
    trees = shipped_trees()
    if name not in trees:
        raise ValueError(f"no shipped task graph {name!r}; shipped: {', '.join(trees) or 'none'}")
    return trees[name]
