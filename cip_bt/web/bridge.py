"""The bridge between a simulated session and its page: one object holds the pieces.

A :class:`WebBridge` wraps the session's world in a
:class:`~cip_bt.web.watched.WatchedWorld` (paced, observed, stoppable), watches the task
tree after every tick (:class:`~cip_bt.web.watch.TreeWatch`), mirrors the world into a
camera process (:class:`~cip_bt.web.frames.MirrorCamera`) and serves the
:class:`~cip_bt.web.hub.Hub` they fill (:class:`~cip_bt.web.server.WebServer`).
:meth:`WebBridge.serving` runs the server around a block and makes Ctrl-C and SIGTERM
end the block as ``KeyboardInterrupt`` (the session's code stops the robot on the way
out), withdrawing any pending question.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from cip_bt.records import plain
from cip_bt.web.frames import MirrorCamera
from cip_bt.web.hub import Hub
from cip_bt.web.questions import QuestionBox
from cip_bt.web.server import WebServer
from cip_bt.web.teleop import TeleopChannel, TeleopLimits
from cip_bt.web.watch import TreeWatch
from cip_bt.web.watched import WatchedWorld

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.task_tree import TaskTree
    from cip_bt.teaching.log import SessionLog


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived: the session ends as on Ctrl-C."""


@dataclass(frozen=True)
class WebOptions:
    """How a session is served.

    Attributes:
        host: the address to bind (a token is required off loopback).
        port: the port (0: a free one).
        speed: simulated seconds per wall-clock second (0: as fast as it can;
            teleoperated recordings always run in real time).
        camera: render camera frames (a mirror process).
        token: the token off loopback; generated if None.
        limits: the bounds of teleoperation.
    """

    host: str = "127.0.0.1"
    port: int = 8765
    speed: float = 1.0
    camera: bool = True
    token: str | None = None
    limits: TeleopLimits = TeleopLimits()


class WebBridge:
    """A simulated session's world, tree, camera and server (see the module).

    Args:
        world: the session's world.
        mode: ``"teach"`` or ``"run"``.
        title: what the page is headed with.
        options: how it is served.
        tree: returns the task tree to watch now (None before anything is taught).
    """

    def __init__(
        self, world: World, *, mode: str, title: str, options: WebOptions,
        tree: Callable[[], TaskTree | None],
    ) -> None:
        self.options = options
        self.watched = WatchedWorld(world, speed=options.speed)
        self.questions = QuestionBox()
        self.teleop = TeleopChannel(limits=options.limits)
        self.hub = Hub(mode=mode, title=title, questions=self.questions, teleop=self.teleop)
        self.watch = TreeWatch(self.hub, tree=tree)
        self.camera = MirrorCamera(world) if options.camera else None
        self.hub.camera = self.camera
        self.watched.observe(self._after_tick)
        self.watched.on_reset(self._after_reset)
        self.server = WebServer(self.hub, host=options.host, port=options.port,
                                token=options.token)

    @property
    def world(self) -> World:
        """The watched world, to hand to the session in place of the world itself."""
        return self.watched.as_world()

    def _after_tick(self, world: World) -> None:
        self.watch.after_tick()
        if self.camera is not None:
            self.camera.after_tick(world)

    def _after_reset(self, world: World) -> None:
        self.watch.new_run()
        if self.camera is not None:
            self.camera.after_tick(world)

    def follow_log(self, log: SessionLog, echo: Callable[[str], object] | None = None) -> None:
        """Send each new entry of ``log`` to the page (and to ``echo``, e.g. print)."""
        def forward(text: str) -> None:
            if echo is not None:
                echo(text)
            entry = log.entries[-1]
            self.hub.log(plain(entry.to_dict()))
            if entry.kind == "anomaly":
                self.hub.set(anomaly=plain(entry.data))
            elif entry.kind == "run" and entry.data.get("anomaly") is None:
                self.hub.set(anomaly=None)
            self.watch.publish()

        log.echo = forward

    def say(self, text: str, *, kind: str = "info", **data: Any) -> None:
        """Put a line of the session (not of its log) on the page."""
        self.hub.log({**plain(data), "kind": kind, "text": text})

    def phase(self, text: str) -> None:
        """What the session does now, for the page's header."""
        self.hub.set(phase=text)
        self.watch.publish()

    @contextlib.contextmanager
    def serving(self, *, announce: Callable[[str], object] = print) -> Iterator[str]:
        """Serve the page around the block; yields its URL.

        Inside the block Ctrl-C and SIGTERM raise ``KeyboardInterrupt`` (SIGTERM as
        :class:`Terminated`) in the main thread. Leaving the block withdraws pending
        questions, stops the world's ticks, the server and the camera.
        """
        previous = None
        try:
            if self.camera is not None:
                self.camera.wait_first()
            url = self.server.start()
            announce(f"cip-bt web: serving on {url}")
            previous = _on_sigterm()
            self.watch.publish()
            yield url
        finally:
            self.questions.stop()
            self.watched.stop()
            with contextlib.suppress(Exception):  # the world may be closed already
                self.watched.world.robot.hold()  # whatever ended the block
            _restore_sigterm(previous)
            self.server.stop()
            if self.camera is not None:
                self.camera.close()


def _raise_terminated(signum: int, frame: object) -> None:
    raise Terminated()


def _on_sigterm() -> Any:
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


def _restore_sigterm(previous: Any) -> None:
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)
