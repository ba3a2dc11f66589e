schema_version: 4
sha256: 1279dc54e3fbee0c5f29acc2b622aae4f4abbdd95ff1ae3bac3f27b7bc7e86d4
name: box-sorting
revision: 4
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_file: models-1a56ed2e35e6e3fd.npz
models_sha256: 1a56ed2e35e6e3fd47a2c505f749d0fc7e583e75dbd0c97d6a7409186085c746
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
  - 0.5012140425192324
  - -0.2484883998325484
  - 0.08453674099230442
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
    wrench: 12.147920956352392
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 404
  n_trials: 3
  duration_s: 8.08
  thresholds:
    pose: 4.931722452435544
    wrench: 11.129346982882337
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s2
  source: ds1
  target: end
  origin: refinement
  n_steps: 460
  n_trials: 3
  duration_s: 9.2
  thresholds:
    pose: 4.931722452435544
    wrench: 8.81309697670983
    gripper: 8.226057138894161
  threshold_rule: eq4-floor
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
    t_thresh: 211
    t_anomaly: 240
    t_alpha: 221
    modality: wrench
    ratios:
      pose: 1.0326
      wrench: 1.0611
      gripper: 0.2442
    n_measurements: 241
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
      pose: 0.0883
      wrench: 0.0223
      gripper: 4.1544
    n_measurements: 184
- revision: 4
  kind: refine
  summary: refined s2 with a trial of 460 samples (3 trials now)
  details:
    action: s2
    n_trials: 3
  anomaly:
    action: s2
    t_thresh: 89
    t_anomaly: 118
    t_alpha: 99
    modality: pose
    ratios:
      pose: 1.0811
      wrench: 0.6512
      gripper: 0.1278
    n_measurements: 119
