"""``cip-bt teach --web`` and ``cip-bt run --web``: the terminal's dialogs, in the browser.

Everything the terminal asks becomes a question on the page (and in the API): the
first demonstration (teleoperated or scripted), then, until quit, which condition to
run next or whether to save; at an anomaly the robot's question; after a new action a
merge offer. The session runs in the calling (main) thread, the server in its own;
Ctrl-C, SIGTERM and a "quit" from the page end the dialog, and what was taught is
saved as the terminal dialog saves it.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from cip_bt.errors import SessionError
from cip_bt.web.bridge import Terminated, WebBridge, WebOptions
from cip_bt.web.questions import Option, Stopped
from cip_bt.web.teacher import WebTeacher

if TYPE_CHECKING:
    from cip_bt.graph import TaskGraph
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import CipSession, Execution, Teacher

EXIT_OK, EXIT_GOAL_NOT_REACHED, EXIT_ERROR = 0, 1, 2
"""The exit statuses of the ``cip-bt`` command."""


def _next_choices(conditions: Sequence[str], *, save: bool) -> list[Option]:
    runs = [Option(f"run:{c}", f"run {c}", str(k + 1) if k < 9 else "")
            for k, c in enumerate(conditions)]
    extra = [Option("save", "save", "")] if save else []
    return [*runs, *extra, Option("quit", "quit", "")]


def teach_dialog(
    session: CipSession,
    bridge: WebBridge,
    save: Callable[[TaskGraph], Path],
    *,
    resumed: TaskGraph | None = None,
) -> None:
    """The first demonstration (or ``resumed``, a graph taught further), then runs of the
    conditions the person picks, until quit; ``save`` writes the graph and says where."""
    conditions = session.world.conditions
    if resumed is None:
        bridge.say(f"Teaching {session.task_name}. First demonstration with condition "
                   f"{conditions[0]}.")
        bridge.phase("first demonstration")
        session.teach(conditions[0])
    else:
        session.resume(resumed)
        bridge.say(f"Teaching {session.task_name} further, from revision {resumed.revision}.")
    while True:
        bridge.phase("waiting for the next step")
        answer = bridge.questions.ask(
            "next", "Run which condition, save, or quit?", _next_choices(conditions, save=True),
            context={"revision": session.graph.revision if session.graph else None},
        )
        if answer == "quit":
            return
        if answer == "save":
            assert session.graph is not None
            bridge.say(f"saved to {save(session.graph)}")
            continue
        condition = answer.split(":", 1)[1]
        bridge.phase(f"running {condition}")
        try:
            session.run(condition)
        except SessionError as exc:  # e.g. the robot could not be brought back
            bridge.say(f"the session could not go on with {condition}: {exc}")


def teach_in_browser(
    *,
    scene: str,
    seed: int,
    save: Callable[[TaskGraph], Path],
    options: WebOptions,
    robot: str | None = None,
    demonstrator: Callable[[WebTeacher], Teacher] | None = None,
    resumed: TaskGraph | None = None,
) -> tuple[CipSession, str | None]:
    """An interactive CIP session served to the browser (see the module).

    Args:
        scene: the simulated scene.
        seed: the session's seed.
        save: writes the graph when the person says save, and returns its folder.
        options: how it is served.
        robot: a robot description in place of the bundled Panda.
        demonstrator: makes the session's demonstrating teacher from the web teacher
            (``teach --from-dataset``: a recorded first demonstration, then the page).
        resumed: a saved graph to teach further (``teach --existing continue``) in
            place of a first demonstration.

    Returns:
        The session, and what ended it early (``"interrupted"``, ``"terminated"``) or
        None when the person quit.
    """
    from cip_bt.sim import make_world
    from cip_bt.teaching import CipSession

    ended: str | None = None
    with make_world(scene, seed=seed, robot=robot) as world:
        holder: list[CipSession] = []
        bridge = WebBridge(world, mode="teach", title=f"teaching {scene}", options=options,
                           tree=lambda: holder[0].tree if holder else None)
        teacher = WebTeacher(questions=bridge.questions, teleop=bridge.teleop, seed=seed,
                             before_asking=bridge.watch.publish)
        teaching = demonstrator(teacher) if demonstrator is not None else teacher
        session = CipSession(bridge.world, teaching, seed=seed)
        holder.append(session)
        bridge.follow_log(session.log, echo=print)
        with bridge.serving():
            try:
                teach_dialog(session, bridge, save, resumed=resumed)
            except Stopped:
                ended = "stopped"
            except Terminated:
                ended = "terminated"
            except KeyboardInterrupt:
                ended = "interrupted"
    return session, ended


def run_dialog(
    graph: TaskGraph, bridge: WebBridge, tree: TaskTree, condition: str
) -> Execution | None:
    """Runs of ``graph`` on the conditions the person picks (``condition`` first), until
    quit; returns the last execution, or None if none ran."""
    from cip_bt.teaching import execute

    world = bridge.world
    conditions = [condition, *[c for c in world.conditions if c != condition]]
    last = None
    while True:
        bridge.phase("waiting for the next step")
        answer = bridge.questions.ask(
            "next", f"Run {graph.name} (revision {graph.revision}) on which condition, or "
            "quit?", _next_choices(conditions, save=False),
        )
        if answer == "quit":
            return last
        chosen = answer.split(":", 1)[1]
        world.reset(chosen, world.seed)
        bridge.phase(f"running {chosen}")
        started = time.perf_counter()
        last = execute(tree, world)
        wall = time.perf_counter() - started
        bridge.hub.set(anomaly=last.anomaly.to_dict() if last.anomaly else None)
        print(last.describe())
        bridge.say(last.describe(), kind="run", wall_s=round(wall, 3), **last.to_dict())
        bridge.watch.publish()


def run_in_browser(
    *, graph: TaskGraph, scene: str, condition: str, seed: int, options: WebOptions,
    robot: str | None = None,
) -> int:
    """``cip-bt run --web``: executions of a saved graph watched in the browser; the
    exit status of the last one (0 goal reached, 1 not, 2 interrupted)."""
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree

    with make_world(scene, condition=condition, seed=seed, robot=robot) as world:
        holder: list[TaskTree] = []
        bridge = WebBridge(world, mode="run", title=f"running {graph.name} on {scene}",
                           options=options, tree=lambda: holder[0] if holder else None)
        tree = TaskTree(graph, bridge.world.robot)
        holder.append(tree)
        with bridge.serving():
            try:
                last = run_dialog(graph, bridge, tree, condition)
            except (Stopped, KeyboardInterrupt):
                print("cip-bt run: interrupted", file=sys.stderr)
                return EXIT_ERROR
            finally:
                tree.close()
    if last is None:
        return EXIT_OK
    return EXIT_OK if last.success else EXIT_GOAL_NOT_REACHED
