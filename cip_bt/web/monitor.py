"""``serve``: a live page for a task tree that your own application ticks.

::

    from cip_bt.web import serve

    with serve(task, world=world) as monitor:      # world: optional, for the camera
        tree.add_post_tick_handler(monitor.post_tick)
        print(monitor.url)
        ...                                          # tick your tree as before

The page shows the task graph with the running action and the path taken, the
behaviour tree with each node's status on the last tick, and the running action's
D/epsilon and learned band, as for a teaching session; nobody answers questions there
(the host application decides what happens at an anomaly). :meth:`TaskMonitor.post_tick`
only reads the tree; anything it raises is counted and dropped, never raised into the
host's loop.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from cip_bt.web.frames import MirrorCamera
from cip_bt.web.hub import Hub
from cip_bt.web.server import WebServer
from cip_bt.web.watch import TreeWatch

if TYPE_CHECKING:
    from cip_bt.sim import World
    from cip_bt.task_tree import TaskTree


class TaskMonitor:
    """The page of a host application's task tree; made by :func:`serve`.

    Attributes:
        url: the page's address (with the token, off loopback).
        hub: what the page shows.
        errors: how many times watching a tick failed (and was dropped).
    """

    def __init__(self, task: TaskTree, *, world: World | None, server_options: dict[str, Any],
                 title: str) -> None:
        self.task = task
        self.world = world
        self.hub = Hub(mode="monitor", title=title)
        self.watch = TreeWatch(self.hub, tree=lambda: task)
        self.camera = MirrorCamera(world) if world is not None else None
        self.hub.camera = self.camera
        self.server = WebServer(self.hub, **server_options)
        self.errors = 0
        self.url = ""

    def start(self) -> str:
        """Start serving; returns the URL."""
        if self.camera is not None:
            self.camera.wait_first()
        self.url = self.server.start()
        self.watch.publish()
        return self.url

    def post_tick(self, tree: object = None) -> None:
        """Watch the tick that just ended (a py_trees post-tick handler: the tree
        argument is ignored). Never raises."""
        try:
            self.watch.after_tick()
            if self.camera is not None and self.world is not None:
                self.camera.after_tick(self.world)
        except Exception:  # noqa: BLE001 - a monitor must never break the host's loop
            self.errors += 1

    def close(self) -> None:
        """Stop serving and end the camera process."""
        self.server.stop()
        if self.camera is not None:
            self.camera.close()

    def __enter__(self) -> TaskMonitor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def serve(
    task: TaskTree,
    *,
    host: str = "127.0.0.1",
    port: int = 0,
    world: World | None = None,
    token: str | None = None,
    title: str | None = None,
) -> TaskMonitor:
    """Serve a live page of ``task``, a :class:`~cip_bt.task_tree.TaskTree` your
    application ticks; call :meth:`TaskMonitor.post_tick` after each tick.

    Args:
        task: the task to watch.
        host: the address to bind; off loopback a token is required.
        port: the port; 0 takes a free one (see :attr:`TaskMonitor.url`).
        world: the simulated world the task runs in, for the camera; None: no camera.
        token: the token off loopback; generated if None.
        title: the page's heading; the task's name by default.

    Returns:
        The running monitor; :meth:`TaskMonitor.close` (or leaving ``with``) stops it.
    """
    monitor = TaskMonitor(
        task, world=world, server_options={"host": host, "port": port, "token": token},
        title=title or f"monitoring {task.name}",
    )
    monitor.start()
    return monitor
