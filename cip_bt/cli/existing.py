"""What a command does with a graph already where it would save one (``--existing``).

``cip-bt teach`` and ``cip-bt dataset import`` never replace a saved graph unasked. With
``--existing``:

* ``refuse`` (the default): stop before anything is done, naming the folder and the
  other choices;
* ``continue`` (teach only): load the graph there and go on teaching it;
* ``revision``: write to the first free folder beside it, ``<folder>.2``, ``<folder>.3``,
  ...;
* ``replace``: replace it (what both commands did before the option existed).

A graph that appears in the folder while a session runs (another process saved one)
is not replaced either: the first save then goes to a revision folder and says so.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

from cip_bt.errors import CliError

EXISTING = ("refuse", "continue", "revision", "replace")
"""The choices of ``--existing``; ``dataset import`` has all but ``continue``."""

_WHAT = {
    "continue": "--existing continue teaches it further",
    "revision": "--existing revision writes to {revision} beside it",
    "replace": "--existing replace replaces it",
}


def holds_graph(folder: Path) -> bool:
    """Whether ``folder`` holds a saved graph (its graph.yaml, whatever it is)."""
    from cip_bt.graph import GRAPH_FILE

    path = folder / GRAPH_FILE
    return path.exists() or path.is_symlink()


def revision_folder(folder: Path) -> Path:
    """The first of ``<folder>.2``, ``<folder>.3``, ... that does not exist."""
    k = 2
    while (candidate := folder.with_name(f"{folder.name}.{k}")).exists():
        k += 1
    return candidate


class Output:
    """Where a command saves its graph, decided once against what is there.

    Args:
        out: the command's output folder (``teach``: pictures and ``graph/``).
        graph: where in it the graph goes, from ``out``.
        existing: the ``--existing`` choice.
        choices: the choices the command offers.
        command: the command, for the messages.
        say: where a note goes (a graph that appeared meanwhile).

    Raises:
        CliError: a graph is there and ``existing`` is ``refuse``, naming the folder and
            the other choices.
    """

    def __init__(
        self,
        out: Path,
        *,
        graph: Callable[[Path], Path],
        existing: str,
        choices: Sequence[str],
        command: str,
        say: Callable[[str], None],
    ) -> None:
        self._graph, self.existing, self.say = graph, existing, say
        self.out = out
        self.written = False
        if not holds_graph(self.graph):
            return
        if existing == "refuse":
            others = [
                _WHAT[c].format(revision=revision_folder(out)) for c in choices if c in _WHAT
            ]
            raise CliError(
                f"{self.graph} holds a graph already, which cip-bt {command} would replace; "
                f"{', '.join(others)}"
            )
        if existing == "revision":
            self.out = revision_folder(out)

    @property
    def graph(self) -> Path:
        """The graph's folder."""
        return self._graph(self.out)

    @property
    def continues(self) -> bool:
        """Whether the command goes on with the graph that is there."""
        return self.existing == "continue" and holds_graph(self.graph)

    def for_save(self) -> Path:
        """The graph's folder for a save: at the first, a graph that appeared meanwhile
        is kept, and this one goes to a revision folder beside it."""
        if not self.written and self.existing in ("refuse", "revision") and holds_graph(
            self.graph
        ):
            taken = self.graph
            self.out = revision_folder(self.out)
            self.say(f"{taken} holds a graph saved meanwhile; saving to {self.graph} instead")
        self.written = True
        return self.graph
