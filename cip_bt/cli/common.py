"""What the subcommands of ``cip-bt`` share: exit codes, finding and loading graphs."""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from cip_bt.errors import CliError

if TYPE_CHECKING:
    from cip_bt.graph import TaskGraph

EXIT_OK = 0
EXIT_GOAL_NOT_REACHED = 1
"""``cip-bt run``: the task ran but the scene's goal was not reached."""
EXIT_ERROR = 2

ROBOT_HELP = "robot description (YAML) in place of the bundled Panda"
FILL_HELP = (
    "fill a dimension the file lacks with a constant: wrench, g or h (repeatable; "
    "e.g. --fill wrench=0 --fill h=-1)"
)


def check_scene(scene: str, condition: str | None = None) -> None:
    """Refuse, naming the valid ones, a scene or a condition that does not exist."""
    from cip_bt.sim.scenes import SCENES

    if scene not in SCENES:
        raise CliError(f"unknown scene {scene!r}; valid scenes: {', '.join(SCENES)}")
    if condition is not None and condition not in SCENES[scene].conditions:
        raise CliError(
            f"unknown condition {condition!r} for scene {scene}; valid conditions: "
            f"{', '.join(SCENES[scene].conditions)}"
        )


def graph_folder(graph: str) -> Path:
    """A folder given on the command line, else the shipped task graph of that name."""
    from cip_bt.data import shipped_trees

    path = Path(graph)
    if path.exists():
        return path
    shipped = shipped_trees()
    if graph in shipped:
        return shipped[graph]
    raise CliError(
        f"no graph folder at {path}, and no shipped task graph of that name "
        f"(shipped: {', '.join(shipped) or 'none'})"
    )


def load(graph: str) -> TaskGraph:
    """The task graph GRAPH names (see :func:`graph_folder`); errors name the file."""
    from cip_bt.graph import TaskGraph

    path = graph_folder(graph)
    try:
        return TaskGraph.load(path)
    # the loader's own errors name the file; these do not, so add it
    except UnicodeDecodeError as exc:
        raise CliError(f"{path / 'graph.yaml'}: not UTF-8 text (byte {exc.start})") from exc
    except zipfile.BadZipFile as exc:
        raise CliError(f"{path / 'models.npz'}: not a readable npz archive ({exc})") from exc
    except Exception as exc:
        if str(path) in str(exc):
            raise
        raise CliError(f"{path}: cannot be loaded ({first_line(exc)})") from exc


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP arrived: the command ends as on Ctrl-C (what was taught is
    saved), naming the signal."""


@contextlib.contextmanager
def terminations_raised() -> Iterator[None]:
    """Inside, SIGTERM and SIGHUP raise :class:`Terminated` in the main thread, as
    SIGINT raises KeyboardInterrupt; the previous handlers come back after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    numbers = [getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)]

    def raise_terminated(signum: int, frame: object) -> None:
        raise Terminated(signal.Signals(signum).name)

    previous = {number: signal.signal(number, raise_terminated) for number in numbers}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def first_line(exc: BaseException) -> str:
    """The first line of an error's message, or its type's name if it has none."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def render(graph: TaskGraph, out: Path) -> list[Path]:
    """Pictures of ``graph`` and of its behaviour tree in ``out``; the files written."""
    from cip_bt.render import render_task_graph, render_tree

    return render_task_graph(graph, out / "task_graph") + render_tree(graph, out / "behaviour_tree")


def warn_scene(command: str, taught_in: str | None, scene: str, what: str) -> None:
    """Warn on standard error when something was taught in another scene than ``scene``."""
    if taught_in is not None and taught_in != scene:
        print(
            f"cip-bt {command}: warning: {what} was taught in scene {taught_in!r}, not in "
            f"{scene!r} (--scene); going on",
            file=sys.stderr,
        )


def fills(items: Sequence[str] | None) -> dict[str, float]:
    """``--fill NAME=VALUE`` options as a mapping."""
    out: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise CliError(f"--fill {item!r}: expected NAME=NUMBER, e.g. wrench=0") from None
    return out


def graph_help() -> str:
    """The help of a GRAPH argument, naming the shipped graphs."""
    from cip_bt.data import shipped_trees

    names = ", ".join(shipped_trees()) or "none"
    return (
        "a folder with graph.yaml and models.npz, or the name of a shipped task graph "
        f"when no such folder exists ({names})"
    )


def add_backend_options(add) -> None:
    """``--backend`` and ``--address``: where a campaign's jobs run."""
    add(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="where the jobs run: worker processes here (default), or a Ray cluster "
        "(pip install 'cip-bt[ray]')",
    )
    add(
        "--address",
        default=None,
        help="with --backend ray: the cluster to join (ray start --head prints it); "
        "default: a local Ray instance",
    )


def backend_of(args, *, workers: int | None, program=None):
    """The backend of ``--backend`` and ``--address``; a missing Ray is one line."""
    from cip_bt.study import make_backend

    if args.address is not None and args.backend != "ray":
        raise CliError("--address is for --backend ray")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401  (checked here, so that a missing extra is one line)
        except ImportError:
            raise CliError(
                "--backend ray needs Ray: pip install 'cip-bt[ray]' (or pip install ray)"
            ) from None
    extra = {} if program is None else {"program": program}
    return make_backend(args.backend, workers=workers, address=args.address, **extra)
