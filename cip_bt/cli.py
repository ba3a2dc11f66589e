"""The ``cip-bt`` command.

Subcommands::

    cip-bt demo    [--out DIR] [--seed N] [--gui]        the box-sorting experiment
    cip-bt teach   --scene NAME [--gui] [--out DIR]      teach a task yourself
    cip-bt run     GRAPH --scene NAME --condition C      execute a saved task [--json]
    cip-bt render  GRAPH [--out DIR]                     pictures of a saved task
    cip-bt trees                                         the task graphs that ship
    cip-bt export  GRAPH --btcpp FILE.xml                the tree as BehaviorTree.CPP XML
    cip-bt study   [--users N] [--executions K] ...      the simulated user study
    cip-bt study   --sweep NAME [--users N] ...          one of the study's sweeps
    cip-bt dataset export GRAPH FILE.h5                  trials and log to HDF5
    cip-bt dataset import FILE.h5 --out DIR              a task graph from HDF5

GRAPH is a folder with ``graph.yaml`` and ``models.npz``, or, when no such folder
exists, the name of a shipped task graph (``cip-bt trees`` lists them). ``teach`` and
``run`` take ``--robot FILE``, a robot description in place of the bundled Panda.
``teach`` saves what was taught when the input ends or on Ctrl-C, and says where;
``teach --from-dataset FILE.h5`` takes its first demonstration from a recorded file.
``run --json`` prints one JSON object (see :func:`run_record`); a graph taught in
another scene than ``--scene`` gets a warning on standard error.

Errors are reported as one line on standard error naming the file (and field) they are
about, with a non-zero exit status (``--debug`` shows the traceback instead).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path

from cip_bt.errors import CliError

EXIT_OK = 0
EXIT_GOAL_NOT_REACHED = 1
"""``cip-bt run``: the task ran but the scene's goal was not reached."""
EXIT_ERROR = 2


def _check_scene(scene: str, condition: str | None = None) -> None:
    from cip_bt.sim.scenes import SCENES

    if scene not in SCENES:
        raise CliError(f"unknown scene {scene!r}; valid scenes: {', '.join(SCENES)}")
    if condition is not None and condition not in SCENES[scene].conditions:
        raise CliError(
            f"unknown condition {condition!r} for scene {scene}; valid conditions: "
            f"{', '.join(SCENES[scene].conditions)}"
        )


def _graph_folder(graph: str) -> Path:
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


def _load(graph: str):
    from cip_bt.graph import TaskGraph

    path = _graph_folder(graph)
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
        raise CliError(f"{path}: cannot be loaded ({_first_line(exc)})") from exc


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _render(graph, out: Path) -> list[Path]:
    from cip_bt.render import render_task_graph, render_tree

    return render_task_graph(graph, out / "task_graph") + render_tree(graph, out / "behaviour_tree")


def _warn_scene(command: str, taught_in: str | None, scene: str, what: str) -> None:
    """Warn on standard error when something was taught in another scene than ``scene``."""
    if taught_in is not None and taught_in != scene:
        print(
            f"cip-bt {command}: warning: {what} was taught in scene {taught_in!r}, not in "
            f"{scene!r} (--scene); going on",
            file=sys.stderr,
        )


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
    demonstrator = _recorded_teacher(args, teacher) if args.from_dataset else teacher
    ended = None
    with make_world(args.scene, seed=args.seed, gui=args.gui, robot=args.robot) as world:
        world.realtime = args.gui
        session = CipSession(world, demonstrator, seed=args.seed, echo=print)
        try:
            _teach_dialog(session, teacher, world.conditions, out)
        except EOFError:
            ended = "the input ended"
        except KeyboardInterrupt:
            ended = "interrupted"
    if session.graph is None:
        raise CliError(f"{ended}: nothing was taught, nothing saved")
    if ended is not None:
        print(f"cip-bt teach: {ended}; saving what was taught to {out / 'graph'}", file=sys.stderr)
    session.graph.save(out / "graph")
    files = _render(session.graph, out)
    print(session.graph.summary())
    print(f"saved to {out / 'graph'}; pictures: {', '.join(str(f) for f in files)}")
    return EXIT_ERROR if ended == "interrupted" else EXIT_OK


