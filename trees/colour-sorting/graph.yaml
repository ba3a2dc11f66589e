schema_version: 5
sha256: 293b1434274aac314c10145cdcd984e3639648ebd2a47d15da6259219ca431fb
name: colour-sorting
revision: 2
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
state:
  layout: vision
  dimensions:
  - x
  - y
  - z
  - qw
  - qx
  - qy
  - qz
  - fx
  - fy
  - fz
  - tx
  - ty
  - tz
  - g
  - h
  - cr
  - cg
  modalities:
    pose:
    - 0
    - 7
    wrench:
    - 7
    - 13
    gripper:
    - 13
    - 15
    vision:
    - 15
    - 17
models_file: models-aada87b107cf96bd.npz
models_sha256: aada87b107cf96bd354ee3c3bf9beb573c683afe4f3e34ebeab9122c1b63c104
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: vision
  split_action: s1
  split_step: 10
  position:
  - 0.451818036185107
  - -0.009278741394505784
  - 0.29326575289773865
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 10
  n_trials: 2
  duration_s: 0.2
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
    vision: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 567
  n_trials: 2
  duration_s: 11.34
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
    vision: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 600
  n_trials: 2
  duration_s: 12.0
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
    vision: 3.7169221888498383
  threshold_rule: eq4-floor
edits:
- revision: 1
  kind: create
  summary: created s1 (577 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: extend
  summary: 'extended at s1 step 10: s1A -> ds1 (vision) -> s1B | s2'
  details:
    split: s1
    t: 10
    head: s1A
    tail: s1B
    decision: ds1
    modality: vision
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 0
    t_anomaly: 29
    t_alpha: 10
    modality: vision
    ratios:
      pose: 0.4239
      wrench: 0.1204
      gripper: 0.0
      vision: 108.7165
    n_measurements: 30
