"""Fault injection for saved task graphs: kills during a save, and graph contents to compare.

:func:`kill_during_save` saves graphs in child processes whose ``os.fsync`` is slowed
down, kills each child with SIGKILL at a seeded random instant of its save and loads the
folder after every kill. :func:`cut_at_every_step` ends a saving child, as abruptly
(``os._exit``), just before its k-th file-system step (fsync, rename, unlink), for every
k until a save completes. A kill is a loss when the folder then does not load, or loads
a graph equal to neither the graph it held before nor the one being saved.

Children are forked from a forkserver that has imported cip_bt once, so a kill costs
the save's duration, not an interpreter start.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import random
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from cip_bt.graph import TaskGraph
from cip_bt.graph import files as graph_files


def content(graph: TaskGraph) -> str:
    """A digest of everything a saved graph holds: structure, edit log and arrays' bits."""
    digest = hashlib.sha256()
    head = {
        "name": graph.name,
        "revision": graph.revision,
        "parameters": {k: float(v) for k, v in graph.parameters.items()},
        "nodes": [n.to_dict() for n in graph.nodes.values()],
        "actions": [
            [a.name, a.source, a.target, a.origin, a.retries] for a in graph.actions.values()
        ],
        "edits": [[e.revision, e.kind, e.summary, e.details, e.anomaly] for e in graph.edits],
    }
    digest.update(json.dumps(head, sort_keys=True, default=repr).encode())
    for action in graph.actions.values():
        for key, value in sorted(action.model.to_arrays().items()):
            digest.update(f"{action.name}/{key}{value.dtype.str}{value.shape}".encode())
            digest.update(value.tobytes())
    return digest.hexdigest()


def _save_slowly(source: str, target: str, fsync_delay: float, conn) -> None:
    """Child: load ``source``, make fsync slow, save into ``target``; say "ready" when the
    save starts writing (encoding and checking come first and touch no file)."""
    graph = TaskGraph.load(source)
    real_fsync = os.fsync

    def slow_fsync(fd: int) -> None:
        time.sleep(fsync_delay)
        real_fsync(fd)

    os.fsync = slow_fsync
    make_folder = getattr(graph_files, "_make_folder", None)
    if make_folder is None:  # a save without that seam: ready before it starts
        conn.send("ready")
    else:

        def ready_then_make(folder):
            conn.send("ready")
            make_folder(folder)

        graph_files._make_folder = ready_then_make
    graph.save(target)
    conn.send("saved")


def _save_until(source: str, target: str, budget: int, conn) -> None:
    """Child: load ``source`` and save it into ``target``, exiting before step ``budget``."""
    graph = TaskGraph.load(source)
    steps = [0]

    def counted(real):
        def step(*args, **kwargs):
            steps[0] += 1
            if steps[0] > budget:
                os._exit(3)  # as abrupt as a kill: no cleanup, no buffers flushed
            return real(*args, **kwargs)

        return step

    for name in ("fsync", "replace", "rename", "unlink"):
        setattr(os, name, counted(getattr(os, name)))
    graph.save(target)
    conn.send(steps[0])


def cut_at_every_step(old: Path, new: TaskGraph, workdir: Path) -> KillReport:
    """Save ``new`` over a copy of the folder ``old``, cut before each step in turn."""
    workdir = Path(workdir)
    source = workdir / "source"
    new.save(source)
    digests = [content(TaskGraph.load(old)), content(TaskGraph.load(source))]
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["cip_bt.graph", __name__])
    report = KillReport()
    for budget in range(1000):
        target = workdir / f"cut{budget}"
        shutil.copytree(old, target)
        parent, child = context.Pipe()
        process = context.Process(
            target=_save_until, args=(str(source), str(target), budget, child)
        )
        process.start()
        process.join(120)
        completed = process.exitcode == 0
        parent.close()
        child.close()
        if process.exitcode not in (0, 3):
            raise RuntimeError(f"the saving child failed (exit code {process.exitcode})")
        report.kills += not completed
        try:
            now = content(TaskGraph.load(target))
        except Exception as exc:  # any failure to load is a loss, reported by name
            report.losses += 1
            report.failures.append(f"step {budget}: {type(exc).__name__}: {exc}")
        else:
            if now not in digests:
                report.losses += 1
                report.failures.append(f"step {budget}: loaded a graph equal to neither")
            report.old += now == digests[0] and not completed
            report.new += now == digests[1] and not completed
        if completed:
            return report
    raise RuntimeError("the save did not complete within 1000 steps")


