"""Sweeps: each varies one study setting and runs only the methods it concerns."""

from __future__ import annotations

import json

import pytest

from cip_bt.cli.study import SWEEP_NAMES
from cip_bt.study import SWEEPS, StudyConfig, run_sweep
from cip_bt.study import config as study_config
from cip_bt.study.report_extras import sweep_table


def test_every_sweep_sets_its_setting_and_keeps_the_rest():
    base = StudyConfig(users=4, executions=2, seed=7)
    assert set(SWEEP_NAMES) == set(SWEEPS)
    assert study_config.SWEEP_NAMES == tuple(SWEEPS)  # the report's list of what a folder lacks
    for sweep in SWEEPS.values():
        for value in sweep.values:
            config = sweep.config(base, value)
            assert (config.users, config.executions, config.seed) == (4, 2, 7)
            assert config.methods == sweep.methods and config.tasks == sweep.tasks
            if sweep.setting.startswith("fixed:"):
                assert dict(config.fixed)[sweep.setting[6:]] == value
            else:
                assert getattr(config, sweep.setting) == value
    press = SWEEPS["uip-press"]
    assert press.values[0] == -1.5 and press.values[-1] == 1.0 and press.methods == ("UIP",)
    assert SWEEPS["cip-e"].values == (15, 30, 45)
    assert SWEEPS["cip-alpha"].values == pytest.approx((1 / 6, 1 / 3, 2 / 3))
    with pytest.raises(ValueError, match="unknown sweep 'colour'"):
        run_sweep("colour", base=base)


@pytest.mark.slow
def test_a_small_sweep_writes_its_table_and_plot(tmp_path):
    base = StudyConfig(users=1, executions=1, workers=2)
    data = run_sweep("sbp-spacing", base=base, out=tmp_path, values=(0.10, 0.20))
    assert [p["value"] for p in data["points"]] == [0.10, 0.20]
    for point in data["points"]:
        assert list(point["successes"]) == ["contact-sorting"]
        assert list(point["successes"]["contact-sorting"]) == ["SBP"]
        assert point["successes"]["contact-sorting"]["SBP"]["programs"] == 1
    assert json.loads((tmp_path / "sweep.json").read_text()) == data
    assert (tmp_path / "sweep.png").stat().st_size > 0
    table = (tmp_path / "sweep.md").read_text().splitlines()
    assert table[:2] == sweep_table(data)[:2] and len(table) == 4
