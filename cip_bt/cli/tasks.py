"""``cip-bt demo``, ``teach``, ``run``, ``render`` and ``trees``: teaching and running tasks."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from cip_bt.cli.common import (
    EXIT_ERROR,
    EXIT_GOAL_NOT_REACHED,
    EXIT_OK,
    FILL_HELP,
    ROBOT_HELP,
    Terminated,
    check_scene,
    fills,
    graph_help,
    load,
    render,
    terminations_raised,
    warn_scene,
)
from cip_bt.cli.existing import EXISTING, Output
from cip_bt.errors import CliError
from cip_bt.text import printable, printable_lines


def cmd_demo(args: argparse.Namespace) -> int:
    """``cip-bt demo``: the box-sorting experiment, or a demo beyond the paper."""
    from cip_bt.demo import run_demo

    result = run_demo(
        out=args.out,
        seed=args.seed,
        gui=args.gui,
        evaluation_repeats=args.repeats,
        scene=args.scene,
    )
    ok = result.summary()["all_succeeded"]
    print(
        f"== {'all' if ok else 'NOT all'} {result.plan.done} in the final evaluation; "
        f"{result.session.log.count('demonstration')} demonstrations asked; "
        f"{result.seconds:.0f} s"
    )
    return EXIT_OK if ok else EXIT_GOAL_NOT_REACHED


def cmd_teach(args: argparse.Namespace) -> int:
    """``cip-bt teach``: an interactive CIP session, saved whatever ends it."""
    from cip_bt.sim import make_world
    from cip_bt.teaching import CipSession, TerminalTeacher

    check_scene(args.scene)
    output = Output(
        Path(args.out or f"out/{args.scene}"),
        graph=lambda out: out / "graph",
        existing=args.existing,
        choices=EXISTING,
        command="teach",
        say=_note,
    )
    resumed = _resumed(args, output)
    if args.web:
        session, ended = _teach_web(args, output, resumed)
        return _save_taught(session, ended, output)
    teacher = TerminalTeacher(seed=args.seed)
    demonstrator = _recorded_teacher(args, teacher) if args.from_dataset else teacher
    ended = None
    with terminations_raised(), make_world(
        args.scene, seed=args.seed, gui=args.gui, robot=args.robot
    ) as world:
        world.realtime = args.gui
        session = CipSession(world, demonstrator, seed=args.seed, echo=echo)
        try:
            _teach_dialog(session, teacher, world.conditions, output, resumed)
        except EOFError:
            ended = "the input ended"
        except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP
            ended = f"terminated ({exc})" if isinstance(exc, Terminated) else "interrupted"
    return _save_taught(session, ended, output)


def _save_taught(session, ended: str | None, output: Output) -> int:
    """Save what ``session`` taught (whatever ``ended`` it) where ``output`` says, with
    pictures."""
    if session.graph is None:
        raise CliError(f"{ended}: nothing was taught, nothing saved")
    folder = output.for_save()
    if ended is not None:
        print(f"cip-bt teach: {ended}; saving what was taught to {folder}", file=sys.stderr)
    session.graph.save(folder)
    files = render(session.graph, output.out)
    print(printable_lines(session.graph.summary()))
    print(f"saved to {folder}; pictures: {', '.join(str(f) for f in files)}")
    return EXIT_OK if ended in (None, "the input ended", "stopped") else EXIT_ERROR


def _saved(graph, output: Output) -> Path:
    """Save ``graph`` where ``output`` says (a graph saved there meanwhile is kept)."""
    folder = output.for_save()
    graph.save(folder)
    return folder


def _web_options(args: argparse.Namespace):
    """The ``--web-*`` options, or a one-line error without the ``web`` extra."""
    try:
        from cip_bt.web import WebOptions
    except ImportError as exc:
        raise CliError(f"--web needs the web extra ({exc}): pip install 'cip-bt[web]'") from None
    return WebOptions(host=args.web_host, port=args.web_port, speed=args.web_speed)


def _teach_web(args: argparse.Namespace, output: Output, resumed):
    """``teach --web``: the dialog in the browser; returns the session and what ended it.
    A save from the page goes where a save at the end would (``output``)."""
    options = _web_options(args)
    from cip_bt.web import teach_in_browser

    recorded = (lambda teacher: _recorded_teacher(args, teacher)) if args.from_dataset else None
    return teach_in_browser(
        scene=args.scene, seed=args.seed, save=lambda graph: _saved(graph, output),
        options=options, robot=args.robot, demonstrator=recorded, resumed=resumed,
    )


def _note(text: str) -> None:
    print(f"cip-bt teach: {text}", file=sys.stderr)


def _resumed(args: argparse.Namespace, output: Output):
    """The saved graph ``teach --existing continue`` goes on with, or None."""
    if not output.continues:
        return None
    if args.from_dataset:
        raise CliError(
            "--from-dataset gives a first demonstration; the graph --existing continue "
            f"goes on with ({output.graph}) has one already"
        )
    graph = load(str(output.graph))
    warn_scene("teach", graph.name, args.scene, f"graph {printable(graph.name)!r}")
    return graph


def echo(line: str) -> None:
    """Print a line of a session's log, names from files shown safely."""
    print(printable_lines(line))


