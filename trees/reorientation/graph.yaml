schema_version: 4
sha256: 5fbbfe1606a7e1178b4897ecde3a4b8023bd0869baabe5929b98b0d8fa19801b
name: reorientation
revision: 2
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_file: models-264a382b05d63b43.npz
models_sha256: 264a382b05d63b43793deb6ba6dc27031c820650d7d0f1ffa02430a9a54ef376
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: gripper
  split_action: s1
  split_step: 172
  position:
  - 0.4520022600152159
  - -0.2227867847406257
  - 0.015199967725646621
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 172
  n_trials: 2
  duration_s: 3.44
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 449
  n_trials: 2
  duration_s: 8.98
  thresholds:
    pose: 4.931722452435544
    wrench: 8.627312905391491
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 510
  n_trials: 2
  duration_s: 10.2
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
edits:
- revision: 1
  kind: create
  summary: created s1 (621 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: extend
  summary: 'extended at s1 step 172: s1A -> ds1 (gripper) -> s1B | s2'
  details:
    split: s1
    t: 172
    head: s1A
    tail: s1B
    decision: ds1
    modality: gripper
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 162
    t_anomaly: 191
    t_alpha: 172
    modality: gripper
    ratios:
      pose: 0.0482
      wrench: 0.0667
      gripper: 1.8531
    n_measurements: 192
