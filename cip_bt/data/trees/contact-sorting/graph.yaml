schema_version: 1
name: contact-sorting
revision: 2
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_sha256: 20a6f626a5f4cdcd65984d23cc65d13564c951f5d05fad7f64462bdc117cf694
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: wrench
  split_action: s1
  split_step: 389
  position:
  - 0.42024374454423297
  - 0.20201655749730765
  - 0.022961730304593125
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 389
  n_trials: 2
  duration_s: 7.78
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 194
  n_trials: 2
  duration_s: 3.88
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 358
  n_trials: 2
  duration_s: 7.16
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
  summary: 'extended at s1 step 389: s1A -> ds1 (wrench) -> s1B | s2'
  details:
    split: s1
    t: 389
    head: s1A
    tail: s1B
    decision: ds1
    modality: wrench
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 379
    t_anomaly: 408
    t_alpha: 389
    modality: wrench
    ratios:
      pose: 0.722
      wrench: 4.0774
      gripper: 0.0501
    n_measurements: 409
