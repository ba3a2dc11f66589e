"""The JSON API behind the page: what each route answers (see docs/web.md).

Every handler reads the :class:`~cip_bt.web.hub.Hub` of the app, or hands a checked
request to the question box or the teleoperation channel. Bad input gets a 4xx answer
``{"error": message, "status": code}`` and changes nothing.
"""

from __future__ import annotations

import asyncio
import json
import math
from typing import Any

from aiohttp import web

from cip_bt.state import DIMENSION_NAMES
from cip_bt.web.hub import Hub
from cip_bt.web.questions import AnswerError
from cip_bt.web.svg import to_svg
from cip_bt.web.teleop import TeleopError, parse_command

HUB = web.AppKey("hub", Hub)
STOPPING = web.AppKey("stopping", asyncio.Event)
SVG_CACHE = web.AppKey("svg_cache", dict)

EVENT_INTERVAL = 0.05
"""Seconds between two updates of the event stream (20 per second)."""


def error(status: int, message: str) -> web.Response:
    """A JSON error answer."""
    return web.json_response({"error": message, "status": status}, status=status)


def _dumps(value: Any) -> str:
    return json.dumps(value, default=_plain, allow_nan=False)


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def json_answer(value: Any, *, status: int = 200) -> web.Response:
    """A JSON answer (numpy values made plain)."""
    return web.json_response(value, status=status, dumps=_dumps)


def state(hub: Hub) -> dict[str, Any]:
    """The session's state as the API and the event stream give it."""
    values = hub.values()
    graph = hub.graph()
    pending = [q.to_dict() for q in hub.questions.pending()]
    teleop = hub.teleop
    camera = hub.camera
    return {
        "mode": hub.mode,
        "title": hub.title,
        "phase": values.get("phase"),
        "revision": graph["revision"] if graph["revision"] >= 0 else None,
        "status": values.get("status"),
        "feedback": values.get("feedback"),
        "running": values.get("running"),
        "step": values.get("step"),
        "ratios": values.get("ratios"),
        "visited": values.get("visited", []),
        "paths": graph["info"].get("paths", []),
        "anomaly": values.get("anomaly"),
        "question": pending[0] if pending else None,
        "questions": pending,
        "teleop": None if teleop is None else {
            "recording": teleop.recording, "commands": teleop.commands,
            "limits": teleop.limits.to_dict(),
        },
        "frame": camera.latest()[1] if camera is not None else None,
        "tree_layout": values.get("tree_layout", 0),
        "tree_revision": values.get("tree_revision"),
        "statuses": values.get("statuses", {}),
        "ticks": values.get("ticks", 0),
        "rtf": values.get("rtf"),
        "stopping": hub.stopping.is_set(),
    }


async def get_state(request: web.Request) -> web.Response:
    """``GET /api/state``: the session's state."""
    return json_answer(state(request.app[HUB]))


async def get_questions(request: web.Request) -> web.Response:
    """``GET /api/questions``: the pending questions, oldest first."""
    return json_answer([q.to_dict() for q in request.app[HUB].questions.pending()])


async def read_json(request: web.Request) -> Any:
    """The request's JSON body.

    Raises:
        web.HTTPException: a 400 answer for a body that is not JSON.
    """
    text = await request.text()
    try:
        return json.loads(text) if text.strip() else {}
    except json.JSONDecodeError as exc:
        raise web.HTTPBadRequest(
            text=_dumps({"error": f"malformed JSON: {exc}", "status": 400}),
            content_type="application/json",
        ) from None


async def post_answer(request: web.Request) -> web.Response:
    """``POST /api/questions/{id}/answer`` with ``{"choice": id}``."""
    body = await read_json(request)
    if not isinstance(body, dict) or not isinstance(body.get("choice"), str):
        return error(400, 'the body must be {"choice": "<one of the question\'s choices>"}')
    try:
        question = request.app[HUB].questions.answer(request.match_info["id"], body["choice"])
    except AnswerError as exc:
        return error(exc.status, str(exc))
    return json_answer({"question": question.id, "choice": body["choice"], "accepted": True})


async def post_demonstration_start(request: web.Request) -> web.Response:
    """``POST /api/demonstration/start``: answer the pending demonstration question
    with "record" (teleoperate)."""
    await read_json(request)
    hub = request.app[HUB]
    if hub.teleop is None:
        return error(409, "this session takes no demonstrations")
    asked = [q for q in hub.questions.pending() if q.kind == "demonstration"]
    if not asked:
        return error(409, "no demonstration is asked for now")
    try:
        hub.questions.answer(asked[0].id, "record")
    except AnswerError as exc:
        return error(exc.status, str(exc))
    return json_answer({"question": asked[0].id, "recording": True})


async def post_demonstration_stop(request: web.Request) -> web.Response:
    """``POST /api/demonstration/stop``: end the recording."""
    await read_json(request)
    hub = request.app[HUB]
    if hub.teleop is None:
        return error(409, "this session takes no demonstrations")
    try:
        hub.teleop.finish()
    except TeleopError as exc:
        return error(exc.status, str(exc))
    return json_answer({"recording": False})


