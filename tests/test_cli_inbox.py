"""cip-bt policy and cip-bt inbox on a saved folder: showing, setting, refusing with one
line naming what is wrong, and leaving the folder as it was when refusing."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent / "inbox"))
from helpers import ask, pushed  # noqa: E402

from cip_bt.cli import EXIT_ERROR, EXIT_OK, main  # noqa: E402
from cip_bt.graph import TaskGraph  # noqa: E402
from cip_bt.inbox import Inbox, load_inbox, save_inbox  # noqa: E402
from cip_bt.policies import POLICIES_FILE, read_policies  # noqa: E402
from cip_bt.testing import grasp_robot  # noqa: E402


@pytest.fixture()
def folder(tmp_path, s1_model):
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    inbox = Inbox("grasp")
    ask(inbox, graph, pushed(s1_model), part=1)
    ask(inbox, graph, pushed(s1_model, -30.5, start=52), part=2)
    ask(inbox, graph, grasp_robot(s1_model, "small"), part=3)
    graph.save(tmp_path / "grasp")
    save_inbox(inbox, tmp_path / "grasp")
    return tmp_path / "grasp"


def test_policy_shows_hold_then_sets_and_saves(folder, capsys):
    assert main(["policy", str(folder)]) == EXIT_OK
    assert "default hold" in capsys.readouterr().out
    assert not (folder / POLICIES_FILE).exists()
    assert main(["policy", str(folder), "--default", "reject", "--scene", "conveyor",
                 "--action", "s1=retreat", "--pose", "bin=0.2,0.1,0.2,0,1,0,0",
                 "--reject-to", "bin", "--speed", "0.2"]) == EXIT_OK
    out = capsys.readouterr().out
    assert f"wrote {folder / POLICIES_FILE}" in out and "  s1         retreat" in out
    saved = read_policies(folder)
    assert saved.default == "reject" and saved.reject_to == "bin"
    assert set(saved.poses) == {"bin", "reject", "safe"} and saved.limits.speed == 0.2


@pytest.mark.parametrize(
    "args, message",
    [
        (["--action", "s9=hold"], "actions.s9: 'grasp' (revision 1) has no action 's9'"),
        (["--default", "reject"], "reject_to: no pose 'reject'"),
        (["--pose", "bin=1,2"], "3 numbers (a position) or 7"),
        (["--pose", "bin"], "expected NAME=X,Y,Z"),
        (["--scene", "nowhere"], "unknown scene 'nowhere'"),
    ],
)
def test_policy_refuses_with_one_line_and_writes_nothing(folder, capsys, args, message):
    assert main(["policy", str(folder), *args]) == EXIT_ERROR
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1
    assert not (folder / POLICIES_FILE).exists()


def test_inbox_list_groups_the_open_questions(folder, capsys):
    assert main(["inbox", "list", str(folder)]) == EXIT_OK
    out = capsys.readouterr().out
    assert "grasp (revision 1): 3 questions, 3 open, 0 answered, 0 dismissed" in out
    assert "situation q1 q2: wrench anomaly in s1 at step 79" in out
    assert "situation q3: gripper anomaly in s1" in out
    assert main(["inbox", "show", str(folder), "q3"]) == EXIT_OK
    out = capsys.readouterr().out
    assert "stands at revision 1: gripper anomaly in s1" in out and "refine_user" in out


def test_inbox_dismiss_saves_and_a_closed_question_is_refused(folder, capsys):
    assert main(["inbox", "dismiss", str(folder), "q2", "--reason", "a test"]) == EXIT_OK
    assert load_inbox(folder, graph="grasp").get("q2").answer == {"reason": "a test"}
    assert main(["inbox", "dismiss", str(folder), "q2"]) == EXIT_ERROR
    assert "q2 is dismissed already (reason a test)" in capsys.readouterr().err


def test_inbox_answer_without_a_snapshot_is_refused_and_nothing_changes(folder, capsys):
    inbox = load_inbox(folder, graph="grasp")
    inbox.replace(dataclasses.replace(inbox.get("q1"), snapshot=None))
    save_inbox(inbox, folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    answer = ["inbox", "answer", str(folder), "q1", "refine_auto", "--scene", "box-sorting"]
    assert main(answer) == EXIT_ERROR
    assert "q1 has no snapshot of the world to restore" in capsys.readouterr().err
    answer[3] = "q2"  # its snapshot is not of a simulated world
    assert main(answer) == EXIT_ERROR
    assert "q2: snapshot version None; this cip_bt restores 1" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before


def test_inbox_commands_refuse_what_is_not_there(folder, tmp_path, capsys):
    assert main(["inbox", "show", str(folder), "q9"]) == EXIT_ERROR
    assert "no question 'q9' in the inbox of 'grasp'; open: q1, q2, q3" in (
        capsys.readouterr().err)
    assert main(["inbox", "list", str(tmp_path / "none")]) == EXIT_ERROR
    assert "no such graph folder" in capsys.readouterr().err
    assert main(["inbox", "answer", str(folder), "q1", "extend"]) == EXIT_ERROR
    assert "--scene is needed: graph 'grasp' is not named after a scene" in (
        capsys.readouterr().err)


def test_inbox_answer_needs_an_id_and_a_choice_unless_the_page_answers(folder, capsys):
    assert main(["inbox", "answer", str(folder)]) == EXIT_ERROR
    assert "give the question's ID and the CHOICE (or --web" in capsys.readouterr().err
    assert main(["inbox", "answer", str(folder), "q1", "--web"]) == EXIT_ERROR
    assert "with --web the page says which question to answer" in capsys.readouterr().err
    assert load_inbox(folder, graph="grasp").get("q1").is_open


def test_what_the_inbox_file_says_is_printed_with_its_control_characters_escaped(
        tmp_path, s1_model, capsys):
    graph = TaskGraph.from_action(s1_model, task_name="grasp")
    inbox = Inbox("grasp")
    ask(inbox, graph, pushed(s1_model), condition="wide\x1b[2J\rq9 [answered]")
    graph.save(tmp_path)
    save_inbox(inbox, tmp_path)
    assert main(["inbox", "show", str(tmp_path), "q1"]) == EXIT_OK
    shown = capsys.readouterr().out
    assert "\x1b" not in shown and "\r" not in shown
    assert "condition wide\\x1b[2J\\rq9 [answered])" in shown
