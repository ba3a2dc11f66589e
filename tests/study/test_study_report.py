"""The study's report, from a result or from its results.json, on hand-made programs."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from cip_bt.study import (
    SWEEPS,
    ProgramResult,
    StudyConfig,
    StudyResult,
    folder_report,
    report,
)
from cip_bt.study.report_extras import VARIANTS, sweep_table
from cip_bt.teaching.sbp import Switch, Transition

DOCS = Path(__file__).resolve().parents[2] / "docs" / "study"
DISTANCES = {"pose": 50.0, "wrench": 20.0, "gripper": 3.0}


def _switch() -> dict:
    transition = Transition(0, 408, "wrench", 1, 96, 60.0, (0.42, 0.2, 0.03), DISTANCES)
    return Switch(
        transition=transition,
        entry_phase="before grasp",
        turn_done_deg=0.4,
        turn_total_deg=1.4,
        entry_distance_m=0.429,
        entry_mahalanobis=60.0,
        nearest_holding_m=0.139,
        nearest_holding_mahalanobis=137.5,
        nearest_holding_distances={"pose": 130.0, "wrench": 40.0, "gripper": 1.1},
    ).to_dict()


def _state(x: float) -> dict:
    return {"id": "ds1", "modality": "wrench", "split_step": 200, "position": [x, 0.1, 0.2]}


def _run(success: bool, **more) -> dict:
    return {"condition": "occupied", "success": success, "anomaly": None, "path": [], **more}


def _press(tick: int, t_sense: int, cue: str = "lower", belief: str = "place") -> dict:
    return {
        "condition": "occupied",
        "belief": belief,
        "cue": cue,
        "reaction_s": 0.4,
        "pressed": True,
        "tick": tick,
        "press_tick": tick,
        "t_sense_tick": t_sense,
        "offset_s": (tick - t_sense) / 50,
        "early": tick < t_sense,
        "cue_ticks": {"close": 100, cue: tick - 20},
    }


def _thresholds(raw_pose: float) -> list[dict]:
    raw = {"pose": raw_pose, "wrench": 6.0, "gripper": 2.0}
    used = {"pose": max(raw_pose, 4.93), "wrench": 6.0, "gripper": 3.72}
    return [{"action": "s1", "raw": raw, "used": used}]


@pytest.fixture()
def result() -> StudyResult:
    """Two users on contact-sorting: SBP and UIP each fail once, CIP never."""
    task = "contact-sorting"
    clean = {"rounds": [], "executions": 6, "stopped": "clean"}
    programs = [
        ProgramResult(
            0,
            task,
            "CIP",
            True,
            [_run(True)],
            2,
            1,
            6,
            [_state(0.50)],
            rounds=clean,
            thresholds=_thresholds(3.0),
        ),
        ProgramResult(
            1,
            task,
            "CIP",
            True,
            [_run(True)],
            2,
            1,
            6,
            [_state(0.52)],
            rounds=clean,
            thresholds=_thresholds(6.0),
        ),
        ProgramResult(
            0, task, "SBP", True, [_run(True, transitions=[], reason="")], 2, rounds=clean
        ),
        ProgramResult(
            1,
            task,
            "SBP",
            False,
            [_run(False, transitions=[_switch()], reason="gripper anomaly")],
            4,
            rounds={"rounds": [], "executions": 3, "stopped": "demonstrations"},
        ),
        ProgramResult(
            0,
            task,
            "UIP",
            False,
            [_run(False, path=["s1B"])],
            2,
            1,
            4,
            [_state(0.60)],
            {"presses": [_press(380, 428)]},
            rounds=clean,
        ),
        ProgramResult(
            1,
            task,
            "UIP",
            True,
            [_run(True)],
            2,
            1,
            4,
            [_state(0.51)],
            {"presses": [_press(440, 425, cue="set-down", belief="lift")]},
            rounds=clean,
        ),
    ]
    config = StudyConfig(users=2, executions=1, tasks=(task,))
    return StudyResult(config=config, programs=programs, seconds=90.0)


def test_the_report_tells_rates_with_intervals_tests_and_the_paper(result):
    lines = report(result).splitlines()
    assert (
        "| contact-sorting | 100 % (2/2; 34-100) | 50 % (1/2; 9-91) | 50 % (1/2; 9-91) |" in lines
    )
    row = next(x for x in lines if x.startswith("| contact-sorting | SBP vs UIP |"))
    assert row == "| contact-sorting | SBP vs UIP | p < .001 (SBP better) | 1 / 1, 1.000 |"
    assert any("we read the marks as swapped" in x for x in lines)
    at = lines.index("- **contact-sorting, SBP vs UIP**: the paper: SBP better (p < .001).")
    point = lines[at + 1]
    assert point.startswith("  - equal (2 users): no significant difference")
    assert "a departure" in point and "UIP failed 1 of 2" in point
    assert "1 first presses came before t_sense" in point
    assert "(1 / 1, Holm p 1.000; 50 % vs 50 %)" in point
    implied = next(x for x in lines if x.startswith("What the paper's significant differences"))
    assert "p < .05 needs at least 6 of its 21 participants" in implied
    assert "p < .001 needs at least 11 of its 21 participants" in implied
    assert "rates at least 52 points apart" in implied


def test_the_report_tells_presses_switches_thresholds_and_failures(result):
    lines = report(result).splitlines()
    assert "| place | 1 | 0 | 0 | 1 | -0.96 | 0 |" in lines
    assert "| lift | 1 | 0 | 0 | 0 | +0.30 | 1 |" in lines
    early = next(x for x in lines if x.startswith("- First presses before t_sense: 1 of 2."))
    assert "The paper: 16 of 21" in early
    # were each of 21 early with probability 1/2, 16 or more: 0.013
    assert early.endswith("with probability 0.013 (binomial).")
    row = next(x for x in lines if x.startswith("| contact-sorting | 1 | 1 before grasp"))
    assert "| 60 (50, 20, 3) | 138 (130, 40, 1) |" in row
    assert "| CIP | 1/2 (50 %) | 0/2 (0 %) | 2/2 (100 %) | 0.80 |" in lines
    assert (
        "  - 1 x occupied: entered the alternative in its phase 'before grasp', then "
        "gripper anomaly" in lines
    )
    assert (
        "  - 1 x occupied: first press before t_sense (cue lower); chose s1B, goal missed" in lines
    )
    assert "| contact-sorting | SBP | 3.0 | 0.0 | 0.0 | clean 1, demonstrations 1 |" in lines
    assert "Wall time 1.5 min for 26 task executions." in lines


def test_the_report_of_the_results_json_is_the_report_of_the_result(result, tmp_path):
    data = json.loads(json.dumps(result.to_dict()))
    assert report(data) == report(result)
    assert StudyResult.from_dict(data).to_dict() == data
    (tmp_path / "results.json").write_text(json.dumps(data))
    (tmp_path / "variants" / "floors-off").mkdir(parents=True)
    (tmp_path / "variants" / "floors-off" / "results.json").write_text(json.dumps(data))
    text = folder_report(tmp_path)
    assert "### floors-off" in text and "the thresholds of pure Eq. 3-4" in text
    del data["programs"]
    with pytest.raises(ValueError, match="study results need 'programs'"):
        report(data)


def test_a_variant_of_some_methods_is_paired_with_the_default_and_holm_adjusted(result):
    methods = ("SBP", "UIP")
    programs = [
        replace(p, success=True) if p.method == "SBP" else p
        for p in result.programs
        if p.method in methods
    ]
    variant = StudyResult(
        config=replace(result.config, methods=methods, exclude_visited=True),
        programs=programs,
        seconds=60.0,
    )
    lines = report(result, variants={"sbp-exclude-visited": variant}).splitlines()
    assert any(
        x.endswith("It ran SBP, UIP only: the change leaves CIP as in the default.") for x in lines
    )
    head = next(x for x in lines if x.startswith("| task | method | default | variant |"))
    assert head.endswith("| p (Holm) |")
    # SBP: user 1 succeeds only in the variant (McNemar p 1.0); UIP unchanged
    assert (
        "| contact-sorting | SBP | 50 % (1/2; 9-91) | 100 % (2/2; 34-100) | 0 / 1 | 1.000 | 1.000 |"
        in lines
    )
    assert (
        "| contact-sorting | UIP | 50 % (1/2; 9-91) | 50 % (1/2; 9-91) | 0 / 0 | 1.000 | 1.000 |"
        in lines
    )
    variant_rows = lines[lines.index("### sbp-exclude-visited") :]
    assert not any(x.startswith("| contact-sorting | CIP |") for x in variant_rows)


def test_a_press_without_t_sense_is_told_as_such(result):
    press = _press(380, 428)
    for key in ("t_sense_tick", "offset_s", "early"):
        del press[key]
    programs = [
        replace(p, details={"presses": [press]}) if (p.method, p.user) == ("UIP", 0) else p
        for p in result.programs
    ]
    lines = report(replace(result, programs=programs)).splitlines()
    assert (
        "  - 1 x occupied: first press without a t_sense (its monitored execution sensed "
        "nothing) (cue lower); chose s1B, goal missed" in lines
    )
    assert any(
        x.startswith(
            "- Programs whose first press came before t_sense: 0 of 0 succeeded; "
            "after it: 1 of 1; without a t_sense"
        )
        and x.endswith("sensed nothing): 0 of 1.")
        for x in lines
    )


def test_the_protocols_name_the_reaction_time_perception_draws():
    from cip_bt.study.perception import REACTION_TIME

    config = StudyConfig(users=1, executions=1, tasks=("contact-sorting",))
    text = report(StudyResult(config=config, programs=_one_user_programs(), seconds=1.0))
    assert f"a reaction time ({REACTION_TIME.describe()} s)" in text


def _one_user_programs() -> list[ProgramResult]:
    return [
        ProgramResult(0, "contact-sorting", m, True, [_run(True)], 1) for m in ("CIP", "SBP", "UIP")
    ]


def test_the_shipped_report_is_the_report_of_the_shipped_results():
    assert folder_report(DOCS) == (DOCS / "report.md").read_text()
    data = json.loads((DOCS / "results.json").read_text())
    shipped = StudyConfig.from_dict(dict(data["config"]))
    assert replace(shipped, workers=None) == StudyConfig()  # the default study
    for path in sorted((DOCS / "variants").glob("*/results.json")):
        assert report(json.loads(path.read_text())) == (path.parent / "report.md").read_text()
    for path in sorted((DOCS / "sweeps").glob("*/sweep.json")):
        data = json.loads(path.read_text())
        assert (path.parent / "sweep.md").read_text() == "\n".join(sweep_table(data)) + "\n"


def test_the_paper_protocol_is_tested_on_its_own_users_beside_the_default(result):
    # under the paper's protocol UIP fails both users, CIP keeps both
    programs = [replace(p, success=p.method != "UIP") for p in result.programs]
    paper = StudyResult(
        config=replace(result.config, protocol="paper"), programs=programs, seconds=30.0
    )
    lines = report(result, variants={"paper": paper}).splitlines()
    rows = [x for x in lines if x.startswith("| contact-sorting | paper (2 users) |")]
    assert rows == [
        "| contact-sorting | paper (2 users) | 100 % (2/2; 34-100) | 100 % (2/2; 34-100) "
        "| 0 % (0/2; 0-66) | 4.00 (p .135) |"
    ]
    pair = next(x for x in lines if x.startswith("| contact-sorting | CIP vs UIP |"))
    assert pair == (
        "| contact-sorting | CIP vs UIP | p < .001 (CIP better) | 1 / 0, 1.000 | 2 / 0, 1.000 |"
    )
    at = lines.index("- **contact-sorting, CIP vs UIP**: the paper: CIP better (p < .001).")
    assert lines[at + 2].startswith("  - paper (2 users): no significant difference (2 / 0")
    between = next(x for x in lines if x.startswith("| contact-sorting | UIP | 2 |"))
    assert between == "| contact-sorting | UIP | 2 | 1 | 0 | +0.0 |"
    assert "### paper" not in lines  # a protocol, not a change of the default
    assert "| 50 % | 10/21: 39 (28-68) | 32/63: 24 (39-63) |" in lines


def test_the_paper_protocol_and_the_uip_belief_sweep_are_shipped_and_the_rest_named():
    variants = {v.parent.name for v in (DOCS / "variants").glob("*/results.json")}
    assert "paper" in variants
    assert variants <= set(VARIANTS)
    sweeps = {p.parent.name for p in (DOCS / "sweeps").glob("*/sweep.json")}
    assert {"uip-belief", "sbp-timeout"} <= sweeps <= set(SWEEPS)
    for name in sweeps:
        assert (DOCS / "sweeps" / name / "sweep.png").stat().st_size > 0
    # what the folder does not hold, the report says it does not
    text = (DOCS / "report.md").read_text()
    left = [n for n in VARIANTS if n not in variants] + [n for n in SWEEPS if n not in sweeps]
    if left:
        line = next(x for x in text.splitlines() if x.startswith("This folder does not hold"))
        assert all(name in line for name in left)
    else:
        assert "## Not run for this report" not in text


def test_a_folder_report_names_the_variants_and_sweeps_it_lacks(result, tmp_path):
    (tmp_path / "results.json").write_text(json.dumps(result.to_dict()))
    assert "## Not run for this report" not in folder_report(tmp_path)  # one study alone
    (tmp_path / "variants" / "paper").mkdir(parents=True)
    (tmp_path / "variants" / "paper" / "results.json").write_text(json.dumps(result.to_dict()))
    text = folder_report(tmp_path)
    line = next(x for x in text.splitlines() if x.startswith("This folder does not hold"))
    assert "the variants paper-63, floors-off, sbp-exclude-visited and" in line
    assert "the sweeps uip-press, uip-belief, sbp-timeout, sbp-floor" in line