def _recorded_teacher(args: argparse.Namespace, teacher):
    """The teacher of ``teach --from-dataset``: the file's first demonstration, then ``teacher``."""
    from cip_bt.dataset import read_dataset
    from cip_bt.teaching import RecordedTeacher

    recording = read_dataset(args.from_dataset, fill=_fills(args.fill))
    _warn_scene("teach", recording.scene, args.scene, f"the recording {recording.path}")
    for line in recording.mapping:
        print(f"{recording.path}: {line}")
    recorded = RecordedTeacher(
        teacher, recording.first_demonstration(), source=str(recording.path)
    )
    print(recorded.describe())
    return recorded


def _teach_dialog(session, teacher, conditions: Sequence[str], out: Path) -> None:
    """The first demonstration, then runs of the conditions the person names, until quit."""
    print(f"Teaching {session.task_name}. First demonstration with condition {conditions[0]}.")
    session.teach(conditions[0])
    while True:
        answer = teacher.ask(f"run which condition ({', '.join(conditions)}), [s]ave, or [q]uit? ")
        if answer in ("q", "quit"):
            return
        if answer in ("s", "save"):
            session.graph.save(out / "graph")
            print(f"saved to {out / 'graph'}")
        elif answer in conditions:
            session.run(answer)
        else:
            print(f"unknown answer {answer!r}")


def cmd_run(args: argparse.Namespace) -> int:
    from cip_bt.sim import make_world
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching import execute

    _check_scene(args.scene, args.condition)
    graph = _load(args.graph)
    _warn_scene("run", graph.name, args.scene, f"graph {graph.name!r}")
    with make_world(
        args.scene, condition=args.condition, seed=args.seed, gui=args.gui, robot=args.robot
    ) as world:
        world.realtime = args.gui
        tree = TaskTree(graph, world.robot)
        if not args.json:
            print(
                f"running {graph.name} (revision {graph.revision}) on "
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
        print(execution.describe())
    return code


def run_record(execution, *, graph, scene: str, wall_s: float, code: int) -> dict:
    """What ``cip-bt run --json`` prints: the outcome of one execution as plain values.

    Keys: ``graph``, ``revision``, ``scene``, ``condition``, ``seed``, ``success`` (the
    scene's check), ``status``, ``path`` (the branches chosen), ``decisions``,
    ``anomaly`` and ``fault`` (their ``to_dict()`` or None), ``ticks``, ``duration``
    (``simulated_s``: ticks at the control rate; ``wall_s``: the execution's wall time)
    and ``exit_code``.
    """
    from cip_bt.robot import CONTROL_RATE_HZ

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
    }


def cmd_render(args: argparse.Namespace) -> int:
    graph = _load(args.graph)
    # pictures of a shipped graph go to out/NAME, not into the installed package
    shipped = not Path(args.graph).exists()
    out = Path(args.out or (f"out/{args.graph}" if shipped else args.graph))
    files = _render(graph, out)
    print("\n".join(str(f) for f in files))
    return EXIT_OK


def cmd_trees(args: argparse.Namespace) -> int:
    from cip_bt.data import shipped_trees

    for name, folder in shipped_trees().items():
        print(f"{name:16s} {folder}")
    return EXIT_OK