def _recorded_teacher(args: argparse.Namespace, teacher):
    """The teacher of ``teach --from-dataset``: the file's first demonstration, then ``teacher``."""
    from cip_bt.dataset import read_dataset
    from cip_bt.teaching import RecordedTeacher

    recording = read_dataset(args.from_dataset, fill=fills(args.fill))
    warn_scene("teach", recording.scene, args.scene, f"the recording {recording.path}")
    for line in recording.mapping:
        print(printable(f"{recording.path}: {line}"))
    recorded = RecordedTeacher(
        teacher, recording.first_demonstration(), source=str(recording.path)
    )
    print(printable_lines(recorded.describe()))
    return recorded


def _teach_dialog(session, teacher, conditions: Sequence[str], output: Output, resumed) -> None:
    """The first demonstration (or the saved graph to go on with), then runs of the
    conditions the person names, until quit."""
    if resumed is None:
        print(f"Teaching {session.task_name}. First demonstration with condition {conditions[0]}.")
        session.teach(conditions[0])
    else:
        print(f"Teaching {printable(resumed.name)} further, from {output.graph}.")
        session.resume(resumed)
    while True:
        answer = teacher.ask(f"run which condition ({', '.join(conditions)}), [s]ave, or [q]uit? ")
        if answer in ("q", "quit"):
            return
        if answer in ("s", "save"):
            folder = output.for_save()
            session.graph.save(folder)
            print(f"saved to {folder}")
        elif answer in conditions:
            session.run(answer)
        else:
            print(f"unknown answer {answer!r}")


def cmd_run(args: argparse.Namespace) -> int:
    """``cip-bt run``: one execution of a saved graph; exit status 1 if the goal is missed."""
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import execute

    check_scene(args.scene, args.condition)
    graph = load(args.graph)
    warn_scene("run", graph.name, args.scene, f"graph {graph.name!r}")
    if args.web:
        if args.json:
            raise CliError("--json and --web do not go together")
        from cip_bt.web import run_in_browser

        return run_in_browser(graph=graph, scene=args.scene, condition=args.condition,
                              seed=args.seed, options=_web_options(args), robot=args.robot)
    with make_world(
        args.scene, condition=args.condition, seed=args.seed, gui=args.gui, robot=args.robot
    ) as world:
        world.realtime = args.gui
        tree = TaskTree(graph, world.robot)
        if not args.json:
            print(
                f"running {printable(graph.name)} (revision {graph.revision}) on "
                f"{args.scene}/{args.condition}"
            )
        started = time.perf_counter()
        execution = execute(tree, world)
        wall = time.perf_counter() - started
    code = EXIT_OK if execution.success else EXIT_GOAL_NOT_REACHED
    if args.json:
        record = run_record(execution, graph=graph, scene=args.scene, wall_s=wall, code=code)
        print(json.dumps(record))
    else:
        print(printable_lines(execution.describe()))
    return code


