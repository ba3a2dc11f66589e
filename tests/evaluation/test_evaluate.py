"""A small evaluation end to end, and the command's error paths."""

from __future__ import annotations

import json

import pytest

from cip_bt.cli import EXIT_ERROR, main
from cip_bt.evaluation import DEFAULT_DETECTOR, EvaluationConfig, run_evaluation
from cip_bt.evaluation.evaluate import detectors


@pytest.mark.slow
def test_a_small_evaluation_writes_its_figures_for_every_detector(tmp_path):
    config = EvaluationConfig(
        trees=("reorientation",),
        runs=1,
        nominal=2,
        held_out=1,
        refinements=1,
        kinds=("push", "ft-drift"),
        workers=1,
    )
    result = run_evaluation(config, out=tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "curve_e.png",
        "curve_trials.png",
        "evaluation.json",
        "report.md",
        "roc.png",
    ]
    saved = json.loads((tmp_path / "evaluation.json").read_text())
    assert saved["runs"] == result["runs"]
    counts = result["runs"]["reorientation"]
    assert (counts["nominal"], counts["calibration"], counts["held_out"]) == (2, 2, 1)
    assert counts["faulted"] == 2 * 3  # two kinds at three magnitudes, once each
    assert set(result["detectors"]) == {d.key for d in detectors(config)}
    table = result["detectors"][DEFAULT_DETECTOR.key]
    assert table["nominal"]["runs"] == 2 and table["nominal"]["false_alarm_rate"] == 0.0
    drift = table["faults"]["ft-drift"]["levels"]
    assert drift["10.0"]["detection_rate"] == 1.0 and drift["10.0"]["attribution"] == 1.0
    faulted = result["runs_of_default"]["faulted"]
    assert all(row["injected"] for row in faulted)
    report = (tmp_path / "report.md").read_text()
    assert "| ft-drift | 10 N/s | 1 | 100 % |" in report
    assert "| predictive |" in report and "| fixed-raw |" in report


@pytest.mark.slow
def test_an_unseen_colour_is_a_vision_fault_planned_only_where_a_camera_sees_it(tmp_path):
    config = EvaluationConfig(
        trees=("colour-sorting", "reorientation"),
        runs=1,
        nominal=2,
        held_out=1,
        refinements=1,
        kinds=("unseen-colour",),
        workers=1,
    )
    result = run_evaluation(config, out=tmp_path)
    runs = result["runs"]
    assert runs["colour-sorting"]["faulted"] == 3 and runs["reorientation"]["faulted"] == 0
    table = result["detectors"][DEFAULT_DETECTOR.key]
    assert set(table["nominal"]["by_modality"]) == {"pose", "wrench", "gripper", "vision"}
    largest = table["faults"]["unseen-colour"]["levels"]["0.08"]
    assert largest["detection_rate"] == 1.0 and largest["attribution"] == 1.0
    assert table["auc"]["unseen-colour"]["vision"] is not None
    report = (tmp_path / "report.md").read_text()
    assert "| unseen-colour | 0.08 in chromaticity | 1 | 100 % |" in report
    assert "| fault | pose | wrench | gripper | vision | any |" in report


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--tree", "no/such/graph"], "--tree no/such/graph: no graph folder there"),
        (["--runs", "-1"], "runs must be >= 0, got -1"),
        (["--nominal", "0"], "nominal must be >= 1"),
    ],
)
def test_bad_arguments_are_named(args, message, capsys, tmp_path):
    assert main(["evaluate", *args, "--out", str(tmp_path)]) == EXIT_ERROR
    assert message in capsys.readouterr().err
    assert not any(tmp_path.iterdir())  # nothing written


def test_a_config_names_what_it_cannot_run():
    with pytest.raises(ValueError, match=r"kinds: unknown \['quake'\]"):
        EvaluationConfig(kinds=("quake",))
    with pytest.raises(ValueError, match=r"rules: unknown \['largest'\]"):
        EvaluationConfig(rules=("eq4-floor", "largest"))
    with pytest.raises(ValueError, match="rules must hold 'eq4-floor'"):
        EvaluationConfig(rules=("eq4",))
    with pytest.raises(ValueError, match="trees must name at least one graph"):
        EvaluationConfig(trees=())


def _figures(result: dict) -> dict:
    return {key: value for key, value in result.items() if key != "seconds"}


@pytest.mark.slow
def test_ray_records_the_same_evaluation_as_local_processes(tmp_path):
    pytest.importorskip("ray")
    from cip_bt.evaluation.runs import run
    from cip_bt.study.backends import make_backend

    config = EvaluationConfig(
        trees=("reorientation",), runs=1, nominal=2, held_out=1, refinements=1,
        kinds=("push",), workers=2,
    )
    local = run_evaluation(config, backend=make_backend("local", workers=2, program=run))
    lines: list[str] = []
    on_ray = run_evaluation(
        config, backend=make_backend("ray", workers=2, program=run), progress=lines.append
    )
    assert json.dumps(_figures(on_ray), sort_keys=True) == json.dumps(
        _figures(local), sort_keys=True
    )
    assert any("runs recorded" in line for line in lines)


def test_evaluate_takes_the_study_backends(monkeypatch, tmp_path):
    import cip_bt.evaluation as evaluation

    seen = {}

    def fake(config, *, out, progress, backend):
        seen["backend"] = backend
        out.mkdir(parents=True, exist_ok=True)
        (out / "report.md").write_text("report\n")
        return {}

    monkeypatch.setattr(evaluation, "run_evaluation", fake)
    assert main(["evaluate", "--workers", "1", "--out", str(tmp_path)]) == 0
    assert seen["backend"].name == "local" and seen["backend"].workers == 1
    assert main(["evaluate", "--address", "x:1", "--out", str(tmp_path)]) == EXIT_ERROR
