"""``cip-bt inbox``: the questions a task asked while nobody was there, answered later.

``inbox list GRAPH`` lists them and how they group against the graph as it is now;
``inbox show GRAPH ID`` shows one; ``inbox answer GRAPH ID CHOICE`` answers it (extend,
refine_user, refine_auto) in the simulated scene, the world restored from the
question's snapshot, and saves the graph and the inbox; ``inbox dismiss GRAPH ID``
closes one unanswered; ``inbox clear GRAPH`` answers them all as the scripted user
would (what ``cip-bt conveyor`` does). ``--web`` on ``answer`` and ``clear`` puts the
questions on the page instead (docs/web.md).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path

from cip_bt.cli.common import EXIT_ERROR, EXIT_OK, check_scene, load
from cip_bt.cli.tasks import _add_web
from cip_bt.errors import CliError, InboxError
from cip_bt.text import printable, printable_lines


def cmd_inbox_list(args: argparse.Namespace) -> int:
    """``cip-bt inbox list``: every question, then the open ones grouped."""
    from cip_bt.inbox import group_questions

    graph, inbox = _load(args.graph)
    _say(f"{graph.name} (revision {graph.revision}): {len(inbox)} questions, "
          + ", ".join(f"{n} {k}" for k, n in inbox.counts().items()))
    for question in inbox:
        _say(f"  {question.describe()}")
    grouping = group_questions(graph, inbox.open())
    for group in grouping.groups:
        anomaly = group.leader.anomaly()
        _say(f"situation {' '.join(group.ids)}: {anomaly.modality} anomaly in "
              f"{anomaly.action} at step {anomaly.t_anomaly} of revision {graph.revision}; "
              f"answer {group.ids[0]}")
    for refused in grouping.refused:
        _say(f"no longer standing: {refused.refusal()}")
    return EXIT_OK


def cmd_inbox_show(args: argparse.Namespace) -> int:
    """``cip-bt inbox show``: one question, its figures and its verdict now."""
    from cip_bt.inbox import replay

    graph, inbox = _load(args.graph)
    question = _get(inbox, args.id)
    _say(question.describe())
    _say(f"  asked at revision {question.revision}; {len(question.samples)} samples of the "
          f"run up to the anomaly ({question.t_anomaly + 1} of {question.action}), "
          f"{len(question.after)} after it ({question.policy})")
    peak = question.ratio_series.max(axis=0)
    _say("  largest D/epsilon in the action: "
          + ", ".join(f"{k} {v:.2f}" for k, v in zip(question.ratios, peak, strict=True)))
    if question.snapshot is not None:
        snap = question.snapshot
        _say(f"  snapshot: scene {snap.get('scene')}, condition {snap.get('condition')}, "
              f"seed {snap.get('seed')}, at {snap.get('time', 0.0):.2f} s")
    if question.answer is not None:
        _say(f"  {question.status}: {question.answer}")
    if question.is_open:
        found = replay(graph, question)
        why = found.refusal()
        if why is None:
            now = found.anomaly()
            _say(f"  stands at revision {graph.revision}: {now.modality} anomaly in "
                  f"{now.action} at step {now.t_anomaly}; answers: extend, refine_auto"
                  + (", refine_user" if graph.nodes[graph.action(now.action).target].kind
                     == "end" else ""))
        else:
            _say(f"  {why}")
    return EXIT_OK


def cmd_inbox_answer(args: argparse.Namespace) -> int:
    """``cip-bt inbox answer``: one answer, given in the restored scene; saved."""
    from cip_bt.inbox import group_questions, save_inbox
    from cip_bt.teaching.later import answer_question

    if args.web:
        return _answer_web(args)
    if args.id is None or args.choice is None:
        raise CliError("give the question's ID and the CHOICE (or --web to answer on the page)")
    graph, inbox = _load(args.graph)
    question = _get(inbox, args.id)
    scene = _scene(args, graph.name)
    grouping = group_questions(graph, inbox.open())
    group = next((g.ids for g in grouping.groups if question.id in g.ids), [question.id])
    with _session(args, scene, graph) as session:
        try:
            done = answer_question(session, inbox, question.id, args.choice, group=group)
        except InboxError as exc:
            raise CliError(str(exc)) from None
    folder = Path(args.graph)
    graph.save(folder)  # the graph first: an inbox never says answered before it is
    save_inbox(inbox, folder)
    _say(done.describe())
    _say(graph.summary())
    return EXIT_OK


def _answer_web(args: argparse.Namespace) -> int:
    """``inbox answer GRAPH --web``: the inbox on the page, answered there."""
    from cip_bt.cli.tasks import _web_options

    if args.id is not None:
        raise CliError("with --web the page says which question to answer: give no ID")
    options = _web_options(args)
    from cip_bt.web.inbox import answer_in_browser

    graph, _ = _load(args.graph)
    session, ended = answer_in_browser(
        folder=Path(args.graph), scene=_scene(args, graph.name), seed=args.seed,
        options=options, robot=args.robot,
    )
    if ended is not None:
        _say(f"cip-bt inbox: {ended}; what was answered is saved in {args.graph}",
              file=sys.stderr)
    _say(session.graph.summary() if session.graph else "")
    return EXIT_ERROR if ended in ("interrupted", "terminated") else EXIT_OK


def cmd_inbox_dismiss(args: argparse.Namespace) -> int:
    """``cip-bt inbox dismiss``: close a question unanswered."""
    from cip_bt.inbox import save_inbox
    from cip_bt.teaching.later import dismiss

    _, inbox = _load(args.graph)
    try:
        question = dismiss(inbox, args.id, reason=args.reason)
    except InboxError as exc:
        raise CliError(str(exc)) from None
    save_inbox(inbox, Path(args.graph))
    _say(question.describe())
    return EXIT_OK


def cmd_inbox_clear(args: argparse.Namespace) -> int:
    """``cip-bt inbox clear``: every question answered as the scripted user would."""
    from cip_bt.inbox import save_inbox
    from cip_bt.teaching import ScriptedTeacher
    from cip_bt.teaching.later import clear_inbox

    graph, inbox = _load(args.graph)
    scene = _scene(args, graph.name)
    with _session(args, scene, graph, teacher=ScriptedTeacher(seed=args.seed)) as session:
        clearing = clear_inbox(session, inbox)
    folder = Path(args.graph)
    graph.save(folder)
    save_inbox(inbox, folder)
    for line in clearing.to_dict()["answers"]:
        _say(f"answered {line}")
    _say(f"{len(clearing.answers)} answers, {len(clearing.dismissed)} dismissed, "
          f"{clearing.checks} checks, {clearing.demonstrations} demonstrations, "
          f"{clearing.ticks / 50.0:.0f} s simulated; {inbox.counts()}")
    _say(graph.summary())
    return EXIT_OK


class _Answering:
    """The user answering on the terminal: demonstrations by the scripted demonstrator
    (or in the GUI), merge offers answered as ``--merge`` says."""

    def __init__(self, terminal, merge: str) -> None:
        self.terminal = terminal
        self.merge_answer = merge

    def demonstrate(self, world):
        return self.terminal.demonstrate(world)

    def choose(self, anomaly, *, world, graph):
        return self.terminal.choose(anomaly, world=world, graph=graph)

    def restore(self, world) -> None:
        world.reset(world.condition, world.seed)

    def merge(self, match, *, world, graph) -> bool:
        if self.merge_answer == "ask":
            return self.terminal.merge(match, world=world, graph=graph)
        return self.merge_answer == "yes"


@contextlib.contextmanager
def _session(args: argparse.Namespace, scene: str, graph, *, teacher=None) -> Iterator:
    """A CIP session resumed on ``graph`` in a world of ``scene``."""
    from cip_bt.sim import make_world
    from cip_bt.teaching import CipSession, TerminalTeacher

    with make_world(scene, seed=args.seed, gui=args.gui, robot=args.robot) as world:
        world.realtime = args.gui
        teacher = teacher or _Answering(TerminalTeacher(seed=args.seed), args.merge)
        session = CipSession(world, teacher, seed=args.seed, task_name=graph.name, echo=print)
        session.resume(graph)
        yield session


def _load(folder: str):
    from cip_bt.inbox import load_inbox

    if not Path(folder).is_dir():
        raise CliError(f"{folder}: no such graph folder (the inbox lives in a graph's folder)")
    graph = load(folder)
    return graph, load_inbox(folder, graph=graph.name)


def _get(inbox, question_id: str):
    try:
        return inbox.get(question_id)
    except InboxError as exc:
        raise CliError(str(exc)) from None


def _scene(args: argparse.Namespace, name: str) -> str:
    from cip_bt.sim.scenes import SCENES

    scene = args.scene or (name if name in SCENES else None)
    if scene is None:
        raise CliError(f"--scene is needed: graph {printable(name)!r} is not named after a scene")
    check_scene(scene)
    return scene


def _say(text: object, **options) -> None:
    """Print ``text``, each line through :func:`~cip_bt.text.printable`: names, reasons and
    snapshots come from the inbox's file, which anyone may have written."""
    print(printable_lines(text), **options)


