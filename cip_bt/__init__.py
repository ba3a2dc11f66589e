"""cip_bt: teach robots conditional tasks by demonstration, as py_trees behaviour trees.

Implements Collaborative Incremental Programming (Eiband, Willibald et al., Autonomous
Robots 2023): actions encoded by DTW, a time-based GMM and GMR; execution monitored with
learned Mahalanobis thresholds; a task graph grown at anomalies and compiled to py_trees.

The library's main names, its records and its errors are importable from here; each
loads its module on first use, so ``import cip_bt`` stays cheap. The simulation, the
teaching sessions and the experiments are not among them: import them from
``cip_bt.sim`` (``make_world``), ``cip_bt.teaching``, ``cip_bt.study`` and
``cip_bt.demo``.
"""

from __future__ import annotations

import importlib
from typing import Any

from cip_bt import errors as _errors

__version__ = "0.1.0"

_EXPORTS = {
    "ActionModel": "cip_bt.learning",
    "AnomalyMonitor": "cip_bt.learning",
    "TaskGraph": "cip_bt.graph",
    "TaskTree": "cip_bt.task_tree",
    "compile_tree": "cip_bt.compiler",
    "render_task_graph": "cip_bt.render",
    "render_tree": "cip_bt.render",
    "Robot": "cip_bt.robot",
    "AnomalyRecord": "cip_bt.records",
    "DecisionRecord": "cip_bt.records",
    "FaultRecord": "cip_bt.records",
    "RetryLimitRecord": "cip_bt.records",
    "RetryRecord": "cip_bt.records",
    "check_robot": "cip_bt.testing",
    **{name: "cip_bt.errors" for name in _errors.__all__},
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'cip_bt' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_EXPORTS])
