"""Learning: DTW alignment, time-based GMM and GMR, action models, anomaly monitoring."""

from cip_bt.learning.align import align, align_to, check_trial, check_trials, dtw_path
from cip_bt.learning.noise import DEFAULT_NOISE_FLOOR

__all__ = ["DEFAULT_NOISE_FLOOR", "align", "align_to", "check_trial", "check_trials", "dtw_path"]
