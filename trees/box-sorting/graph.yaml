schema_version: 1
name: box-sorting
revision: 4
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_sha256: 1a7272cb18ee6e3c732f9b02a50595ebdb727a86d731f39dbdd527d82997e8f7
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
  - 0.5013172918004248
  - -0.2485297063786969
  - 0.08403811606634408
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
    wrench: 10.456586270244877
    gripper: 3.7169221888498383
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 403
  n_trials: 3
  duration_s: 8.06
  thresholds:
    pose: 4.931722452435544
    wrench: 15.56643027699286
    gripper: 3.7169221888498383
- name: s2
  source: ds1
  target: end
  origin: refinement
  n_steps: 460
  n_trials: 3
  duration_s: 9.2
  thresholds:
    pose: 4.931722452435544
    wrench: 6.826200892755221
    gripper: 3.7169221888498383
edits:
- revision: 1
  kind: create
  summary: created s1 (567 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: refine
  summary: refined s1 with a trial of 567 samples (3 trials now)
  details:
    action: s1
    n_trials: 3
  anomaly:
    action: s1
    t_thresh: 202
    t_anomaly: 231
    t_alpha: 212
    modality: wrench
    ratios:
      pose: 1.0943
      wrench: 1.0142
      gripper: 0.0704
    n_measurements: 232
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
      pose: 0.0971
      wrench: 0.0201
      gripper: 4.1392
    n_measurements: 184
- revision: 4
  kind: refine
  summary: refined s2 with a trial of 460 samples (3 trials now)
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
      pose: 1.1491
      wrench: 0.6837
      gripper: 0.0109
    n_measurements: 112
