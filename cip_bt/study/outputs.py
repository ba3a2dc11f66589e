"""What a study writes: results.json, report.md and its figures.

The report of a folder also shows the variants (``variants/NAME/results.json``), sweeps
(``sweeps/NAME/sweep.json``) and check (``check.json``) found in it; :func:`rewrite_report`
makes it again after one of those was added, :func:`rewrite_all` every report below it.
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
    """report.md of the study in ``out``, with its variants, sweeps and check (and the
    uip-belief sweep's figure beside the paper's early presses); returns its path.

    Raises:
        FileNotFoundError: ``out`` holds no results.json.
    """
    import json

    from cip_bt.study.plots import plot_belief_sweep
    from cip_bt.study.report_paper import PAPER_EARLY

    sweep = Path(out) / "sweeps" / "uip-belief" / "sweep.json"
    if sweep.exists():
        measures = {
            task: "before_close" if measure == "close" else "before_t_sense"
            for task, (_, _, measure, _) in PAPER_EARLY.items()
        }
        marks = {task: count / of for task, (count, of, _, _) in PAPER_EARLY.items()}
        data = json.loads(sweep.read_text())
        plot_belief_sweep(data, Path(out) / "uip_belief.png", measures=measures, marks=marks)
    path = Path(out) / "report.md"
    path.write_text(folder_report(out))
    return path


def rewrite_all(out: Path) -> list[Path]:
    """Every report of the study in ``out`` written again from its results: each
    variant's report.md, each sweep's sweep.md and sweep.png, then the study's own
    (:func:`rewrite_report`); returns the paths written."""
    import json

    from cip_bt.study.plots import plot_sweep
    from cip_bt.study.report_extras import sweep_table

    out = Path(out)
    written = []
    for results in sorted((out / "variants").glob("*/results.json")):
        written.append(rewrite_report(results.parent))
    for sweep in sorted((out / "sweeps").glob("*/sweep.json")):
        data = json.loads(sweep.read_text())
        (sweep.parent / "sweep.md").write_text("\n".join(sweep_table(data)) + "\n")
        written += [sweep.parent / "sweep.md", plot_sweep(data, sweep.parent / "sweep.png")]
    return [*written, rewrite_report(out)]
