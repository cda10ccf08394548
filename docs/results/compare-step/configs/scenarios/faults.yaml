# Sensor faults (envs/disturbances/sensor_fault.py, issue 24): the hardware failing under the
# paper's processing, on flat ground, so that a fall or a worse double support is the fault's. One
# fault an episode, its foot, channel or axis and its onset (3-12 s, while walking) drawn per
# seed; the nominal walk of the same seeds is the no-fault pair. Magnitudes: a foot channel
# held, at the rail or drifting 300 codes/s (a quarter of the ADC range in 3 s); a gyro axis
# at its rail for 0.3 s (a rate beyond its range, as a stall or a knock would give) or dead
# for 2 s; an accelerometer axis shifted by 1 m/s^2 (0.1 g) for 6 s.
name: faults
include:
  - flat.yaml
scenarios:
  - name: fault_fts_stuck
    level: custom
    families:
      - {family: sensor_fault, sensor: fts, kind: stuck, duration_s: 3.0}
  - name: fault_fts_saturated
    level: custom
    families:
      - {family: sensor_fault, sensor: fts, kind: saturated, duration_s: 3.0}
  - name: fault_fts_zero_drift
    level: custom
    families:
      - {family: sensor_fault, sensor: fts, kind: zero_drift, magnitude: 300.0, duration_s: 3.0}
  - name: fault_gyro_saturated
    level: custom
    families:
      - {family: sensor_fault, sensor: gyro, kind: saturated, duration_s: 0.3}
  - name: fault_gyro_dead
    level: custom
    families:
      - {family: sensor_fault, sensor: gyro, kind: dead, duration_s: 2.0}
  - name: fault_accel_bias
    level: custom
    families:
      - {family: sensor_fault, sensor: accel, kind: bias_step, magnitude: 1.0, duration_s: 6.0}
