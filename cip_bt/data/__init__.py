"""Files that ship with the package: robot descriptions and learned task graphs.

They live at the repository's top, where a user looks for them (``robots/`` and
``trees/``), and the wheel carries them as package data under ``cip_bt/data/``
(``[tool.setuptools.package-dir]`` in pyproject.toml maps them there): one copy each,
found the same way in a source checkout, an editable install and a wheel.
"""

from __future__ import annotations

from pathlib import Path

DATA_DIR = Path(__file__).resolve().parent
"""This package's folder: where a wheel puts the shipped files."""


def _shipped(name: str) -> Path:
    """``name`` inside the installed package, else at the top of the checkout."""
    inside = DATA_DIR / name
    return inside if inside.is_dir() else DATA_DIR.parents[1] / name


ROBOTS_DIR = _shipped("robots")
"""Robot descriptions (``<robot>.yaml``)."""

TREES_DIR = _shipped("trees")
"""Learned task graphs, one folder (``graph.yaml`` + its ``models-<hash>.npz``) per scene."""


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
