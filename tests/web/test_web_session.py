"""A whole session through the API: the scripted teacher of the examples, a client that
goes away mid-question, and SIGTERM saving what was taught."""

from __future__ import annotations

import runpy
import signal
import sys
from pathlib import Path

import pytest
from web_client import post, request

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import web_page  # noqa: E402

pytestmark = pytest.mark.slow


def test_the_scripted_teacher_teaches_box_sorting_through_the_api_alone(tmp_path, capsys):
    example = runpy.run_path(str(ROOT / "examples" / "web_scripted_teacher.py"),
                             run_name="example")
    code = example["main"](["--speed", "0", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "a round of every box passed without a question" in out
    assert "extended at s1" in out and "ds1: decides on gripper" in out
    from cip_bt.graph import TaskGraph

    graph = TaskGraph.load(tmp_path / "out" / "graph")
    assert [n.modality for n in graph.decisions] == ["gripper"]
    assert sorted(p[-1] for p in graph.paths()) == ["s1B", "s2"]


def _wait_question(base: str, kind: str) -> dict:
    return web_page.wait_for(
        lambda: next((q for q in request("GET", f"{base}/api/questions").json
                      if q["kind"] == kind), None), what=f"a {kind} question")


@pytest.mark.parametrize(("stop", "said"), [(signal.SIGTERM, "terminated"),
                                           (signal.SIGINT, "interrupted")])
def test_a_client_that_leaves_mid_question_finds_it_pending_and_a_signal_saves(
    tmp_path, stop, said
):
    process, url = web_page.start_teaching(tmp_path / "out")
    base = url.rstrip("/")
    try:
        first = _wait_question(base, "demonstration")
        assert post(f"{base}/api/questions/{first['id']}/answer",
                    {"choice": "script"}).status == 200
        after = _wait_question(base, "next")
        assert post(f"{base}/api/questions/{after['id']}/answer",
                    {"choice": "run:wide-heavy"}).status == 200
        asked = _wait_question(base, "anomaly")
        held = request("GET", f"{base}/api/state").json
        # nobody answers; later a client comes back and finds the same question
        web_page.wait_for(lambda: request("GET", f"{base}/api/state").json["ticks"]
                          == held["ticks"], what="no ticks while asking")
        again = request("GET", f"{base}/api/state").json
        assert again["question"]["id"] == asked["id"] and again["status"] == "FAILURE"
        assert again["ticks"] == held["ticks"] and again["running"] is None
        process.send_signal(stop)
        assert process.wait(120) == 2
    finally:
        if process.poll() is None:
            process.kill()
    transcript = "\n".join(process.lines)
    assert f"{said}; saving what was taught" in transcript
    assert (tmp_path / "out" / "graph" / "graph.yaml").is_file()


def test_run_in_the_browser_runs_the_conditions_asked_and_exits_with_the_last_ones_status(
    tmp_path,
):
    import os
    import subprocess

    command = [sys.executable, "-m", "cip_bt.cli", "run", "box-sorting", "--scene",
               "box-sorting", "--condition", "small-heavy", "--web", "--web-port", "0",
               "--web-speed", "0"]
    process = subprocess.Popen(command, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = next(x for x in process.stdout if "serving on " in x)
        base = line.split("serving on ", 1)[1].strip().rstrip("/")
        first = _wait_question(base, "next")
        assert [c["id"] for c in first["choices"]][:2] == ["run:small-heavy", "run:wide-light"]
        assert "save" not in [c["id"] for c in first["choices"]]
        assert post(f"{base}/api/questions/{first['id']}/answer",
                    {"choice": "run:small-heavy"}).status == 200
        after = web_page.wait_for(
            lambda: next((q for q in request("GET", f"{base}/api/questions").json
                          if q["id"] != first["id"]), None), what="the next question")
        state = request("GET", f"{base}/api/state").json
        log = request("GET", f"{base}/api/log").json
        assert state["visited"] == ["s1A", "s2"] and state["status"] == "SUCCESS"
        assert any("small-heavy: task success" in e["text"] for e in log)
        assert post(f"{base}/api/questions/{after['id']}/answer",
                    {"choice": "quit"}).status == 200
        assert process.wait(120) == 0
    finally:
        if process.poll() is None:
            process.kill()