def _save_alternately(sources: list[str], target: str, saves: int, conn) -> None:
    """Child: save the graphs of ``sources`` into ``target`` in turn, ``saves`` times."""
    graphs = [TaskGraph.load(source) for source in sources]
    conn.send("ready")
    for i in range(saves):
        graphs[i % len(graphs)].save(target)
    conn.send("saved")


def load_while_saving(graphs: tuple[TaskGraph, TaskGraph], workdir: Path, *, saves: int = 30):
    """Load a folder over and over while another process saves into it; returns
    (loads, failures): every load must give one of the two graphs."""
    workdir = Path(workdir)
    sources = [workdir / f"source{i}" for i in range(len(graphs))]
    for source, graph in zip(sources, graphs, strict=True):
        graph.save(source)
    digests = [content(TaskGraph.load(s)) for s in sources]
    target = workdir / "graph"
    graphs[0].save(target)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["cip_bt.graph", __name__])
    parent, child = context.Pipe()
    process = context.Process(
        target=_save_alternately, args=([str(s) for s in sources], str(target), saves, child)
    )
    process.start()
    loads, failures = 0, []
    try:
        if not parent.poll(120) or parent.recv() != "ready":
            raise RuntimeError("the saving child did not start")
        while not parent.poll(0):
            loads += 1
            try:
                if content(TaskGraph.load(target)) not in digests:
                    failures.append("loaded a graph equal to neither")
            except Exception as exc:  # any failure to load is a failure, reported by name
                failures.append(f"{type(exc).__name__}: {exc}")
    finally:
        process.join(120)
        parent.close()
        child.close()
    if process.exitcode != 0:
        raise RuntimeError(f"the saving child failed (exit code {process.exitcode})")
    return loads, failures


@dataclass
class KillReport:
    """What :func:`kill_during_save` found."""

    kills: int = 0
    losses: int = 0
    old: int = 0
    new: int = 0
    save_seconds: float = 0.0
    failures: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """One line for a person."""
        return (
            f"kill during save: {self.kills} kills, {self.losses} losses "
            f"({self.old} left the old graph, {self.new} the new one; "
            f"one slow save takes {self.save_seconds:.2f} s)"
        )


def kill_during_save(
    graphs: tuple[TaskGraph, TaskGraph],
    workdir: Path,
    *,
    kills: int = 50,
    seed: int = 0,
    fsync_delay: float = 0.02,
) -> KillReport:
    """Kill saving children at random instants; count kills and lost graphs.

    The folder ``workdir / "graph"`` starts with ``graphs[0]``; each round saves the
    graph it does not hold and kills the child somewhere within its save.
    """
    workdir = Path(workdir)
    sources = []
    for i, graph in enumerate(graphs):
        sources.append(workdir / f"source{i}")
        graph.save(sources[-1])
    digests = [content(TaskGraph.load(s)) for s in sources]
    target = workdir / "graph"
    graphs[0].save(target)
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["cip_bt.graph", __name__])
    report = KillReport()
    report.save_seconds = _run_child(context, sources[1], target, fsync_delay, None)
    holds = 1
    rng = random.Random(seed)
    for _ in range(kills):
        delay = rng.uniform(0.0, 1.1 * report.save_seconds)
        _run_child(context, sources[1 - holds], target, fsync_delay, delay)
        report.kills += 1
        try:
            now = content(TaskGraph.load(target))
        except Exception as exc:  # any failure to load is a loss, reported by name
            report.losses += 1
            report.failures.append(f"{type(exc).__name__}: {exc}")
            graphs[holds].save(target)  # so that every kill starts from a good folder
            continue
        if now == digests[holds]:
            report.old += 1
        elif now == digests[1 - holds]:
            report.new += 1
            holds = 1 - holds
        else:
            report.losses += 1
            report.failures.append("loaded a graph equal to neither")
            graphs[holds].save(target)
    return report


def _run_child(context, source: Path, target: Path, fsync_delay: float, kill_after) -> float:
    """Run one saving child; kill it ``kill_after`` seconds after it is ready, or let it
    finish (None) and return how long its save took."""
    parent, child = context.Pipe()
    process = context.Process(
        target=_save_slowly, args=(str(source), str(target), fsync_delay, child)
    )
    process.start()
    try:
        if not parent.poll(120) or parent.recv() != "ready":
            raise RuntimeError("the saving child did not start")
        start = time.perf_counter()
        if kill_after is None:
            if not parent.poll(120) or parent.recv() != "saved":
                raise RuntimeError("the saving child did not finish")
            return time.perf_counter() - start
        time.sleep(kill_after)
        process.kill()
        return kill_after
    finally:
        process.join(30)
        parent.close()
        child.close()
