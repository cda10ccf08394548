# The training distribution (training.yaml) and the sensor faults of configs/scenarios/
# faults.yaml (envs/disturbances/sensor_fault.py, issue 24), for a policy that must keep
# walking when a strain gauge, a gyro axis or an accelerometer fails. Each fault entry scales its duration
# (and a drift's rate or a bias) from 0 (no fault) to 1.25 x the suite's; the foot, channel
# and onset (3-12 s) are drawn per episode, and nothing of the fault reaches the actor's
# observation. Faults are 2 of 10.5 in weight: about one episode in five.
# To train on it: `env: {disturbances: disturbances/training_faults.yaml}` in a train config.
name: training_faults
description: "training.yaml, and each sensor fault of faults.yaml from 0 to 1.25 x"
include: [training.yaml]
entries:
  - weight: 0.4
    scale: [0.0, 1.25]
    scenario:
      name: fault_fts_stuck
      families: [{family: sensor_fault, sensor: fts, kind: stuck, duration_s: 3.0}]
  - weight: 0.3
    scale: [0.0, 1.25]
    scenario:
      name: fault_fts_saturated
      families: [{family: sensor_fault, sensor: fts, kind: saturated, duration_s: 3.0}]
  - weight: 0.3
    scale: [0.0, 1.25]
    scenario:
      name: fault_fts_zero_drift
      families:
        - {family: sensor_fault, sensor: fts, kind: zero_drift, magnitude: 300.0, duration_s: 3.0}
  - weight: 0.4
    scale: [0.0, 1.25]
    scenario:
      name: fault_gyro_saturated
      families: [{family: sensor_fault, sensor: gyro, kind: saturated, duration_s: 0.3}]
  - weight: 0.3
    scale: [0.0, 1.25]
    scenario:
      name: fault_gyro_dead
      families: [{family: sensor_fault, sensor: gyro, kind: dead, duration_s: 2.0}]
  - weight: 0.3
    scale: [0.0, 1.25]
    scenario:
      name: fault_accel_bias
      families:
        - {family: sensor_fault, sensor: accel, kind: bias_step, magnitude: 1.0, duration_s: 6.0}
