"""The local web server: the page, its assets and the JSON API, on aiohttp.

:class:`WebServer` runs the app in a thread of its own (its own event loop), so the
thread that ticks the robot never waits for a client. It binds 127.0.0.1 by default,
and then answers only requests addressed to a loopback name (a page elsewhere cannot
reach it through DNS rebinding). Bound to any other address it requires a token in
every request (``?token=...``, or the ``X-Token`` header): generated unless given,
shown once in the URL it prints, compared in constant time; requests without it get 403.
POST requests must say ``Content-Type: application/json``, which a page of another
site cannot send without the server's consent.

Stopping (:meth:`WebServer.stop`) ends the event streams first, then the server.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import secrets
import threading
from collections.abc import Awaitable, Callable
from importlib import resources

from aiohttp import web
from aiohttp.typedefs import Middleware
from yarl import URL

from cip_bt.web import api
from cip_bt.web.hub import Hub

ASSETS = ("index.html", "app.js", "plots.js", "style.css")
"""The page's files, in the package (no external resources: it works offline)."""

_TYPES = {".html": "text/html", ".js": "text/javascript", ".css": "text/css"}

Handler = Callable[[web.Request], Awaitable[web.StreamResponse]]


def is_loopback(host: str) -> bool:
    """Whether ``host`` (a name or an address) is this machine's loopback."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def _asset(name: str) -> str:
    return (resources.files("cip_bt.web") / "assets" / name).read_text(encoding="utf-8")


def _guard(*, token: str | None) -> Middleware:
    """The middleware that checks the token (or the loopback Host) and POST bodies."""

    @web.middleware
    async def guard(request: web.Request, handler: Handler) -> web.StreamResponse:
        if token is not None:
            given = request.query.get("token") or request.headers.get("X-Token") or ""
            if not hmac.compare_digest(given.encode(), token.encode()):
                return api.error(403, "a valid token is required (?token=... from the URL "
                                      "the server printed)")
        else:
            try:
                name = URL(f"http://{request.host}").host or ""
            except ValueError:
                name = ""
            if not is_loopback(name):
                return api.error(403, f"requests must be addressed to a loopback name, "
                                      f"not {request.host!r}")
        if request.method == "POST" and request.content_type != "application/json":
            return api.error(415, "POST bodies must be JSON (Content-Type: application/json)")
        return await handler(request)

    return guard


def make_app(hub: Hub, *, token: str | None = None) -> web.Application:
    """The web app of ``hub``: the page, its assets and the API (see :mod:`~cip_bt.web.api`)."""
    app = web.Application(middlewares=[_guard(token=token)], client_max_size=64 * 1024)
    app[api.HUB] = hub
    app[api.STOPPING] = asyncio.Event()
    app[api.SVG_CACHE] = {}
    pages = {name: _asset(name) for name in ASSETS}

    def serve(name: str) -> Handler:
        async def handler(request: web.Request) -> web.Response:
            suffix = name[name.rindex("."):]
            return web.Response(text=pages[name], content_type=_TYPES[suffix],
                                headers={"Cache-Control": "no-store"})
        return handler

    async def on_shutdown(app: web.Application) -> None:
        app[api.STOPPING].set()  # open event streams end now, not at the timeout

    app.on_shutdown.append(on_shutdown)
    app.add_routes([web.get("/", serve("index.html"))])
    app.add_routes([web.get(f"/static/{name}", serve(name)) for name in ASSETS[1:]])
    app.add_routes([
        web.get("/api/state", api.get_state),
        web.get("/api/questions", api.get_questions),
        web.post("/api/questions/{id}/answer", api.post_answer),
        web.post("/api/demonstration/start", api.post_demonstration_start),
        web.post("/api/demonstration/stop", api.post_demonstration_stop),
        web.post("/api/teleop", api.post_teleop),
        web.get("/api/graph", api.get_graph),
        web.get("/api/graph.svg", api.get_graph_svg),
        web.get("/api/tree.svg", api.get_tree_svg),
        web.get("/api/frame.jpg", api.get_frame),
        web.get("/api/log", api.get_log),
        web.get("/api/actions/{name}/band", api.get_band),
        web.get("/api/events", api.events),
    ])
    return app


class WebServer:
    """The app of a hub, served from a thread of its own.

    Args:
        hub: what the page shows.
        host: the address to bind; 127.0.0.1 by default.
        port: the port; 0 takes a free one.
        token: the token requests must carry; generated off loopback if None (on
            loopback, None requires none).

    Attributes:
        token: the token requests must carry, or None.
        url: the page's address (with the token), once started.
    """

    def __init__(self, hub: Hub, *, host: str = "127.0.0.1", port: int = 0,
                 token: str | None = None) -> None:
        self.hub = hub
        self.host = host
        self.port = int(port)
        self.token = token or (None if is_loopback(host) else secrets.token_urlsafe(18))
        self.url = ""
        self._loop: asyncio.AbstractEventLoop | None = None
        self._runner: web.AppRunner | None = None
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._failure: BaseException | None = None

    def start(self) -> str:
        """Start serving; returns the page's URL.

        Raises:
            OSError: the address cannot be bound (in use, say).
        """
        self._thread = threading.Thread(target=self._serve, name="cip-bt web", daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._failure is not None:
            raise self._failure
        return self.url

    def _serve(self) -> None:
        loop = asyncio.new_event_loop()
        self._loop = loop
        try:
            loop.run_until_complete(self._open())
        except BaseException as exc:  # noqa: BLE001 - reported to start()
            self._failure = exc
            self._ready.set()
            loop.close()
            return
        self._ready.set()
        loop.run_forever()
        loop.run_until_complete(self._close())
        loop.close()

    async def _open(self) -> None:
        app = make_app(self.hub, token=self.token)
        runner = web.AppRunner(app, handle_signals=False, shutdown_timeout=2.0,
                               access_log=None)
        await runner.setup()
        site = web.TCPSite(runner, self.host, self.port)
        await site.start()
        self._runner = runner
        server = site._server
        sockets = getattr(server, "sockets", None) or []
        self.port = int(sockets[0].getsockname()[1]) if sockets else self.port
        shown = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        shown = f"[{shown}]" if ":" in shown else shown
        query = f"?token={self.token}" if self.token else ""
        self.url = f"http://{shown}:{self.port}/{query}"

    async def _close(self) -> None:
        if self._runner is not None:
            await self._runner.cleanup()

    def stop(self) -> None:
        """End the event streams, stop serving and join the thread."""
        self.hub.stopping.set()
        loop, thread = self._loop, self._thread
        if loop is not None and thread is not None and thread.is_alive():
            loop.call_soon_threadsafe(loop.stop)
            thread.join(10.0)
