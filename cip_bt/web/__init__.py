"""Teach, watch and answer in the browser: a local web app (the ``web`` extra: aiohttp).

``cip-bt teach --web`` and ``cip-bt run --web`` serve the teaching dialog and the live
view of a simulated session to a page at ``http://127.0.0.1:8765/``; :func:`serve` does
the same for a task tree your own application ticks. The page shows a camera view of
the simulation, the task graph and the behaviour tree live, the running action's
D/epsilon and learned band, the robot's questions with their answers as buttons, the
event log and the graph's edits; demonstrations are teleoperated from the keyboard.
Everything the page does goes through a JSON API that scripts can use as well
(docs/web.md).

The package: :mod:`~cip_bt.web.questions` (the questions and answers),
:mod:`~cip_bt.web.teacher` (the teacher that asks them), :mod:`~cip_bt.web.teleop`
(teleoperation and its recording), :mod:`~cip_bt.web.frames` (camera frames from a
mirror process), :mod:`~cip_bt.web.watched` (a paced, observed, stoppable world),
:mod:`~cip_bt.web.watch` and :mod:`~cip_bt.web.hub` (what the page shows),
:mod:`~cip_bt.web.svg` (the pictures), :mod:`~cip_bt.web.api` and
:mod:`~cip_bt.web.server` (the API and the server), :mod:`~cip_bt.web.bridge` and
:mod:`~cip_bt.web.dialog` (a simulated session served), :mod:`~cip_bt.web.monitor`
(:func:`serve`); ``assets/`` holds the page.
"""

from __future__ import annotations

from cip_bt.web.bridge import WebBridge, WebOptions
from cip_bt.web.dialog import run_in_browser, teach_in_browser
from cip_bt.web.monitor import TaskMonitor, serve
from cip_bt.web.questions import AnswerError, Option, Question, QuestionBox, Stopped
from cip_bt.web.server import WebServer
from cip_bt.web.teacher import WebTeacher
from cip_bt.web.teleop import TeleopCommand, TeleopError, TeleopLimits

__all__ = [
    "AnswerError",
    "Option",
    "Question",
    "QuestionBox",
    "Stopped",
    "TaskMonitor",
    "TeleopCommand",
    "TeleopError",
    "TeleopLimits",
    "WebBridge",
    "WebOptions",
    "WebServer",
    "WebTeacher",
    "run_in_browser",
    "serve",
    "teach_in_browser",
]
