name: faults
description: ''
include: []
levels: []
scenarios:
- name: flat
  level: nominal
  description: 'no disturbance: the reference walk'
  episodes: 6
  first_seed: 0
  families: []
- name: fault_fts_stuck
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: fts
    kind: stuck
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 3.0
    magnitude: 0.0
- name: fault_fts_saturated
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: fts
    kind: saturated
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 3.0
    magnitude: 0.0
- name: fault_fts_zero_drift
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: fts
    kind: zero_drift
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 3.0
    magnitude: 300.0
- name: fault_gyro_saturated
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: gyro
    kind: saturated
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 0.3
    magnitude: 0.0
- name: fault_gyro_dead
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: gyro
    kind: dead
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 2.0
    magnitude: 0.0
- name: fault_accel_bias
  level: custom
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: sensor_fault
    sensor: accel
    kind: bias_step
    foot: null
    channel: null
    onset_s: null
    onset_window_s:
    - 3.0
    - 12.0
    duration_s: 6.0
    magnitude: 1.0
