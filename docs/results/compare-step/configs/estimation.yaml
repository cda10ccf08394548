# Sensor processing defaults (estimation/): SPEC F1-F5 (foot force-torque sensors) and
# I1-I9 (strapdown attitude system). Each value equals the embedded default of its Config
# class; tests/test_attitude.py loads every section to prove the file validates.
# The paper gives no calibration numbers: those below are this project's documented choices.

fts:  # estimation.fts.FtsCalibration, one foot sensor
  # F2 channel gains k_i (N per code): 12-bit codes, +-2047 codes ~ +-512 N per beam.
  gains: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25]
  # F1 zero codes C_i0: mid-scale of the 12-bit ADC.
  zero_codes: [2048, 2048, 2048, 2048, 2048, 2048, 2048, 2048]
  arm_length: 0.04   # F3 design constant l (m), distance of each beam from the centre
  adc_bits: 12       # codes in [0, 4095]; 0 or 4095 = saturated (F5 overload stop)
  cutoff_hz: 20.0    # F1 second-order Butterworth cut-off (paper: type not fixed)
  sample_hz: 100.0   # the paper's processing rate
  stuck_ticks: 0     # 0 = stuck-channel detection off (a noiseless sensor at rest is frozen)

imu:  # estimation.ins.ImuCalibration
  accel_zero_codes: [2048, 2048, 2048]      # I1 C_q0, mid-scale
  accel_gains: [0.02, 0.02, 0.02]           # I1 K_q (m/s^2 per code): +-2047 codes ~ +-4.2 g
  gyro_zero_codes: [2048, 2048, 2048]       # I2 C_w0, mid-scale
  gyro_gain_pos: [0.0004, 0.0004, 0.0004]   # I2 K_w for C - C0 >= 0 (rad/s per code)
  gyro_gain_neg: [0.0004, 0.0004, 0.0004]   # I2 K_w for C - C0 < 0; +-2047 codes ~ +-0.82 rad/s,
                                            #   a little above omega_max ~ 0.60 rad/s (I4)
  k_alpha: [-0.109, -0.109, 0.109]          # I4 K_aw (s), printed in the paper (400 Hz supply)
  alpha_max_deg: 3.75                       # I4 largest gimbal deflection (paper)
  adc_bits: 12
  sample_hz: 100.0                          # paper
  accel_cutoff_hz: 5.0                      # I1 "after first filtering": F1-type biquad
  bias_window: 100                          # I3 n: the robot's 1 s standing calibration
                                            #   (robot.yaml calibration_ticks) at 100 Hz

attitude:  # estimation.attitude.AttitudeConfig
  # Variant 6 of `biped ins-bench` (I8 plus an online gyro bias, beyond the paper): the
  # choice of one rule over the bench's drift sweep (the walking sway and the robot's own
  # walk, Gauss-Markov and random-walk drift from 1x to 10x the configured gyro's): the
  # lowest worst-case tilt RMS, on tune seeds other than the reported ones
  # (configs/ins_bench.yaml, `shipped`). Reported: < 0.5 deg at every profile and level
  # (worst 0.498, robot_walk at 10x random-walk drift). I8 as printed (online_bias_gain 0)
  # stands at |b| (1/k_v + tau) under a residual gyro bias b: the robot's earlier choice,
  # k_v 0.5 /s, tau 2 s, was the best at 1x drift (0.25 deg against 0.38 on the robot's
  # 17 s episodes) and 1.77 deg at 10x. Policies trained before this change were trained on
  # that chain; their run cards say so, and `biped evaluate` notes the difference.
  bias_compensation: true       # I3
  cross_axis_correction: true   # I4
  vertical_correction: true     # I8
  vertical_window_s: 1.0        # I8 q-bar: first-order low-pass time constant (s), body frame,
                                #   carried with the integrated rotation (a world-frame average)
  vertical_gain: 1.0            # I8 k_v (1/s); tilt error under a gyro bias b ~ b (1/k_v + tau)
  online_bias_gain: 0.3         # k_b (1/s^2), beyond the paper (Mahony-style integral of the I8
                                #   residual into a gyro bias); 0 = the paper as printed
  online_bias_limit: 0.05       # clamp of the online bias estimate (rad/s)
  heading_gain: 0.5             # I9 k_h (1/s), only when a trusted heading is passed
