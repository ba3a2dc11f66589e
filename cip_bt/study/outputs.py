"""What a study writes: results.json, report.md and its two figures."""

from __future__ import annotations

import json
from pathlib import Path

from cip_bt.study.plots import plot_decision_states, plot_success
from cip_bt.study.report import report
from cip_bt.study.results import StudyResult


def write_outputs(result: StudyResult, out: Path) -> None:
    """results.json, report.md and the plots (like Figs. 14 and 15) into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    plot_success(result, out / "success_rates.png")
    plot_decision_states(result, out / "decision_states.png")
    (out / "report.md").write_text(report(result))
