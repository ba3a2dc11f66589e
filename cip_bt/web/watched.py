"""A world watched from the web: every tick is paced, observed and can be stopped.

:class:`WatchedWorld` stands in for a :class:`~cip_bt.sim.World` wherever a session
takes one: it passes every attribute through, and its :meth:`~WatchedWorld.step` also
keeps simulated time at ``speed`` times the wall clock, calls the observers after the
tick, and raises :class:`~cip_bt.web.questions.Stopped` once the web session stops. A
session's executions stop their tree when a step raises, so the robot is held.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING, Any, cast

from cip_bt.web.questions import Stopped

if TYPE_CHECKING:
    from cip_bt.sim import World

Observer = Callable[["World"], object]
"""Called with the world after a tick (or a reset)."""


class WatchedWorld:
    """A world whose ticks are paced, observed and stoppable.

    Args:
        world: the world to watch (it keeps ``realtime`` off; pacing is done here).
        speed: simulated seconds per wall-clock second; 0 runs as fast as it can.
    """

    _OWN = frozenset({"_world", "_speed", "_origin", "_observers", "_resets", "_stop", "ticks"})

    def __init__(self, world: World, *, speed: float = 1.0) -> None:
        if speed < 0.0:
            raise ValueError(f"speed must be at least 0, got {speed}")
        world.realtime = False
        self._world = world
        self._speed = float(speed)
        self._origin: tuple[float, float] | None = None
        self._observers: list[Observer] = []
        self._resets: list[Observer] = []
        self._stop = threading.Event()
        self.ticks = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(self._world, name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in WatchedWorld._OWN:
            object.__setattr__(self, name, value)
        else:
            setattr(self._world, name, value)

    @property
    def world(self) -> World:
        """The world being watched."""
        return self._world

    def as_world(self) -> World:
        """This stand-in, typed as the world it passes everything through to."""
        return cast("World", self)

    @property
    def speed(self) -> float:
        """Simulated seconds per wall-clock second (0: as fast as it can)."""
        return self._speed

    @contextlib.contextmanager
    def paced(self, speed: float) -> Iterator[None]:
        """Run at ``speed`` inside the block (a person teleoperates in real time)."""
        before = self._speed
        self._speed, self._origin = float(speed), None
        try:
            yield
        finally:
            self._speed, self._origin = before, None

    def observe(self, observer: Observer) -> None:
        """Call ``observer(world)`` after every tick."""
        self._observers.append(observer)

    def unobserve(self, observer: Observer) -> None:
        """Stop calling ``observer`` after ticks."""
        self._observers.remove(observer)

    def on_reset(self, observer: Observer) -> None:
        """Call ``observer(world)`` after every reset."""
        self._resets.append(observer)

    def stop(self) -> None:
        """Make the next step hold the robot and raise :class:`Stopped`."""
        self._stop.set()

    @property
    def stopping(self) -> bool:
        """Whether :meth:`stop` was called."""
        return self._stop.is_set()

    def step(self) -> None:
        """One tick of the world, paced and observed.

        Raises:
            Stopped: the web session is stopping; the robot is held first, whoever was
                driving it (an execution, a recording, the scripted demonstrator).
        """
        if self._stop.is_set():
            self._world.robot.hold()
            raise Stopped("the session is stopping")
        self._world.step()
        self.ticks += 1
        if self._speed > 0.0:
            self._pace()
        for observer in self._observers:
            observer(self._world)

    def reset(self, condition: str | None = None, seed: int | None = None) -> None:
        """Reset the world (see :meth:`~cip_bt.sim.World.reset`), then tell the
        observers."""
        self._world.reset(condition, seed)
        self._origin = None
        for observer in self._resets:
            observer(self._world)

    def _pace(self) -> None:
        now = time.perf_counter()
        sim = self._world.time
        if self._origin is None or sim < self._origin[1]:
            self._origin = (now, sim)
        wall, start = self._origin
        lag = wall + (sim - start) / self._speed - now
        if lag > 0.0:
            self._stop.wait(lag)
        elif lag < -0.25:
            # far behind (a pause for a question, a slow machine): start pacing afresh
            self._origin = (now, sim)
