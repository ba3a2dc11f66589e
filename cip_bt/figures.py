"""The experiments' figures, saved one way: rendered off-screen, written whole or not at all.

The demo, the study and the evaluation draw with matplotlib's object API (a
:class:`~matplotlib.figure.Figure` on the Agg canvas, never pyplot), so no display and
no global state are involved, and :func:`save_figure` writes each picture through
:mod:`cip_bt.atomic`.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from cip_bt.atomic import atomic_path

__all__ = ["DPI", "save_figure"]

DPI = 110
"""Resolution of every saved figure [dots per inch]."""


def save_figure(figure: Figure, path: str | Path, *, tight: bool = True) -> Path:
    """Render ``figure`` and write it to ``path`` (its format from the suffix, PNG by
    default; the folder is created).

    Args:
        figure: the figure to save.
        path: where it goes; an existing file is replaced only by a complete picture.
        tight: whether to fit the subplots to the figure first (``tight_layout``).

    Returns:
        ``path``.
    """
    path = Path(path)
    FigureCanvasAgg(figure)
    if tight:
        figure.tight_layout()
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=DPI, format=path.suffix.lstrip(".") or "png")
    return path
