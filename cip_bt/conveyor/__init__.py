"""The conveyor experiment (``cip-bt conveyor``): policies at an anomaly, the inbox.

* :mod:`~cip_bt.conveyor.cell`: one unattended shift of the cell (:func:`run_shift`);
* :mod:`~cip_bt.conveyor.experiment`: teach once, shifts under hold and reject, the
  inboxes answered, new shifts (:func:`run_conveyor`), and the figures.
"""

from cip_bt.conveyor.cell import OPERATOR_S, PartOutcome, ShiftResult, run_shift, schedule_of
from cip_bt.conveyor.experiment import (
    PARTS,
    POLICIES,
    ConveyorResult,
    PolicyRun,
    figures_table,
    run_conveyor,
)

__all__ = [
    "OPERATOR_S",
    "PARTS",
    "POLICIES",
    "ConveyorResult",
    "PartOutcome",
    "PolicyRun",
    "ShiftResult",
    "figures_table",
    "run_conveyor",
    "run_shift",
    "schedule_of",
]