def add_parsers(sub) -> None:
    """Add ``inbox`` and its subcommands."""
    inbox = sub.add_parser(
        "inbox", help="questions asked while nobody was there, answered later",
        description="The questions a task kept in its graph's folder (inbox.json) while "
        "it ran unattended: list, show, answer, dismiss, or clear them all.",
    )
    commands = inbox.add_subparsers(dest="inbox_command", metavar="SUBCOMMAND", required=True)
    listing = commands.add_parser("list", help="every question, and how they group now")
    listing.add_argument("graph", help="the graph's folder")
    listing.set_defaults(func=cmd_inbox_list)
    show = commands.add_parser("show", help="one question and whether it stands now")
    show.add_argument("graph", help="the graph's folder")
    show.add_argument("id", help="the question's id (q1, q2, ...)")
    show.set_defaults(func=cmd_inbox_show)
    answer = commands.add_parser(
        "answer", help="answer one question in the restored scene; saves graph and inbox")
    answer.add_argument("graph", help="the graph's folder")
    answer.add_argument("id", nargs="?", default=None, help="the question's id")
    answer.add_argument("choice", nargs="?", default=None,
                        choices=("extend", "refine_user", "refine_auto"),
                        help="a new action for the situation, or a refinement (the rest "
                        "shown by the user, or the robot finishing it)")
    _simulation_options(answer)
    answer.add_argument("--merge", choices=("ask", "yes", "no"), default="no",
                        help="what to say if the new action's end matches a state of the "
                        "task (default no; ask: on the terminal)")
    _add_web(answer, "answer the inbox in the browser: a local web app (the questions and "
             "the demonstrations")
    answer.set_defaults(func=cmd_inbox_answer)
    dismiss = commands.add_parser("dismiss", help="close a question unanswered")
    dismiss.add_argument("graph", help="the graph's folder")
    dismiss.add_argument("id", help="the question's id")
    dismiss.add_argument("--reason", default="dismissed by the user", help="why, for the record")
    dismiss.set_defaults(func=cmd_inbox_dismiss)
    clear = commands.add_parser(
        "clear", help="answer every question as the scripted user would, and check each")
    clear.add_argument("graph", help="the graph's folder")
    _simulation_options(clear)
    clear.set_defaults(func=cmd_inbox_clear)


def _simulation_options(parser) -> None:
    parser.add_argument("--scene", default=None,
                        help="the simulated scene (default: the graph's name)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the session (default 0)")
    parser.add_argument("--gui", action="store_true", help="demonstrate in the GUI")
    parser.add_argument("--robot", default=None, metavar="FILE",
                        help="robot description (YAML) in place of the bundled Panda")
