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
  bias_window: 200                          # I3 n: 2 s of at-rest samples at 100 Hz

attitude:  # estimation.attitude.AttitudeConfig
  # The robot's own walk decides (the env's observations and the paper's stabiliser use
  # these): I8 as printed, k_v 0.5 /s, tau 2 s. `biped ins-bench --sweep --tune` picks
  # variant 6 (I8 + online bias, k_v 1, tau 1 s, k_b 1) for the bench's walking sway over
  # its drift sweep (configs/ins_bench.yaml `shipped`), but on the robot's own walk (paper
  # mode; flat, push_hard, tilted_tiles_hard; seeds 0-1; R_n against the simulator's torso)
  # it gives a tilt error RMS of 0.58 deg (max 1.27) against 0.25 deg (max 0.52) for these
  # gains, and the bench-tuned paper gains (k_v 2, tau 0.5) 0.78 deg: the robot's walking
  # accelerations reach I8 through the accelerometer, and a shorter average or a larger
  # k_v follows them. A small online bias (k_b 0.05) changes nothing here (0.25 deg); the
  # 17 s episodes stay within the drift the proportional I8 holds. Checked by the slow test
  # tests/test_ins_bench.py::test_robot_walk_decides_the_shipped_attitude_gains.
  bias_compensation: true       # I3
  cross_axis_correction: true   # I4
  vertical_correction: true     # I8
  vertical_window_s: 2.0        # I8 q-bar: first-order low-pass time constant (s), body frame,
                                #   carried with the integrated rotation (a world-frame average)
  vertical_gain: 0.5            # I8 k_v (1/s); tilt error under a gyro bias b ~ b (1/k_v + tau)
  online_bias_gain: 0.0         # k_b (1/s^2), beyond the paper (Mahony-style integral of the I8
                                #   residual into a gyro bias); 0 = the paper as printed
  online_bias_limit: 0.05       # clamp of the online bias estimate (rad/s)
  heading_gain: 0.5             # I9 k_h (1/s), only when a trusted heading is passed