def cmd_export(args: argparse.Namespace) -> int:
    from cip_bt.btcpp import write_xml

    graph = _load(args.graph)
    print(write_xml(graph, args.btcpp))
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from cip_bt.progress import ProgressLines
    from cip_bt.study import StudyConfig, rewrite_report, run_study, run_sweep
    from cip_bt.study.sweeps import SWEEP_EXECUTIONS, SWEEP_USERS

    if args.report is not None:
        if not (Path(args.report) / "results.json").exists():
            raise CliError(f"{args.report}: no results.json to write a report from")
        print(f"== wrote {rewrite_report(Path(args.report))}")
        return EXIT_OK
    sweep = args.sweep is not None
    default_users, default_executions = (SWEEP_USERS, SWEEP_EXECUTIONS) if sweep else (21, 5)
    settings = {
        "users": args.users if args.users is not None else default_users,
        "executions": args.executions if args.executions is not None else default_executions,
        "seed": args.seed,
        "workers": args.workers,
        "protocol": args.protocol,
        "threshold_floor": args.floors == "on",
        "exclude_visited": args.exclude_visited,
    }
    if args.methods:
        settings["methods"] = tuple(_names(args.methods))
    if args.tasks:
        settings["tasks"] = tuple(_names(args.tasks))
    try:
        config = StudyConfig(**settings)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    started = time.perf_counter()
    progress = ProgressLines(print)
    if sweep:
        out = Path(args.out or f"out/sweeps/{args.sweep}")
        try:
            run_sweep(args.sweep, base=config, out=out, progress=progress)
        except ValueError as exc:
            raise CliError(str(exc)) from None
        print((out / "sweep.md").read_text(), end="")
    else:
        out = Path(args.out or "out/study")
        result = run_study(config, out=out, progress=progress)
        print(result.table())
    print(f"== {time.perf_counter() - started:.0f} s; results in {out}")
    return EXIT_OK


def _names(text: str) -> list[str]:
    return [name.strip() for name in text.split(",") if name.strip()]


def cmd_dataset_export(args: argparse.Namespace) -> int:
    from cip_bt.dataset import export_dataset

    graph = _load(args.graph)
    path = export_dataset(graph, args.file, scene=args.scene)
    trials = {a.name: len(a.model.trials) for a in graph.actions.values()}
    samples = sum(len(t) for a in graph.actions.values() for t in a.model.trials)
    print(
        f"wrote {path}: {sum(trials.values())} demos of {len(trials)} actions "
        f"({', '.join(f'{k} {v}' for k, v in trials.items())}), {samples} samples, "
        f"the models and {len(graph.edits)} edits"
    )
    return EXIT_OK


def cmd_dataset_import(args: argparse.Namespace) -> int:
    from cip_bt.dataset import read_dataset
    from cip_bt.teaching.cip import SESSION_COMPONENTS_PER_SECOND

    recording = read_dataset(args.file, fill=_fills(args.fill), rate_hz=args.rate)
    print(f"{recording.path}: {len(recording.demonstrations)} demos; observations mapped:")
    for line in recording.mapping:
        print(f"  {line}")
    exact = recording.exact and not args.refit
    graph = recording.to_graph(
        refit=args.refit, seed=args.seed, components_per_second=SESSION_COMPONENTS_PER_SECOND
    )
    how = (
        "restored exactly from the stored models and trials" if exact
        else "encoded again: ActionModel.fit on each action's trials"
    )
    print(f"{how}; {graph.summary()}")
    out = Path(args.out)
    graph.save(out)
    print(f"saved to {out}")
    return EXIT_OK


def _fills(items: Sequence[str] | None) -> dict[str, float]:
    """``--fill NAME=VALUE`` options as a mapping."""
    fills: dict[str, float] = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            fills[name.strip()] = float(value)
        except ValueError:
            raise CliError(f"--fill {item!r}: expected NAME=NUMBER, e.g. wrench=0") from None
    return fills


