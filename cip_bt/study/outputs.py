"""What a study writes: results.json, report.md and its figures.

The report of a folder also shows the variants (``variants/NAME/results.json``) and
sweeps (``sweeps/NAME/sweep.json``) found in it; :func:`rewrite_report` makes it again
after one of those was added.
"""

from __future__ import annotations

import json
from pathlib import Path

from cip_bt.study.plots import plot_decision_states, plot_presses, plot_success
from cip_bt.study.report import folder_report
from cip_bt.study.results import StudyResult


def write_outputs(result: StudyResult, out: Path) -> None:
    """results.json, the plots (like Figs. 14 and 15, UIP's presses) and report.md."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(result.to_dict(), indent=2) + "\n")
    plot_success(result, out / "success_rates.png")
    plot_decision_states(result, out / "decision_states.png")
    if "UIP" in result.config.methods:
        plot_presses(result, out / "uip_presses.png")
    rewrite_report(out)


def rewrite_report(out: Path) -> Path:
    """report.md of the study in ``out``, with its variants and sweeps; returns its path.

    Raises:
        FileNotFoundError: ``out`` holds no results.json.
    """
    path = Path(out) / "report.md"
    path.write_text(folder_report(out))
    return path
