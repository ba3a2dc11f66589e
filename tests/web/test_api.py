"""The JSON API against a server on an ephemeral port: answers, refusals, the stream.

The hub is filled by hand (the synthetic grasp task, a question asked in a thread), so
these tests need no simulation.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import threading

import aiohttp
import pytest
from web_client import post, request, serving

from cip_bt.render import have_dot
from cip_bt.task_tree import TaskTree
from cip_bt.testing import grasp_robot
from cip_bt.web.questions import Option, Stopped
from cip_bt.web.svg import graph_source, tree_source
from cip_bt.web.watch import graph_info

ANSWERS = [Option("extend", "extend"), Option("refine_auto", "refine (robot)")]


@pytest.fixture
def taught_hub(hub, taught):
    graph = taught.graph
    models = {name: a.model for name, a in graph.actions.items()}
    hub.set_graph(graph.revision, graph_source(graph), graph_info(graph), models)
    with TaskTree(graph, grasp_robot(graph.action("s1A").model, "wide")) as tree:
        hub.set_tree(tree_source(tree))
    return hub


@pytest.fixture
def asked(hub):
    """A question pending in the hub's box until the test answers it."""
    results: list = []

    def ask() -> None:
        with contextlib.suppress(Stopped):
            results.append(hub.questions.ask("anomaly", "new action?", ANSWERS))

    thread = threading.Thread(target=ask)
    thread.start()
    while not hub.questions.pending():
        threading.Event().wait(0.005)
    yield hub.questions.pending()[0], results
    hub.questions.stop()
    thread.join(5)


def test_the_state_names_the_pending_question_and_its_choices(hub, asked):
    question, _ = asked
    with serving(hub) as base:
        state = request("GET", f"{base}/api/state").json
        listed = request("GET", f"{base}/api/questions").json
    assert state["question"]["id"] == question.id
    assert [c["id"] for c in state["question"]["choices"]] == ["extend", "refine_auto"]
    assert [q["id"] for q in listed] == [question.id]
    assert state["mode"] == "teach" and state["revision"] is None


def test_an_answer_by_the_questions_id_reaches_the_asking_thread(hub, asked):
    question, results = asked
    with serving(hub) as base:
        answer = post(f"{base}/api/questions/{question.id}/answer", {"choice": "extend"})
        for _ in range(500):
            if results:
                break
            threading.Event().wait(0.01)
        again = post(f"{base}/api/questions/{question.id}/answer", {"choice": "extend"})
    assert answer.status == 200 and answer.json["accepted"] is True
    assert results == ["extend"]
    assert again.status == 409 and "no question is pending" in again.json["error"]


@pytest.mark.parametrize(
    ("path", "raw", "status", "words"),
    [
        ("answer", "{bad json", 400, "malformed JSON"),
        ("answer", '{"choice": "fly"}', 422, "not an answer"),
        ("answer", '{"choose": "extend"}', 400, "choice"),
        ("other", '{"choice": "extend"}', 404, "no pending question"),
        ("/api/teleop", '{"linear": [0, 0, 0.1]}', 409, "no demonstration is being recorded"),
        ("/api/teleop", '{"linear": [0, 0]}', 400, "3 finite numbers"),
        ("/api/teleop", '{"linear": [0, 0, 5.0]}', 422, "over the limit"),
        ("/api/demonstration/stop", "{}", 409, "no demonstration"),
        ("/api/demonstration/start", "{}", 409, "no demonstration is asked"),
    ],
)
def test_bad_input_gets_a_4xx_json_message_and_changes_nothing(
    hub, asked, path, raw, status, words
):
    question, results = asked
    target = {"answer": f"/api/questions/{question.id}/answer",
              "other": "/api/questions/q999999/answer"}.get(path, path)
    with serving(hub) as base:
        before = request("GET", f"{base}/api/state").json
        answer = post(f"{base}{target}", raw=raw)
        after = request("GET", f"{base}/api/state").json
    assert answer.status == status, answer.json
    assert words in answer.json["error"] and answer.json["status"] == status
    assert after["questions"] == before["questions"] and after["teleop"] == before["teleop"]
    assert results == []


def test_a_post_that_is_not_json_is_refused(hub, asked):
    question, results = asked
    with serving(hub) as base:
        answer = request("POST", f"{base}/api/questions/{question.id}/answer",
                         raw="choice=extend",
                         headers={"Content-Type": "application/x-www-form-urlencoded"})
    assert answer.status == 415 and results == []


