"""Learning: DTW alignment, time-based GMM and GMR, action models, anomaly monitoring.

Data flows ``trials -> align -> fit_time_gmm -> gmr -> ActionModel -> AnomalyMonitor``:
:meth:`ActionModel.fit` does the first four steps; an :class:`AnomalyMonitor` watches one
execution of the model step by step. Only numpy, scipy, scikit-learn and
:mod:`cip_bt.state` are used.
"""

from cip_bt.learning.action_model import ActionModel, min_trial_steps
from cip_bt.learning.align import align, align_to, check_trial, check_trials, dtw_path
from cip_bt.learning.distance import StepDistances
from cip_bt.learning.gmm import TimeGMM, fit_time_gmm, gmr
from cip_bt.learning.monitor import Anomaly, AnomalyMonitor
from cip_bt.learning.noise import DEFAULT_NOISE_FLOOR
from cip_bt.learning.thresholds import DEFAULT_CONSECUTIVE, MIN_THRESHOLDS

__all__ = [
    "DEFAULT_CONSECUTIVE",
    "DEFAULT_NOISE_FLOOR",
    "MIN_THRESHOLDS",
    "ActionModel",
    "Anomaly",
    "AnomalyMonitor",
    "StepDistances",
    "TimeGMM",
    "align",
    "align_to",
    "check_trial",
    "check_trials",
    "dtw_path",
    "fit_time_gmm",
    "gmr",
    "min_trial_steps",
]
