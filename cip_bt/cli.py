"""The ``cip-bt`` command.

Subcommands::

    cip-bt demo    [--out DIR] [--seed N] [--gui]        the box-sorting experiment
    cip-bt teach   --scene NAME [--gui] [--out DIR]      teach a task yourself
    cip-bt run     GRAPH --scene NAME --condition C      execute a saved task
    cip-bt render  GRAPH [--out DIR]                     pictures of a saved task
    cip-bt study   [--users N] [--executions K] ...      the simulated user study

Errors are reported as one line on standard error with a non-zero exit status
(``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

EXIT_OK = 0
EXIT_GOAL_NOT_REACHED = 1
"""``cip-bt run``: the task ran but the scene's goal was not reached."""
EXIT_ERROR = 2


class CliError(Exception):
    """A problem the user can fix, reported as one line."""


def _check_scene(scene: str, condition: str | None = None) -> None:
    from cip_bt.sim.scenes import SCENES

    if scene not in SCENES:
        raise CliError(f"unknown scene {scene!r}; valid scenes: {', '.join(SCENES)}")
    if condition is not None and condition not in SCENES[scene].conditions:
        raise CliError(
            f"unknown condition {condition!r} for scene {scene}; valid conditions: "
            f"{', '.join(SCENES[scene].conditions)}"
        )


def _load(folder: str):
    from cip_bt.graph import TaskGraph

    path = Path(folder)
    if not path.exists():
        raise CliError(f"no graph folder at {path}")
    return TaskGraph.load(path)


def _render(graph, out: Path) -> list[Path]:
    from cip_bt.render import render_task_graph, render_tree
    from cip_bt.task_tree import TaskTree
    from cip_bt.testing import FakeRobot

    first = graph.action(graph.outgoing(graph.start.id)[0].name)
    tree = TaskTree(graph, FakeRobot(initial=first.model.mean[0]), namespace="/render")
    return render_task_graph(graph, out / "task_graph") + render_tree(tree, out / "behaviour_tree")


# -- subcommands -------------------------------------------------------------------------


def cmd_demo(args: argparse.Namespace) -> int:
    from cip_bt.demo import run_demo

    result = run_demo(out=args.out, seed=args.seed, gui=args.gui, evaluation_repeats=args.repeats)
    ok = result.summary()["all_succeeded"]
    print(
        f"== {'all' if ok else 'NOT all'} boxes sorted in the final evaluation; "
        f"{result.session.log.count('demonstration')} demonstrations asked; "
        f"{result.seconds:.0f} s"
    )
    return EXIT_OK if ok else EXIT_GOAL_NOT_REACHED


def cmd_teach(args: argparse.Namespace) -> int:
    from cip_bt.sim import make_world
    from cip_bt.teaching import CipSession, TerminalTeacher

    _check_scene(args.scene)
    out = Path(args.out or f"out/{args.scene}")
    teacher = TerminalTeacher(seed=args.seed)
    with make_world(args.scene, seed=args.seed, gui=args.gui) as world:
        world.realtime = args.gui
        conditions = world.conditions
        session = CipSession(world, teacher, seed=args.seed, echo=print)
        print(f"Teaching {args.scene}. First demonstration with condition {conditions[0]}.")
        session.teach(conditions[0])
        while True:
            answer = teacher.ask(
                f"run which condition ({', '.join(conditions)}), [s]ave, or [q]uit? "
            )
            if answer in ("q", "quit"):
                break
            if answer in ("s", "save"):
                session.graph.save(out / "graph")
                print(f"saved to {out / 'graph'}")
                continue
            if answer not in conditions:
                print(f"unknown answer {answer!r}")
                continue
            session.run(answer)
    session.graph.save(out / "graph")
    files = _render(session.graph, out)
    print(session.graph.summary())
    print(f"saved to {out / 'graph'}; pictures: {', '.join(str(f) for f in files)}")
    return EXIT_OK


def cmd_run(args: argparse.Namespace) -> int:
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import execute

    _check_scene(args.scene, args.condition)
    graph = _load(args.graph)
    with make_world(args.scene, condition=args.condition, seed=args.seed, gui=args.gui) as world:
        world.realtime = args.gui
        tree = TaskTree(graph, world.robot)
        print(f"running {graph.name} (revision {graph.revision}) on {args.scene}/{args.condition}")
        execution = execute(tree, world)
    print(execution.describe())
    return EXIT_OK if execution.success else EXIT_GOAL_NOT_REACHED


