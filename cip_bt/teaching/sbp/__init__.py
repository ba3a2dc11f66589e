"""Sequential batch programming (SBP, Sect. 2.3 and 6.2): one solution per condition in
a pool, and a switch to the nearest state of another solution at an anomaly.

* :mod:`~cip_bt.teaching.sbp.session`: :class:`SbpSession`, demonstrating the solutions
  and executing the pool;
* :mod:`~cip_bt.teaching.sbp.pool`: :class:`SolutionPool`, the py_trees behaviour that
  tracks a solution, monitors it and switches at an anomaly;
* :mod:`~cip_bt.teaching.sbp.entry`: :func:`entry_point`, the state a switch enters
  (the nearest under each step's full covariance);
* :mod:`~cip_bt.teaching.sbp.switches`: :class:`Transition`, a switch as the pool made
  it, and :class:`Switch`, what it entered, told from the solutions.
"""

from cip_bt.teaching.sbp.entry import EntryPoint, entry_point, full_distances, full_whitening
from cip_bt.teaching.sbp.pool import SolutionPool
from cip_bt.teaching.sbp.session import SbpSession
from cip_bt.teaching.sbp.switches import Switch, Transition, phase_of

__all__ = [
    "EntryPoint",
    "SbpSession",
    "SolutionPool",
    "Switch",
    "Transition",
    "entry_point",
    "full_distances",
    "full_whitening",
    "phase_of",
]