def test_requests_addressed_to_another_host_are_refused(hub):
    with serving(hub) as base:
        answer = request("GET", f"{base}/api/state", headers={"Host": "rebound.example"})
        page = request("GET", f"{base}/", headers={"Host": "localhost"})
    assert answer.status == 403 and "loopback" in answer.json["error"]
    assert page.status == 200


def test_a_token_is_required_when_one_is_set(hub):
    with serving(hub, token="s3cret") as base:
        missing = request("GET", f"{base}/api/state")
        wrong = request("GET", f"{base}/api/state?token=guess")
        right = request("GET", f"{base}/api/state?token=s3cret")
        header = request("GET", f"{base}/api/state", headers={"X-Token": "s3cret"})
    assert missing.status == 403 and wrong.status == 403
    assert right.status == 200 and header.status == 200


def test_binding_off_loopback_generates_a_token_shown_in_the_url():
    from cip_bt.web.hub import Hub
    from cip_bt.web.server import WebServer, is_loopback

    server = WebServer(Hub(mode="monitor", title="t"), host="0.0.0.0")
    assert server.token and len(server.token) >= 16
    assert WebServer(Hub(mode="monitor", title="t")).token is None
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("example.org")


@pytest.mark.skipif(not have_dot(), reason="needs graphviz's dot")
def test_the_graph_and_tree_come_as_svg_with_ids_the_page_marks(taught_hub):
    with serving(taught_hub) as base:
        graph = request("GET", f"{base}/api/graph.svg")
        tree = request("GET", f"{base}/api/tree.svg")
        info = request("GET", f"{base}/api/graph").json
    assert graph.status == 200 and graph.headers["Content-Type"].startswith("image/svg+xml")
    text = graph.body.decode()
    for name in ("s1A", "s1B", "s2"):
        assert f'id="action&#45;{name}"' in text
    assert 'id="node&#45;ds1"' in text
    assert tree.body.decode().count('class="node bt I"') > 5
    assert info["paths"] == [["s1A", "s1B"], ["s1A", "s2"]]
    assert [e["kind"] for e in info["edits"]] == ["create", "extend"]


def test_a_band_is_one_dimension_of_a_model_and_unknowns_are_refused(taught_hub, taught):
    with serving(taught_hub) as base:
        band = request("GET", f"{base}/api/actions/s2/band?dimension=g").json
        unknown = request("GET", f"{base}/api/actions/s9/band?dimension=g")
        wrong = request("GET", f"{base}/api/actions/s2/band?dimension=w")
    model = taught.graph.action("s2").model
    assert len(band["mean"]) == model.n_steps and band["index"] == 13
    assert band["mean"][5] == pytest.approx(model.mean[5, 13], abs=1e-6)
    assert unknown.status == 404 and wrong.status == 400


def test_nothing_taught_and_no_camera_are_said_as_such(hub):
    with serving(hub) as base:
        graph = request("GET", f"{base}/api/graph.svg")
        frame = request("GET", f"{base}/api/frame.jpg")
        log = request("GET", f"{base}/api/log?since=x")
    assert graph.status == 404 and frame.status == 404 and log.status == 400


def test_the_event_stream_sends_updates_and_ends_when_the_server_stops(hub):
    hub.log({"kind": "info", "text": "hello"})
    hub.start_trace("s1", 1)
    hub.add_row([0.0, 0.1, 0.2, 0.3, *range(15)])

    async def listen(base: str, server_stopped: threading.Event) -> list[str]:
        lines: list[str] = []
        async with aiohttp.ClientSession() as session:
            async with session.get(f"{base}/api/events") as response:
                async for raw in response.content:
                    line = raw.decode().strip()
                    lines.append(line)
                    if sum(1 for x in lines if x == "event: update") == 3:
                        server_stopped.set()
                    if line == "event: bye":
                        break
        return lines

    from cip_bt.web.server import WebServer

    server = WebServer(hub, port=0)
    server.start()
    stop_now = threading.Event()
    stopper = threading.Thread(target=lambda: (stop_now.wait(30), server.stop()))
    stopper.start()
    lines = asyncio.run(listen(f"http://127.0.0.1:{server.port}", stop_now))
    stopper.join(30)
    updates = [json.loads(x[6:]) for x in lines if x.startswith("data: {\"state\"")]
    assert len(updates) >= 3 and lines[-1] == "event: bye"
    assert [e["text"] for e in updates[0]["log"]] == ["hello"] and updates[1]["log"] == []
    assert updates[0]["trace"]["rows"][0][:4] == [0.0, 0.1, 0.2, 0.3]
    assert updates[1]["trace"]["rows"] == [] and updates[1]["trace"]["start"] == 1
