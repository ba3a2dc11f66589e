"""Learning: DTW alignment, time-based GMM and GMR, action models, anomaly monitoring."""
