"""cip_bt: teach robots conditional tasks by demonstration, as py_trees behaviour trees.

Implements Collaborative Incremental Programming (Eiband, Willibald et al., Autonomous
Robots 2023): actions encoded by DTW, a time-based GMM and GMR; execution monitored with
learned Mahalanobis thresholds; a task graph grown at anomalies and compiled to py_trees.
"""

__version__ = "0.1.0"
