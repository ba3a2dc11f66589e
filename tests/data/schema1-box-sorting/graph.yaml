schema_version: 1
name: box-sorting
revision: 4
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_sha256: 7089663a61bd83f678efdc3a0626e86e9aa825da8ab19f939a13978741230866
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: gripper
  split_action: s1
  split_step: 164
  position:
  - 0.5014853624454685
  - -0.2500374732071754
  - 0.08129416194270499
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 164
  n_trials: 3
  duration_s: 3.28
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 404
  n_trials: 3
  duration_s: 8.08
  thresholds:
    pose: 4.931722452435544
    wrench: 6.435007989705501
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: refinement
  n_steps: 462
  n_trials: 3
  duration_s: 9.24
  thresholds:
    pose: 4.931722452435544
    wrench: 6.457410096524425
    gripper: 3.7169221888498383
edits:
- revision: 1
  kind: create
  summary: created s1 (568 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: refine
  summary: refined s1 with a trial of 568 samples (3 trials now)
  details:
    action: s1
    n_trials: 3
  anomaly:
    action: s1
    t_thresh: 229
    t_anomaly: 258
    t_alpha: 239
    modality: wrench
    ratios:
      pose: 0.6618
      wrench: 1.0726
      gripper: 0.1055
    n_measurements: 259
- revision: 3
  kind: extend
  summary: 'extended at s1 step 164: s1A -> ds1 (gripper) -> s1B | s2'
  details:
    split: s1
    t: 164
    head: s1A
    tail: s1B
    decision: ds1
    modality: gripper
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 154
    t_anomaly: 183
    t_alpha: 164
    modality: gripper
    ratios:
      pose: 0.0932
      wrench: 0.0697
      gripper: 4.5766
    n_measurements: 184
- revision: 4
  kind: refine
  summary: refined s2 with a trial of 462 samples (3 trials now)
  details:
    action: s2
    n_trials: 3
  anomaly:
    action: s2
    t_thresh: 82
    t_anomaly: 111
    t_alpha: 92
    modality: pose
    ratios:
      pose: 1.1397
      wrench: 0.6637
      gripper: 0.2023
    n_measurements: 112
