schema_version: 2
sha256: 6439d1ffcd9ebc3984a565232a0ed4600726a15df231140360bc0aa2cb20015b
name: reach
revision: 3
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_file: models-f0562e35a49d5790.npz
models_sha256: f0562e35a49d5790df74e1dc141fb907a972b602e55b4966d76605ca8344f6b2
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: pose
  split_action: s1
  split_step: 30
  position:
  - 0.49552859145112715
  - 0.04557551554709913
  - 0.2726847184265247
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 30
  n_trials: 2
  duration_s: 0.6
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 30
  n_trials: 2
  duration_s: 0.6
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 30
  n_trials: 2
  duration_s: 0.6
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
edits:
- revision: 1
  kind: create
  summary: created s1 (60 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: split
  summary: split s1 at step 30 into s1A and s1B around ds1 (pose)
  details:
    split: s1
    t: 30
    head: s1A
    tail: s1B
    decision: ds1
    modality: pose
  anomaly:
    t_thresh: 20
    modality: pose
- revision: 3
  kind: add_action
  summary: added s2 (30 steps) leaving ds1
  details:
    decision: ds1
    action: s2
  anomaly: null
