"""``cip-bt study``: its settings reach the study, bad ones are one line, --report rewrites."""

from __future__ import annotations

import json

import pytest

from cip_bt.cli import main
from cip_bt.study import Campaign, ProgramResult, StudyConfig, StudyResult


def test_bad_study_settings_are_one_line(capsys, tmp_path):
    assert main(["study", "--methods", "CIP,XYZ", "--out", str(tmp_path)]) == 2
    assert "unknown methods ['XYZ']" in capsys.readouterr().err
    assert main(["study", "--report", str(tmp_path)]) == 2
    assert "no results.json to write a report from" in capsys.readouterr().err


def test_the_settings_reach_the_study(monkeypatch, tmp_path, capsys):
    import cip_bt.study

    seen = {}

    class Result:
        campaign = Campaign(programs=[], backend="local", workers=2)

        def table(self):
            return "the table"

    def run_study(config, *, out, progress, backend):
        seen["config"], seen["backend"] = config, backend
        return Result()

    monkeypatch.setattr(cip_bt.study, "run_study", run_study)
    argv = [
        "study",
        "--users",
        "2",
        "--protocol",
        "paper",
        "--floors",
        "off",
        "--exclude-visited",
        "--methods",
        "SBP",
        "--tasks",
        "contact-sorting",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 0
    config = seen["config"]
    assert (config.users, config.executions, config.protocol) == (2, 5, "paper")
    assert not config.threshold_floor and config.exclude_visited
    assert config.methods == ("SBP",) and config.tasks == ("contact-sorting",)
    assert seen["backend"].name == "local"
    assert "== 0 jobs on local, 2 at once; none retried" in capsys.readouterr().out
    pytest.importorskip("ray")
    assert main([*argv, "--backend", "ray", "--address", "10.1.2.3:6379", "--workers", "2"]) == 0
    backend = seen["backend"]
    assert (backend.name, backend.address, backend.workers) == ("ray", "10.1.2.3:6379", 2)


def test_bad_backend_choices_are_one_line(monkeypatch, capsys, tmp_path):
    import sys

    out = ["--out", str(tmp_path)]
    assert main(["study", "--address", "10.1.2.3:6379", *out]) == 2
    assert "--address is for --backend ray" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    assert main(["study", "--backend", "ray", *out]) == 2
    assert "pip install 'cip-bt[ray]'" in capsys.readouterr().err


def test_report_writes_a_folders_report_again(tmp_path, capsys):
    config = StudyConfig(users=1, executions=1, tasks=("reorientation",), methods=("CIP",))
    program = ProgramResult(user=0, task="reorientation", method="CIP", success=True)
    data = StudyResult(config=config, programs=[program], seconds=1.0).to_dict()
    (tmp_path / "results.json").write_text(json.dumps(data))
    assert main(["study", "--report", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").read_text().startswith("# Simulated user study")


def test_a_sweep_runs_on_the_chosen_backend_and_says_how(monkeypatch, capsys, tmp_path):
    import cip_bt.study

    seen = {}

    def run_sweep(name, *, base, out, progress, backend):
        seen["name"], seen["backend"] = name, backend
        (out / "sweep.md").parent.mkdir(parents=True, exist_ok=True)
        (out / "sweep.md").write_text("the sweep table\n")
        retried = [{"job": 0, "user": 0, "task": "reorientation", "method": "CIP"}]
        retried[0] |= {"attempt": 1, "reason": "its Ray worker died (WorkerCrashedError)"}
        Campaign(programs=[], backend=backend.name, workers=2, retried=retried).write(out)

    monkeypatch.setattr(cip_bt.study, "run_sweep", run_sweep)
    pytest.importorskip("ray")
    argv = ["study", "--sweep", "cip-e", "--backend", "ray", "--out", str(tmp_path)]
    assert main(argv) == 0
    assert seen["name"] == "cip-e" and seen["backend"].name == "ray"
    out = capsys.readouterr().out
    assert "the sweep table" in out
    assert "1 retried after their worker died: user 0 reorientation CIP" in out
