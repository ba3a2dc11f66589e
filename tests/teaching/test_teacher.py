"""The terminal dialog, driven through scripted standard input (no simulation)."""

from __future__ import annotations

import io

import pytest

from cip_bt.teaching import Choice, TerminalTeacher


def dialog(answers: str) -> tuple[TerminalTeacher, io.StringIO]:
    out = io.StringIO()
    return TerminalTeacher(input=io.StringIO(answers), output=out), out


@pytest.mark.parametrize(
    ("answers", "choice"),
    [
        ("e\n", Choice.EXTEND),
        ("refine\nu\n", Choice.REFINE_USER),
        ("A\n", Choice.REFINE_AUTO),
        ("maybe\nq\n", Choice.ABORT),
    ],
)
def test_choose_shows_the_anomaly_and_reads_the_answer(
    extended_graph, small_anomaly, answers, choice
):
    teacher, out = dialog(answers)
    assert teacher.choose(small_anomaly, world=None, graph=extended_graph) == choice
    text = out.getvalue()
    assert f"anomaly in action s1 at step {small_anomaly.t_anomaly}" in text
    assert "caused by the gripper" in text
    assert "D/epsilon gripper" in text and "<- over" in text
    assert "start -> s1A -> s2 -> end" in text  # the graph so far
    assert text.count(TerminalTeacher.PROMPT) == answers.count("\n")


def test_unrecognised_answer_is_asked_again(extended_graph, small_anomaly):
    teacher, out = dialog("x\ne\n")
    teacher.choose(small_anomaly, world=None, graph=extended_graph)
    assert "please answer e, u, a or q (got 'x')" in out.getvalue()


def test_ended_input_is_an_error(extended_graph, small_anomaly):
    teacher, _ = dialog("")
    with pytest.raises(EOFError, match="input ended"):
        teacher.choose(small_anomaly, world=None, graph=extended_graph)


@pytest.mark.parametrize("closed", ["none", "closed"])
def test_closed_input_is_an_ended_input(extended_graph, small_anomaly, monkeypatch, closed):
    # a program started with its standard input closed has sys.stdin None
    stream = io.StringIO("e\n")
    stream.close()
    monkeypatch.setattr("sys.stdin", None if closed == "none" else stream)
    teacher = TerminalTeacher(output=io.StringIO())
    with pytest.raises(EOFError, match="input is closed"):
        teacher.choose(small_anomaly, world=None, graph=extended_graph)
