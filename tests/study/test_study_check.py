"""cip-bt study --check: the seeded sample, the comparison, its tolerance, its exit code."""

from __future__ import annotations

import copy
import json

import pytest

from cip_bt.cli import main
from cip_bt.study.agreement import TOLERANCE, compare, encodings
from cip_bt.study.check import draw


def _program(user: int, method: str, *, pose: float = 2.48, entry: int = 348) -> dict:
    transitions = [{"to_solution": 1, "to_step": entry}] if method == "SBP" else []
    return {
        "user": user,
        "task": "contact-sorting",
        "method": method,
        "success": True,
        "executions": [{"success": True, "transitions": transitions}],
        "thresholds": [{"action": "s1", "raw": {"pose": pose}, "used": {"pose": 4.93}}],
        "decision_states": [{"id": "ds1", "split_step": 200}] if method != "SBP" else [],
        "details": {"presses": [{"tick": 380}]} if method == "UIP" else {},
    }


def _data(users: int = 5) -> dict:
    methods = ["CIP", "SBP", "UIP"]
    programs = [_program(u, m) for m in methods for u in range(users)]
    return {"config": {"seed": 0, "methods": methods}, "programs": programs}


def test_the_sample_is_drawn_per_method_by_the_studys_seed():
    data = _data()
    drawn = draw(data, per_method=2)
    assert [p["method"] for p in drawn] == ["CIP", "CIP", "SBP", "SBP", "UIP", "UIP"]
    assert draw(data, per_method=2) == drawn
    other = copy.deepcopy(data)
    other["config"]["seed"] = 1
    assert [p["user"] for p in draw(other, per_method=2)] != [p["user"] for p in drawn]
    assert len(draw(data, per_method=9)) == 15  # at most every program


def test_integers_agree_exactly_and_thresholds_within_the_tolerance():
    shipped = encodings(_program(0, "SBP"))
    assert compare(shipped, encodings(_program(0, "SBP", pose=2.48 * (1 + TOLERANCE / 10)))) == []
    moved = compare(shipped, encodings(_program(0, "SBP", pose=2.20)))
    assert moved == ["threshold s1 pose raw: 2.48 shipped, 2.2 here"]
    entered = compare(shipped, encodings(_program(0, "SBP", entry=344)))
    assert entered == ["entry steps: [[[1, 348]]] shipped, [[[1, 344]]] here"]
    failed = _program(0, "SBP")
    failed["success"] = False
    assert compare(shipped, encodings(failed))[0].startswith("outcome: [True, True] shipped")


@pytest.mark.parametrize("agrees, code", [(True, 0), (False, 1)])
def test_the_exit_code_says_whether_every_program_agrees(
    monkeypatch, tmp_path, capsys, agrees, code
):
    import cip_bt.study.check

    row = {
        "user": 3,
        "task": "reorientation",
        "method": "SBP",
        "agrees": agrees,
        "compared": {"outcomes": 11, "thresholds": 12},
        "differences": [] if agrees else ["entry steps: [[[1, 348]]] shipped, [[[1, 344]]] here"],
        "environment": [],
        "kernels": {},
    }

    def run_check(folder, *, per_method, backend, progress):
        assert per_method == 1
        return {"tolerance": TOLERANCE, "per_method": per_method, "programs": [row]}

    monkeypatch.setattr(cip_bt.study.check, "run_check", run_check)
    (tmp_path / "results.json").write_text("{}")
    out = tmp_path / "check"
    argv = ["study", "--check", str(tmp_path), "--sample", "1", "--out", str(out)]
    assert main(argv) == code
    text = capsys.readouterr().out
    verdict = "agrees" if agrees else "DIFFERS"
    assert f"user  3 reorientation    SBP: {verdict} (11 outcomes, 12 thresholds)" in text
    assert f"{int(agrees)} of 1 programs agree" in text
    assert json.loads((out / "check.json").read_text())["programs"] == [row]
    assert main(["study", "--check", str(tmp_path / "nothing")]) == 2
