"""An HTTP client for the web tests (aiohttp's), and a server of a hub on a free port."""

from __future__ import annotations

import asyncio
import contextlib
import json
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import aiohttp

from cip_bt.web.hub import Hub
from cip_bt.web.server import WebServer


@dataclass
class Answer:
    """An HTTP answer: status, headers, the body as bytes and as JSON (or None)."""

    status: int
    headers: dict[str, str]
    body: bytes

    @property
    def json(self) -> Any:
        try:
            return json.loads(self.body)
        except ValueError:
            return None


def request(method: str, url: str, *, body: Any = None, raw: str | None = None,
            headers: dict[str, str] | None = None) -> Answer:
    """One request with aiohttp's client; ``body`` is sent as JSON, ``raw`` as it is."""

    async def go() -> Answer:
        async with aiohttp.ClientSession() as session:
            sent = dict(headers or {})
            data: Any = raw
            if body is not None:
                data = json.dumps(body)
                sent.setdefault("Content-Type", "application/json")
            elif raw is not None:
                sent.setdefault("Content-Type", "application/json")
            async with session.request(method, url, data=data, headers=sent) as response:
                return Answer(response.status, dict(response.headers), await response.read())

    return asyncio.run(go())


def post(url: str, body: Any = None, **kwargs: Any) -> Answer:
    """POST ``body`` as JSON (an empty object by default)."""
    return request("POST", url, body={} if body is None and "raw" not in kwargs else body,
                   **kwargs)


@contextlib.contextmanager
def serving(hub: Hub, **options: Any) -> Iterator[str]:
    """Serve ``hub`` on a free port of 127.0.0.1; yields the base URL (no slash)."""
    server = WebServer(hub, port=0, **options)
    server.start()
    try:
        yield f"http://127.0.0.1:{server.port}"
    finally:
        server.stop()
