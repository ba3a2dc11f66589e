"""The box-sorting experiment of Sect. 5 in simulation (``cip-bt demo``), and its plots.

* :mod:`~cip_bt.demo.box_sorting`: the scripted user teaches the robot to sort boxes by
  geometry; :func:`run_demo` returns what happened and writes the outputs;
* :mod:`~cip_bt.demo.plans`: the demos ``cip-bt demo --scene`` runs the same way, beyond
  the paper: three box widths, a part that comes late;
* :mod:`~cip_bt.demo.plots`: actions (Fig. 6b) and anomalies (Fig. 6e, i) as figures.
"""

from cip_bt.demo.box_sorting import (
    CONDITIONS,
    SCENE,
    TEACHING_ORDER,
    DemoResult,
    run_demo,
    write_outputs,
)
from cip_bt.demo.plans import PLANS, DemoPlan
from cip_bt.demo.plots import plot_action, plot_execution

__all__ = [
    "CONDITIONS",
    "PLANS",
    "SCENE",
    "TEACHING_ORDER",
    "DemoPlan",
    "DemoResult",
    "plot_action",
    "plot_execution",
    "run_demo",
    "write_outputs",
]