def run_record(execution, *, graph, scene: str, wall_s: float, code: int) -> dict[str, Any]:
    """What ``cip-bt run --json`` prints: the outcome of one execution as plain values.

    Keys: ``graph``, ``revision``, ``scene``, ``condition``, ``seed``, ``success`` (the
    scene's check), ``status``, ``path`` (the branches chosen), ``decisions``,
    ``anomaly`` and ``fault`` (their ``to_dict()`` or None), ``ticks``, ``duration``
    (``simulated_s``: ticks at the control rate; ``wall_s``: the execution's wall time)
    and ``exit_code``; for a graph with loops also ``retries`` (each restart) and
    ``retry_limit`` (the limit that ended the run, or None).
    """
    from cip_bt.state import CONTROL_RATE_HZ

    done = execution.to_dict()
    return {
        "graph": graph.name,
        "revision": graph.revision,
        "scene": scene,
        "condition": done["condition"],
        "seed": done["seed"],
        "success": done["success"],
        "status": done["status"],
        "path": execution.path,
        "decisions": done["decisions"],
        "anomaly": done["anomaly"],
        "fault": done["fault"],
        "ticks": done["ticks"],
        "duration": {
            "simulated_s": round(execution.ticks / CONTROL_RATE_HZ, 3),
            "wall_s": round(wall_s, 3),
        },
        "exit_code": code,
        **_loops(execution, graph),
    }


def _loops(execution, graph) -> dict:
    """``run --json``'s keys of a graph with loops."""
    if not graph.back_edges:
        return {}
    limit = execution.retry_limit
    return {
        "retries": [r.to_dict() for r in execution.retries],
        "retry_limit": limit.to_dict() if limit is not None else None,
    }


def cmd_render(args: argparse.Namespace) -> int:
    """``cip-bt render``: pictures of a saved graph and its tree."""
    graph = load(args.graph)
    # pictures of a shipped graph go to out/NAME, not into the installed package
    shipped = not Path(args.graph).exists()
    out = Path(args.out or (f"out/{args.graph}" if shipped else args.graph))
    files = render(graph, out)
    print("\n".join(str(f) for f in files))
    return EXIT_OK


def cmd_trees(args: argparse.Namespace) -> int:
    """``cip-bt trees``: the shipped task graphs."""
    from cip_bt.data import shipped_trees

    for name, folder in shipped_trees().items():
        print(printable(f"{name:16s} {folder}"))
    return EXIT_OK


# -- parsers -----------------------------------------------------------------------------


def add_parsers(sub) -> None:
    """Add ``demo``, ``teach``, ``run``, ``render`` and ``trees`` to the subcommands."""
    _add_demo(sub)
    _add_teach(sub)
    _add_run(sub)
    _add_render(sub)
    _add_trees(sub)


def _add_demo(sub) -> None:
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
    demo.add_argument("--scene", default="box-sorting", choices=_demo_scenes(),
                      help="the demo to run: box-sorting (the paper's, default), "
                      "box-sorting-3 (a third box width: a decision with three branches) "
                      "or late-part (a part that comes late: a loop back with a retry limit)")
    demo.set_defaults(func=cmd_demo)


def _demo_scenes() -> list[str]:
    from cip_bt.demo.plans import PLANS

    return list(PLANS)


