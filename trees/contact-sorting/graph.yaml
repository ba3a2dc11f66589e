schema_version: 4
sha256: d40939ddd44cd9f4e859f89640f8ec1f209498b6d5a71787bc23ac13b3ea8f48
name: contact-sorting
revision: 2
parameters:
  consecutive: 30.0
  alpha: 0.3333333333333333
models_file: models-e15a9689fc4dc62a.npz
models_sha256: e15a9689fc4dc62af6737a5c6e3436dddd5c8851fad823967c2bdef9a7f64de4
nodes:
- id: start
  kind: start
- id: end
  kind: end
- id: ds1
  kind: decision
  modality: wrench
  split_action: s1
  split_step: 486
  position:
  - 0.41885626046898894
  - 0.2018235191567847
  - 0.016028164029115347
actions:
- name: s1A
  source: start
  target: ds1
  origin: split
  n_steps: 486
  n_trials: 2
  duration_s: 9.72
  thresholds:
    pose: 4.931722452435544
    wrench: 4.973501576595873
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s1B
  source: ds1
  target: end
  origin: split
  n_steps: 174
  n_trials: 2
  duration_s: 3.48
  thresholds:
    pose: 4.931722452435544
    wrench: 4.738960274662083
    gripper: 3.7169221888498383
  threshold_rule: eq4-floor
- name: s2
  source: ds1
  target: end
  origin: extension
  n_steps: 668
  n_trials: 2
  duration_s: 13.36
  thresholds:
    pose: 4.931722452435544
    wrench: 5.870160059725282
    gripper: 3.9440944543570895
  threshold_rule: eq4-floor
edits:
- revision: 1
  kind: create
  summary: created s1 (660 steps) from a demonstration
  details:
    action: s1
  anomaly: null
- revision: 2
  kind: extend
  summary: 'extended at s1 step 486: s1A -> ds1 (wrench) -> s1B | s2'
  details:
    split: s1
    t: 486
    head: s1A
    tail: s1B
    decision: ds1
    modality: wrench
    action: s2
    alpha: 0.3333333333333333
  anomaly:
    action: s1
    t_thresh: 476
    t_anomaly: 505
    t_alpha: 486
    modality: wrench
    ratios:
      pose: 0.4067
      wrench: 2.835
      gripper: 0.2944
    n_measurements: 506