# -- parser ------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``cip-bt`` (``--help`` on every subcommand)."""
    from cip_bt import __version__

    parser = argparse.ArgumentParser(
        prog="cip-bt",
        description="Teach robots conditional tasks by demonstration (collaborative "
        "incremental programming), as py_trees behaviour trees.",
    )
    parser.add_argument("--version", action="version", version=f"cip-bt {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    _add_demo(sub)
    _add_teach(sub)
    _add_run(sub)
    _add_render(sub)
    _add_trees(sub)
    _add_study(sub)
    _add_dataset(sub)
    _add_export(sub)
    return parser


def _graph_help() -> str:
    from cip_bt.data import shipped_trees

    names = ", ".join(shipped_trees()) or "none"
    return (
        "a folder with graph.yaml and models.npz, or the name of a shipped task graph "
        f"when no such folder exists ({names})"
    )


_ROBOT_HELP = "robot description (YAML) in place of the bundled Panda"
_FILL_HELP = (
    "fill a dimension the file lacks with a constant: wrench, g or h (repeatable; "
    "e.g. --fill wrench=0 --fill h=-1)"
)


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
    demo.set_defaults(func=cmd_demo)


def _add_teach(sub) -> None:
    teach = sub.add_parser(
        "teach", help="teach a task yourself on the terminal",
        description="An interactive CIP session: demonstrate, run conditions, answer the "
        "robot's questions at anomalies. Demonstrations come from the GUI teach mode "
        "(--gui) or the scripted demonstrator. What was taught is saved on quit, when "
        "the input ends and on Ctrl-C.",
    )
    teach.add_argument("--scene", required=True, help="one of the simulated scenes")
    teach.add_argument("--gui", action="store_true", help="show the simulation in a window")
    teach.add_argument("--out", default=None, help="where the graph goes (default out/SCENE)")
    teach.add_argument("--seed", type=int, default=0, help="seed of the session (default 0)")
    teach.add_argument("--robot", default=None, metavar="FILE", help=_ROBOT_HELP)
    teach.add_argument(
        "--from-dataset", default=None, metavar="FILE.h5",
        help="take the first demonstration from a recorded file (cip-bt dataset export, "
        "or robomimic-style) instead of the demonstrator",
    )
    teach.add_argument("--fill", action="append", metavar="NAME=VALUE", help=_FILL_HELP)
    teach.set_defaults(func=cmd_teach)


def _add_run(sub) -> None:
    run = sub.add_parser(
        "run", help="execute a saved task graph in simulation",
        description="Execute a saved task graph on one condition of a scene and report "
        "the outcome (exit status 1 if the goal was not reached).",
    )
    run.add_argument("graph", help=_graph_help())
    run.add_argument("--scene", required=True, help="one of the simulated scenes")
    run.add_argument("--condition", required=True, help="one of the scene's conditions")
    run.add_argument("--seed", type=int, default=0, help="seed of the placement (default 0)")
    run.add_argument("--gui", action="store_true", help="show the simulation in a window")
    run.add_argument("--robot", default=None, metavar="FILE", help=_ROBOT_HELP)
    run.add_argument(
        "--json", action="store_true",
        help="print one JSON object: success, path, anomaly, fault, duration, exit_code",
    )
    run.set_defaults(func=cmd_run)


def _add_render(sub) -> None:
    render = sub.add_parser(
        "render", help="pictures of a saved task graph and its behaviour tree",
        description="Draw the task graph and the compiled behaviour tree (.dot, .svg, .png).",
    )
    render.add_argument("graph", help=_graph_help())
    render.add_argument(
        "--out", default=None,
        help="where pictures go (default: the GRAPH folder; out/NAME for a shipped graph)",
    )
    render.set_defaults(func=cmd_render)


def _add_trees(sub) -> None:
    trees = sub.add_parser(
        "trees", help="list the task graphs that ship with cip_bt",
        description="List the shipped task graphs (name and folder); run and render "
        "accept a name in place of a folder.",
    )
    trees.set_defaults(func=cmd_trees)


SWEEP_NAMES = ("uip-press", "sbp-floor", "sbp-spacing", "turn", "cip-e", "cip-alpha")
"""The sweeps ``cip-bt study --sweep`` runs (cip_bt.study.sweeps.SWEEPS; named here so that
the parser does not load the simulation)."""


def _add_study(sub) -> None:
    study = sub.add_parser(
        "study",
        help="the simulated user study comparing CIP, SBP and UIP",
        description="Simulated users program both tasks with all three methods within one "
        "budget; each program is executed on both conditions of its task. --sweep runs one "
        "of the sweeps instead; --report writes a folder's report.md again.",
    )
    add = study.add_argument
    add("--users", type=int, default=None, help="simulated users (default 21; sweeps 10)")
    add("--executions", type=int, default=None,
        help="executions per condition and program (default 5; sweeps 3)")
    add("--seed", type=int, default=0, help="seed of the study (default 0)")
    add("--workers", type=int, default=None, help="worker processes (default: one per core)")
    add("--out", default=None, help="where results go (default out/study, out/sweeps/NAME)")
    add("--protocol", choices=("equal", "paper"), default="equal",
        help="equal budgets for all methods (default), or the paper's strict protocols")
    add("--floors", choices=("on", "off"), default="on",
        help="off: thresholds of pure Eq. 3-4, without the chi-square floor")
    add("--exclude-visited", action="store_true",
        help="SBP's pool leaves solutions it already executed out of its entry-point search")
    add("--methods", default=None, help="comma-separated methods (default CIP,SBP,UIP)")
    add("--tasks", default=None,
        help="comma-separated tasks (default reorientation,contact-sorting)")
    add("--sweep", choices=SWEEP_NAMES, default=None, help="run this sweep")
    add("--report", default=None, metavar="DIR",
        help="write DIR/report.md again from its results, variants and sweeps")
    study.set_defaults(func=cmd_study)


def _add_dataset(sub) -> None:
    dataset = sub.add_parser(
        "dataset", help="recorded demonstrations in HDF5 (robomimic's layout)",
        description="Export a task graph's trials, models and edit log to HDF5, or "
        "import a task graph from such a file (see cip_bt.dataset for the layout).",
    )
    actions = dataset.add_subparsers(dest="dataset_command", metavar="ACTION", required=True)
    export = actions.add_parser(
        "export", help="write every action's trials and the session log to FILE.h5",
        description="Write every trial of every action, the models and the edit log.",
    )
    export.add_argument("graph", help=_graph_help())
    export.add_argument("file", help="the HDF5 file to write (replaced whole)")
    export.add_argument("--scene", default=None,
                        help="the scene it was taught in (default: the graph's name)")
    export.set_defaults(func=cmd_dataset_export)
    load = actions.add_parser(
        "import", help="a task graph from FILE.h5",
        description="Encode a task graph from a demonstration file and save it. A file "
        "written by export is restored exactly; --refit, or a file without models, "
        "encodes every action again from its trials. Prints which observation key "
        "became which state dimension.",
    )
    load.add_argument("file", help="the HDF5 file")
    load.add_argument("--out", required=True, help="the graph folder to write")
    load.add_argument("--refit", action="store_true",
                      help="encode every action again even when its model is stored")
    load.add_argument("--fill", action="append", metavar="NAME=VALUE", help=_FILL_HELP)
    load.add_argument("--rate", type=float, default=None, metavar="HZ",
                      help="sample rate of a file that states none")
    load.add_argument("--seed", type=int, default=0, help="seed of a fit (default 0)")
    load.set_defaults(func=cmd_dataset_import)


def _add_export(sub) -> None:
    export = sub.add_parser(
        "export", help="write the behaviour tree as BehaviorTree.CPP v4 XML",
        description="Write the compiled tree as BehaviorTree.CPP v4 XML (for BT.CPP and "
        "Groot2); run it with cip_bt.btcpp.register.",
    )
    export.add_argument("graph", help=_graph_help())
    export.add_argument("--btcpp", required=True, metavar="FILE.xml", help="the XML file")
    export.set_defaults(func=cmd_export)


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
        print(f"cip-bt {args.command}: error: {_first_line(exc)}", file=sys.stderr)
        return EXIT_ERROR


if __name__ == "__main__":
    raise SystemExit(main())
