"""Executions of a shipped task graph, nominal or with a fault, recorded tick by tick.

A run executes the whole task with the monitor switched off, so that the recorded
states are those the robot measured whatever a threshold would have done: the first
anomaly that any threshold rule raises is found afterwards on the same states
(:mod:`cip_bt.evaluation.detect`), and until it fires the monitored execution is the
same as the recorded one. Each tick records the running action, its step and the
measured state; a started fault records the tick of its onset.

:func:`demonstration` records a held-out demonstration instead: a simulated user of the
study's population demonstrates the task for a condition, and the demonstration is
warped by DTW onto the path of the graph (the means of its actions, one after the
other) so that it can be measured against each action's model.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cip_bt.data import shipped_tree
from cip_bt.errors import SimulationError
from cip_bt.graph import TaskGraph
from cip_bt.learning import align_to
from cip_bt.sim import make_world
from cip_bt.sim.demonstrator import demonstrate
from cip_bt.sim.faults import FaultSpec
from cip_bt.state import GRASP_STATUS, HELD_ABOVE
from cip_bt.study.backends import Backend, WorkerDied, make_backend, run_all
from cip_bt.study.users import SimulatedUser
from cip_bt.task_tree import TaskTree
from cip_bt.teaching.execution import execute, running_action

__all__ = ["Record", "RunSpec", "demonstration", "load_tree", "run", "run_many"]


@dataclass(frozen=True)
class RunSpec:
    """One execution to record.

    Attributes:
        tree: a shipped graph's name or a graph folder.
        condition: the scene's condition.
        seed: the seed of the placement (and of a held-out user's demonstration).
        fault: what to inject, or None for a nominal run.
        onset: ``(action, step)`` at which a fault that starts in the run begins.
        user: for a held-out demonstration, the index of the user of the study's
            population who demonstrates (``fault`` is then None); None for a robot run.
        path: the actions a held-out demonstration is warped onto, in order.
    """

    tree: str
    condition: str
    seed: int
    fault: FaultSpec | None = None
    onset: tuple[str, int] | None = None
    user: int | None = None
    path: tuple[str, ...] = ()


@dataclass
class Record:
    """What a run measured, tick by tick.

    Attributes:
        spec: the run.
        actions: the running action of each tick.
        steps: the step each tick measured on its action's time axis, (T,).
        states: the measured states, (T, D) of the world's layout (15, or 17 with a camera).
        onset_tick: the first tick under the fault (None: nominal, or never injected).
        success: the scene's success check after the run.
        error: why the run could not finish ("" if it did).
        seconds: wall time of the run.
    """

    spec: RunSpec
    actions: list[str] = field(default_factory=list)
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    states: np.ndarray = field(default_factory=lambda: np.zeros((0, 15)))
    onset_tick: int | None = None
    success: bool = False
    error: str = ""
    seconds: float = 0.0

    @property
    def path(self) -> list[str]:
        """The actions in the order the run started them."""
        out: list[str] = []
        for action in self.actions:
            if not out or out[-1] != action:
                out.append(action)
        return out

    @property
    def ticks(self) -> int:
        """How many ticks were recorded."""
        return len(self.actions)


def load_tree(tree: str) -> TaskGraph:
    """The graph of ``tree``: a folder if there is one, else a shipped graph's name."""
    if os.path.isdir(tree):
        return TaskGraph.load(tree)
    return TaskGraph.load(shipped_tree(tree))


_CACHE: dict[str, Any] = {}


def _world_and_graph(tree: str) -> tuple[Any, TaskGraph]:
    """One world and graph per tree and process: building a world costs a second."""
    if tree not in _CACHE:
        graph = load_tree(tree)
        _CACHE[tree] = (make_world(_scene_of(graph)), graph)
    return _CACHE[tree]


def _scene_of(graph: TaskGraph) -> str:
    """The scene a graph was taught in: its name, the name of the scene."""
    return graph.name


def run(spec: RunSpec) -> Record:
    """Record one run (a robot execution or a held-out demonstration)."""
    started = time.perf_counter()
    world, graph = _world_and_graph(spec.tree)
    record = Record(spec=spec)
    try:
        if spec.user is not None:
            demonstration(world, graph, spec, record)
        else:
            _execute(world, graph, spec, record)
    except SimulationError as error:
        record.error = str(error)
    record.seconds = time.perf_counter() - started
    return record


def _execute(world: Any, graph: TaskGraph, spec: RunSpec, record: Record) -> None:
    world.reset(spec.condition, seed=spec.seed)
    fault = spec.fault.make() if spec.fault is not None else None
    if fault is not None and fault.at_reset:
        fault.prepare(world)
    actions: list[str] = []
    steps: list[int] = []
    states: list[np.ndarray] = []
    with TaskTree(graph, world.robot, monitoring=False) as tree:

        def until() -> bool:
            running = running_action(tree)
            if running is None:
                return False
            action, step = running
            actions.append(action)
            steps.append(step)
            states.append(world.robot.measure())
            if fault is None or fault.at_reset or fault.onset_time is not None:
                return False
            if spec.onset is not None and action == spec.onset[0] and step >= spec.onset[1]:
                upcoming = graph.actions[action].model.mean[step:, :3]
                fault.start(world, upcoming=upcoming)
                record.onset_tick = len(actions)
            return False

        try:
            execution = execute(tree, world, until=until)
            record.success = bool(execution.success)
        finally:
            # a run the simulation ended early still counts up to where it got
            _fill(record, actions, steps, states)
            if fault is not None:
                # the world is kept for the next run: nothing of this fault may stay
                fault.clear(world)
                if fault.at_reset:
                    record.onset_tick = 0 if fault.shows_at_once else effect_tick(graph, record)


def _fill(record: Record, actions: list[str], steps: list[int], states: list) -> None:
    record.actions = actions
    record.steps = np.array(steps, dtype=int)
    width = len(states[0]) if states else record.states.shape[1]
    record.states = np.array(states).reshape(-1, width)


def effect_tick(graph: TaskGraph, record: Record) -> int:
    """Where a fault of the world shows: the first tick whose step the graph plans
    holding the object (the grasp closed, the load taken), else tick 0."""
    for tick, (action, step) in enumerate(zip(record.actions, record.steps, strict=True)):
        if graph.actions[action].model.mean[step, GRASP_STATUS] > HELD_ABOVE:
            return tick
    return 0


def demonstration(world: Any, graph: TaskGraph, spec: RunSpec, record: Record) -> None:
    """Record user ``spec.user``'s demonstration for ``spec.condition`` warped onto
    ``spec.path``."""
    world.reset(spec.condition, seed=spec.seed)
    user = SimulatedUser(index=int(spec.user or 0), study_seed=spec.seed)
    measured = demonstrate(world, seed=user.session_seed(graph.name), manner=user.profile.manner())
    record.success = bool(world.success())
    models = [graph.actions[name].model for name in spec.path]
    reference = np.concatenate([model.mean for model in models])
    warped = align_to(measured, reference, std_floor=models[0].noise_floor)
    record.actions = [name for name, m in zip(spec.path, models, strict=True) for _ in m.mean]
    record.steps = np.concatenate([np.arange(m.n_steps) for m in models])
    record.states = warped


RETRIES = 2
"""How many times a run whose worker died is recorded again before the evaluation stops."""


def run_many(
    specs: Sequence[RunSpec],
    *,
    workers: int | None = None,
    backend: Backend | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[Record]:
    """Record ``specs`` on ``backend`` (processes of this machine, ``workers`` of them,
    one per core by default), in order; a run whose worker died is recorded again."""
    say = progress or (lambda text: None)
    every = max(1, len(specs) // 10)
    finished = 0

    def done(index: int, record: Record) -> None:
        nonlocal finished
        finished += 1
        if finished % every == 0 or finished == len(specs):
            say(f"[{finished:4d}/{len(specs)}] runs recorded")

    def retry(index: int, attempt: int, exc: WorkerDied) -> None:
        say(f"recording run {index} again (attempt {attempt + 1}): {exc}")

    if backend is None:
        backend = make_backend("local", workers=workers, program=run)
    return run_all(
        specs, backend=backend, retries=RETRIES, describe=_describe, on_done=done,
        on_retry=retry,
    )


def _describe(spec: RunSpec) -> str:
    what = "a held-out demonstration" if spec.user is not None else "a run"
    return f"{what} of {spec.tree} ({spec.condition}, seed {spec.seed})"