async def post_teleop(request: web.Request) -> web.Response:
    """``POST /api/teleop`` with ``{"linear": [..], "angular": [..], "duration": s,
    "gripper": "toggle"}``."""
    body = await read_json(request)
    hub = request.app[HUB]
    if hub.teleop is None:
        return error(409, "this session takes no demonstrations")
    try:
        command = parse_command(body, hub.teleop.limits)
        hub.teleop.submit(command)
    except TeleopError as exc:
        return error(exc.status, str(exc))
    return json_answer({"accepted": True, "commands": hub.teleop.commands})


async def get_graph(request: web.Request) -> web.Response:
    """``GET /api/graph``: the task graph's description (paths, nodes, actions, edits)."""
    graph = request.app[HUB].graph()
    if graph["revision"] < 0:
        return error(404, "nothing taught yet")
    return json_answer(graph["info"])


async def _svg(request: web.Request, key: tuple[str, int], source: str) -> web.Response:
    cache = request.app[SVG_CACHE]
    if key not in cache:
        loop = asyncio.get_running_loop()
        try:
            cache[key] = await loop.run_in_executor(None, to_svg, source)
        except RuntimeError as exc:
            return error(503, str(exc))
        for old in [k for k in cache if k[0] == key[0] and k != key]:
            del cache[old]
    return web.Response(text=cache[key], content_type="image/svg+xml",
                        headers={"Cache-Control": "no-store", "X-Version": str(key[1])})


async def get_graph_svg(request: web.Request) -> web.Response:
    """``GET /api/graph.svg``: the task graph at its current revision."""
    graph = request.app[HUB].graph()
    if graph["revision"] < 0:
        return error(404, "nothing taught yet")
    return await _svg(request, ("graph", graph["revision"]), graph["source"])


async def get_tree_svg(request: web.Request) -> web.Response:
    """``GET /api/tree.svg``: the behaviour tree at its current layout."""
    tree = request.app[HUB].tree()
    if not tree["layout"]:
        return error(404, "no behaviour tree yet")
    return await _svg(request, ("tree", tree["layout"]), tree["source"])


async def get_frame(request: web.Request) -> web.Response:
    """``GET /api/frame.jpg``: the latest camera frame."""
    camera = request.app[HUB].camera
    if camera is None:
        return error(404, "this session has no camera")
    frame, number = camera.latest()
    if not frame:
        return error(503, "no frame yet")
    return web.Response(body=frame, content_type="image/jpeg",
                        headers={"Cache-Control": "no-store", "X-Frame": str(number)})


async def get_log(request: web.Request) -> web.Response:
    """``GET /api/log?since=K``: the log entries after entry K."""
    try:
        since = int(request.query.get("since", "0"))
    except ValueError:
        return error(400, "since must be an integer")
    return json_answer(request.app[HUB].log_since(since))


async def get_band(request: web.Request) -> web.Response:
    """``GET /api/actions/{name}/band?dimension=fz``: mean and sigma of one dimension."""
    name = request.match_info["name"]
    dimension = request.query.get("dimension", "z")
    if dimension not in DIMENSION_NAMES:
        return error(400, f"dimension must be one of {', '.join(DIMENSION_NAMES)}")
    model = request.app[HUB].model(name)
    if model is None:
        return error(404, f"no action {name!r} in the graph")
    index = DIMENSION_NAMES.index(dimension)
    mean, std = model.mean[:, index], model.std[:, index]
    return json_answer({
        "action": name, "dimension": dimension, "index": index,
        "revision": request.app[HUB].graph()["revision"],
        "mean": [_finite(v) for v in mean], "std": [_finite(v) for v in std],
    })


def _finite(value: float) -> float:
    value = float(value)
    return round(value, 6) if math.isfinite(value) else 0.0


async def events(request: web.Request) -> web.StreamResponse:
    """``GET /api/events``: Server-Sent Events, an ``update`` every 50 ms: the state,
    the log entries and the trace rows the client has not had yet."""
    hub, stopping = request.app[HUB], request.app[STOPPING]
    response = web.StreamResponse(headers={
        "Content-Type": "text/event-stream", "Cache-Control": "no-cache",
        "X-Accel-Buffering": "no",
    })
    await response.prepare(request)
    logged, trace, rows = 0, 0, 0
    try:
        await response.write(b"retry: 1000\n\n")
        while not stopping.is_set():
            log = hub.log_since(logged)
            if log:
                logged = log[-1]["index"]
            series = hub.trace_since(trace, rows)
            if series is not None:
                trace, rows = series["id"], series["start"] + len(series["rows"])
            update = {"state": state(hub), "log": log, "trace": series}
            await response.write(f"event: update\ndata: {_dumps(update)}\n\n".encode())
            try:
                await asyncio.wait_for(stopping.wait(), EVENT_INTERVAL)
            except asyncio.TimeoutError:
                pass
        await response.write(b"event: bye\ndata: {}\n\n")
    except (ConnectionResetError, asyncio.CancelledError):
        pass  # the client went away, or the server stops
    return response
