schema_version: 1
name: box-sorting
revision: 4
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_sha256: 364eee016979903dd55d9a9d7387c84a38e4c4af7870de21b0cd18981ead66ae
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: gripper
  split_action: s1
  split_step: 165
  position:
  - 0.5016277878057541
  - -0.24982049765759645
  - 0.08564468619559318
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 165
  n_trials: 3
  duration_s: 3.3
  thresholds:
    pose: 4.931722452435544
    wrench: 6.772244944569008
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 377
  n_trials: 3
  duration_s: 7.54
  thresholds:
    pose: 4.931722452435544
    wrench: 7.547975763504447
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: refinement
  n_steps: 440
  n_trials: 3
  duration_s: 8.8
  thresholds:
    pose: 4.931722452435544
    wrench: 5.72899593604107
    gripper: 3.7169221888498383
edits:
- revision: 1
  kind: create
  summary: created s1 (542 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: refine
  summary: refined s1 with a trial of 542 samples (3 trials now)
  details:
    action: s1
    n_trials: 3
  anomaly:
    action: s1
    t_thresh: 212
    t_anomaly: 241
    t_alpha: 222
    modality: wrench
    ratios:
      pose: 1.0421
      wrench: 1.0412
      gripper: 0.0597
    n_measurements: 242
- revision: 3
  kind: extend
  summary: 'extended at s1 step 165: s1A -> ds1 (gripper) -> s1B | s2'
  details:
    split: s1
    t: 165
    head: s1A
    tail: s1B
    decision: ds1
    modality: gripper
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 155
    t_anomaly: 184
    t_alpha: 165
    modality: gripper
    ratios:
      pose: 0.1042
      wrench: 0.048
      gripper: 3.6827
    n_measurements: 185
- revision: 4
  kind: refine
  summary: refined s2 with a trial of 440 samples (3 trials now)
  details:
    action: s2
    n_trials: 3
  anomaly:
    action: s2
    t_thresh: 81
    t_anomaly: 110
    t_alpha: 91
    modality: pose
    ratios:
      pose: 1.2197
      wrench: 0.8707
      gripper: 0.3299
    n_measurements: 111