def _add_teach(sub) -> None:
    teach = sub.add_parser(
        "teach", help="teach a task yourself on the terminal",
        description="An interactive CIP session: demonstrate, run conditions, answer the "
        "robot's questions at anomalies. Demonstrations come from the GUI teach mode "
        "(--gui) or the scripted demonstrator. What was taught is saved on quit, when "
        "the input ends, on Ctrl-C, SIGTERM and SIGHUP; a graph already in OUT is "
        "never replaced unasked (--existing).",
    )
    teach.add_argument("--scene", required=True, help="one of the simulated scenes")
    teach.add_argument("--gui", action="store_true", help="show the simulation in a window")
    teach.add_argument("--out", default=None, help="where the graph goes (default out/SCENE)")
    teach.add_argument("--seed", type=int, default=0, help="seed of the session (default 0)")
    teach.add_argument("--robot", default=None, metavar="FILE", help=ROBOT_HELP)
    teach.add_argument(
        "--from-dataset", default=None, metavar="FILE.h5",
        help="take the first demonstration from a recorded file (cip-bt dataset export, "
        "or robomimic-style) instead of the demonstrator",
    )
    teach.add_argument("--fill", action="append", metavar="NAME=VALUE", help=FILL_HELP)
    teach.add_argument(
        "--existing", choices=EXISTING, default="refuse",
        help="when OUT/graph holds a graph already: refuse (default), continue teaching "
        "it, write a revision folder OUT.2 beside it, or replace it",
    )
    _add_web(teach, "teach in the browser: a local web app (demonstrations teleoperated")
    teach.set_defaults(func=cmd_teach)


def _add_run(sub) -> None:
    run = sub.add_parser(
        "run", help="execute a saved task graph in simulation",
        description="Execute a saved task graph on one condition of a scene and report "
        "the outcome (exit status 1 if the goal was not reached).",
    )
    run.add_argument("graph", help=graph_help())
    run.add_argument("--scene", required=True, help="one of the simulated scenes")
    run.add_argument("--condition", required=True, help="one of the scene's conditions")
    run.add_argument("--seed", type=int, default=0, help="seed of the placement (default 0)")
    run.add_argument("--gui", action="store_true", help="show the simulation in a window")
    run.add_argument("--robot", default=None, metavar="FILE", help=ROBOT_HELP)
    run.add_argument(
        "--json", action="store_true",
        help="print one JSON object: success, path, anomaly, fault, duration, exit_code",
    )
    _add_web(run, "watch the runs in the browser: a local web app (runs started")
    run.set_defaults(func=cmd_run)


def _add_web(parser, what: str) -> None:
    """The ``--web`` options of ``teach`` and ``run``."""
    parser.add_argument("--web", action="store_true",
                        help=f"{what} from the page; see docs/web.md)")
    parser.add_argument("--web-host", default="127.0.0.1", metavar="HOST",
                        help="address to bind (default 127.0.0.1; any other address "
                        "requires the token printed in the URL)")
    parser.add_argument("--web-port", type=int, default=8765, metavar="PORT",
                        help="port (default 8765; 0 takes a free one)")
    parser.add_argument("--web-speed", type=float, default=1.0, metavar="X",
                        help="simulated seconds per second (default 1: real time; 0 as "
                        "fast as it can; teleoperated recordings always run in real time)")


def _add_render(sub) -> None:
    render_ = sub.add_parser(
        "render", help="pictures of a saved task graph and its behaviour tree",
        description="Draw the task graph and the compiled behaviour tree (.dot, .svg, .png).",
    )
    render_.add_argument("graph", help=graph_help())
    render_.add_argument(
        "--out", default=None,
        help="where pictures go (default: the GRAPH folder; out/NAME for a shipped graph)",
    )
    render_.set_defaults(func=cmd_render)


def _add_trees(sub) -> None:
    trees = sub.add_parser(
        "trees", help="list the task graphs that ship with cip_bt",
        description="List the shipped task graphs (name and folder); run and render "
        "accept a name in place of a folder.",
    )
    trees.set_defaults(func=cmd_trees)