def cmd_render(args: argparse.Namespace) -> int:
    graph = _load(args.graph)
    out = Path(args.out or args.graph)
    files = _render(graph, out)
    print("\n".join(str(f) for f in files))
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from cip_bt.study import StudyConfig, run_study

    config = StudyConfig(
        users=args.users,
        executions=args.executions,
        seed=args.seed,
        workers=args.workers,
    )
    started = time.perf_counter()
    result = run_study(config, out=args.out, progress=print)
    print(result.table())
    print(f"== {time.perf_counter() - started:.0f} s; results in {args.out}")
    return EXIT_OK


# -- parser ------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cip-bt`` (``--help`` on every subcommand)."""
    parser = argparse.ArgumentParser(
        prog="cip-bt",
        description="Teach robots conditional tasks by demonstration (collaborative "
        "incremental programming), as py_trees behaviour trees.",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    demo = sub.add_parser(
        "demo", help="the box-sorting experiment of the paper, headless",
        description="Teach box sorting with a scripted user (Sect. 5 of the paper): a "
        "refinement for a heavy box, a new action for a small one; then evaluate.",
    )
    demo.add_argument("--out", default="out/demo", help="where results go (default out/demo)")
    demo.add_argument("--seed", type=int, default=0, help="seed of the whole run (default 0)")
    demo.add_argument("--gui", action="store_true", help="show the simulation in a window")
    demo.add_argument("--repeats", type=int, default=1,
                      help="final-evaluation runs per condition (default 1)")
    demo.set_defaults(func=cmd_demo)

    teach = sub.add_parser(
        "teach", help="teach a task yourself on the terminal",
        description="An interactive CIP session: demonstrate, run conditions, answer the "
        "robot's questions at anomalies. Demonstrations come from the GUI teach mode "
        "(--gui) or the scripted demonstrator.",
    )
    teach.add_argument("--scene", required=True, help="one of the simulated scenes")
    teach.add_argument("--gui", action="store_true", help="show the simulation in a window")
    teach.add_argument("--out", default=None, help="where the graph goes (default out/SCENE)")
    teach.add_argument("--seed", type=int, default=0, help="seed of the session (default 0)")
    teach.set_defaults(func=cmd_teach)

    run = sub.add_parser(
        "run", help="execute a saved task graph in simulation",
        description="Execute a saved task graph on one condition of a scene and report "
        "the outcome (exit status 1 if the goal was not reached).",
    )
    run.add_argument("graph", help="a folder with graph.yaml and models.npz")
    run.add_argument("--scene", required=True, help="one of the simulated scenes")
    run.add_argument("--condition", required=True, help="one of the scene's conditions")
    run.add_argument("--seed", type=int, default=0, help="seed of the placement (default 0)")
    run.add_argument("--gui", action="store_true", help="show the simulation in a window")
    run.set_defaults(func=cmd_run)

    render = sub.add_parser(
        "render", help="pictures of a saved task graph and its behaviour tree",
        description="Draw the task graph and the compiled behaviour tree (.dot, .svg, .png).",
    )
    render.add_argument("graph", help="a folder with graph.yaml and models.npz")
    render.add_argument("--out", default=None, help="where pictures go (default: GRAPH)")
    render.set_defaults(func=cmd_render)

    study = sub.add_parser(
        "study", help="the simulated user study comparing CIP, SBP and UIP",
        description="Simulated users program both tasks with all three methods; each "
        "program is executed on both conditions of its task.",
    )
    study.add_argument("--users", type=int, default=21, help="simulated users (default 21)")
    study.add_argument("--executions", type=int, default=5,
                       help="executions per condition and program (default 5)")
    study.add_argument("--seed", type=int, default=0, help="seed of the study (default 0)")
    study.add_argument("--workers", type=int, default=None,
                       help="worker processes (default: one per core)")
    study.add_argument("--out", default="out/study", help="where results go (default out/study)")
    study.set_defaults(func=cmd_study)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``cip-bt``; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    # progress lines must show up at once when the output goes to a pipe or a log file
    if hasattr(sys.stdout, "reconfigure"):
        sys.stdout.reconfigure(line_buffering=True)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("cip-bt: interrupted", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:  # every error is one line unless --debug
        if args.debug:
            raise
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"cip-bt {args.command}: error: {message}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
