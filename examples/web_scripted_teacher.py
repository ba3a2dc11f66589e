"""A scripted teacher that teaches box sorting through the web API alone.

It talks to ``cip-bt teach --scene box-sorting --web`` over HTTP only (the standard
library's urllib; docs/web.md describes the API), and answers every question the page
would show a person, with a person's rule:

* a demonstration: let the scripted demonstrator show it;
* next: run the boxes in rounds (wide-heavy, small-light, small-heavy, wide-light) until
  a round passes without a question, then quit (the server saves the graph);
* at an anomaly: a gripper anomaly means the fingers closed further than ever before,
  another box that needs another motion: extend; anything else (a heavier box, a pose
  a little off) the motion is right for: let the robot finish (refine_auto);
* a merge offer: no (every demonstration finishes the task).

Run it against a server you started::

    cip-bt teach --scene box-sorting --web &            # prints http://127.0.0.1:8765/
    python examples/web_scripted_teacher.py --url http://127.0.0.1:8765/

or let it start one (``--speed 0`` runs the simulation as fast as it can)::

    python examples/web_scripted_teacher.py --speed 0 --out out/web-box-sorting
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

ROUND = ("wide-heavy", "small-light", "small-heavy", "wide-light")
MAX_ROUNDS = 5


class Api:
    """The JSON API of a cip-bt web session at ``base`` (with its token, if any)."""

    def __init__(self, url: str) -> None:
        base, _, query = url.partition("?")
        self.base = base.rstrip("/")
        self.query = f"?{query}" if query else ""
        self.logged = 0

    def call(self, method: str, path: str, body: Any = None) -> Any:
        data = None if body is None else json.dumps(body).encode()
        request = urllib.request.Request(
            f"{self.base}{path}{self.query}", data=data, method=method,
            headers={"Content-Type": "application/json"} if data is not None else {},
        )
        with urllib.request.urlopen(request, timeout=30) as response:
            return json.loads(response.read())

    def question(self) -> dict[str, Any]:
        """Wait for the next pending question, printing the log as it grows."""
        while True:
            self.print_log()
            pending = self.call("GET", "/api/questions")
            if pending:
                return pending[0]
            time.sleep(0.2)

    def print_log(self) -> list[dict[str, Any]]:
        entries = self.call("GET", f"/api/log?since={self.logged}")
        for entry in entries:
            print(entry["text"], flush=True)
        if entries:
            self.logged = entries[-1]["index"]
        return entries

    def answer(self, question: dict[str, Any], choice: str) -> None:
        self.call("POST", f"/api/questions/{question['id']}/answer", {"choice": choice})


def decide(question: dict[str, Any], plan: list[str]) -> str:
    """The answer to ``question``; ``plan`` holds the runs still to come."""
    kind = question["kind"]
    if kind == "demonstration":
        return "script"
    if kind == "merge":
        return "no"
    if kind == "anomaly":
        return "extend" if question["context"]["anomaly"]["modality"] == "gripper" else (
            "refine_auto")
    return f"run:{plan.pop(0)}" if plan else "quit"


def teach(api: Api) -> bool:
    """Answer questions until a round of boxes passes without one; True if one did."""
    plan: list[str] = []
    rounds, clean = 0, False
    anomalies_before = 0
    anomalies = 0
    while True:
        question = api.question()
        if question["kind"] == "anomaly":
            anomalies += 1
        if question["kind"] == "next" and not plan:
            clean = rounds > 0 and anomalies == anomalies_before
            if clean or rounds >= MAX_ROUNDS:
                api.answer(question, "quit")  # the server saves and stops
                return clean
            rounds += 1
            anomalies_before = anomalies
            plan = list(ROUND)
            print(f"== round {rounds}: {', '.join(ROUND)}", flush=True)
        choice = decide(question, plan)
        print(f"   [{question['kind']}] {question['text']} -> {choice}", flush=True)
        api.answer(question, choice)


def start_server(args: argparse.Namespace) -> tuple[subprocess.Popen, str]:
    """``cip-bt teach --web`` for box sorting on a free port; returns it and its URL."""
    root = Path(__file__).resolve().parents[1]
    command = [sys.executable, "-m", "cip_bt.cli", "teach", "--scene", "box-sorting",
               "--seed", str(args.seed), "--out", args.out, "--web", "--web-port", "0",
               "--web-speed", str(args.speed)]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root), *filter(None, [os.environ.get("PYTHONPATH")])])}
    process = subprocess.Popen(command, cwd=root, env=env, stdout=subprocess.PIPE, text=True)
    assert process.stdout is not None
    for line in process.stdout:
        if "serving on " in line:
            # its transcript repeats the log printed here; drained so it never blocks
            threading.Thread(target=_keep_summary, args=(process,), daemon=True).start()
            return process, line.split("serving on ", 1)[1].strip()
    raise RuntimeError(f"the server ended first (exit status {process.wait()})")


SUMMARY: list[str] = []


def _keep_summary(process: subprocess.Popen) -> None:
    """Keep what the server prints from the saved graph's summary on."""
    assert process.stdout is not None
    for line in process.stdout:
        if line.startswith("box-sorting (revision") or SUMMARY:
            SUMMARY.append(line)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Teach box sorting through the web API.")
    parser.add_argument("--url", help="a running cip-bt teach --web (else one is started)")
    parser.add_argument("--speed", type=float, default=1.0,
                        help="simulated seconds per second of the server started (0: fast)")
    parser.add_argument("--seed", type=int, default=0, help="the session's seed")
    parser.add_argument("--out", default="out/web-box-sorting", help="where it saves")
    args = parser.parse_args(argv)
    process, url = (None, args.url) if args.url else start_server(args)
    print(f"teaching through {url}", flush=True)
    try:
        clean = teach(Api(url))
    except (urllib.error.URLError, ConnectionError) as exc:
        print(f"the server went away: {exc}", file=sys.stderr)
        return 2
    finally:
        if process is not None:
            process.wait(300)
            time.sleep(0.2)  # the last lines through the pipe
            print("".join(SUMMARY), end="", flush=True)
    print("== a round of every box passed without a question" if clean
          else "== no round passed without a question", flush=True)
    return 0 if clean and (process is None or process.returncode == 0) else 1


if __name__ == "__main__":
    sys.exit(main())
