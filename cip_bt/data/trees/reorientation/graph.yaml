schema_version: 1
name: reorientation
revision: 2
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_sha256: ad01688fc6ac6da8f92bee99883ee8069a7d316c60f5838887a02c5bc2249ba2
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: gripper
  split_action: s1
  split_step: 184
  position:
  - 0.4523557501653318
  - -0.22272317368038833
  - 0.009551371314931454
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 184
  n_trials: 2
  duration_s: 3.68
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 399
  n_trials: 2
  duration_s: 7.98
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 427
  n_trials: 2
  duration_s: 8.54
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
edits:
- revision: 1
  kind: create
  summary: created s1 (583 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: extend
  summary: 'extended at s1 step 184: s1A -> ds1 (gripper) -> s1B | s2'
  details:
    split: s1
    t: 184
    head: s1A
    tail: s1B
    decision: ds1
    modality: gripper
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 174
    t_anomaly: 203
    t_alpha: 184
    modality: gripper
    ratios:
      pose: 0.1189
      wrench: 0.0908
      gripper: 3.693
    n_measurements: 204
