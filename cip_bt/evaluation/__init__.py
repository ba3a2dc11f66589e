"""How good is the anomaly detection: fault injection, false alarms, delays, ROC curves,
and threshold rules compared on the same runs (``cip-bt evaluate``).

:func:`run_evaluation` records nominal and faulted executions of task graphs and
held-out demonstrations of other users (:mod:`~cip_bt.evaluation.runs`, planned by
:mod:`~cip_bt.evaluation.plan`), then measures every detector on them
(:mod:`~cip_bt.evaluation.detect`, :mod:`~cip_bt.evaluation.variants`,
:mod:`~cip_bt.evaluation.metrics`) and writes the report
(:mod:`~cip_bt.evaluation.report`, :mod:`~cip_bt.evaluation.plots`).
"""

from cip_bt.evaluation.config import EvaluationConfig
from cip_bt.evaluation.evaluate import DEFAULT_DETECTOR, run_evaluation
from cip_bt.evaluation.report import write_outputs
from cip_bt.evaluation.variants import BASELINE, Detector

__all__ = [
    "BASELINE",
    "DEFAULT_DETECTOR",
    "Detector",
    "EvaluationConfig",
    "run_evaluation",
    "write_outputs",
]
