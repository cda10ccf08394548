# `biped ins-bench`: the paper's debugging stand (SPEC I5) in software. Embedded defaults
# live in training/ins_bench/config.py; this file sets the bench's profiles and tuned gains.
# `--config FILE` merges another YAML file over this one (mappings key by key).
#
# Stand: R_dat = Rz(q1) Ry(-q2) Rz(q3) Rx(-pi/2); the platform is level at
# q = (0, 90, -90) deg. q1 turns the platform about world z (heading); q2 and q3 tilt it
# about two horizontal axes (roll and pitch of the platform). Angles in degrees here.

sample_hz: 100.0
motion_seconds: 60.0   # per profile, after the rest period (--seconds overrides)
rest_s: 4.0            # at rest at the start: I3 bias calibration, then I6 initial set
seed: 0
tune_seeds: [1000, 1001, 1002, 1003, 1004]   # --tune grids average these, not seed 0

imu_calibration:
  bias_window: 400     # I3 n: the whole 4 s rest at 100 Hz

# Gains, tuned with `biped ins-bench --tune` on the walking profile, each figure the mean
# over the five tune_seeds (not the reported seed 0). One rule for every filter
# (training/ins_bench/tune.py): lowest mean tilt RMS, and among the points within 5% of it
# the smallest |heading drift| (to 0.1 deg/min). Grid results (tilt RMS deg, |heading
# drift| deg/min):
#   paper I8: k_v 0.5, tau 1 s -> 0.210, 1.27 (1.0/2: 0.210; 0.5/2: 0.232; 0.2/1: 0.307;
#     0.1/1: 0.518)
#   online bias k_b (with k_v 0.5, tau 1): 0.1 -> 0.190 (0: 0.210; 0.01: 0.198; 0.3: 0.190)
#   Mahony: k_P 0.1, k_I 0.1 -> 0.177 but 28.4 deg/min heading drift (the only point within
#     5%; k_I 0.03: 0.203, 8.1; k_I 0: 0.466, 1.3; k_P 0.3, k_I 0: 0.259, 1.3)
#   Madgwick: beta 0.01 -> 0.680 (0.003: 0.866, 0.03: 0.791, 0.1: 1.789)
paper:
  vertical_gain: 0.5        # k_v (1/s) of I8
  vertical_window_s: 1.0    # tau (s) of the I8 long-time average
  online_bias_gain: 0.1     # k_b (1/s^2), variant 6 only
mahony:
  k_p: 0.1
  k_i: 0.1
madgwick:
  gain: 0.01

tuning:
  profile: walking
  vertical_gain: [0.05, 0.1, 0.2, 0.5, 1.0]
  vertical_window_s: [0.5, 1.0, 2.0, 4.0]
  online_bias_gain: [0.001, 0.003, 0.01, 0.03, 0.1, 0.3]
  mahony_k_p: [0.01, 0.03, 0.1, 0.3, 1.0]
  mahony_k_i: [0.0, 0.001, 0.01, 0.03, 0.1]
  madgwick_gain: [0.001, 0.003, 0.01, 0.03, 0.1]

profiles:
  slow_sweeps:
    description: slow sweeps of all three stand joints (up to ~10 deg/s)
    q1:
      offset_deg: 0.0
      sines: [{amplitude: 30.0, frequency_hz: 0.03}]
    q2:
      offset_deg: 90.0
      sines: [{amplitude: 20.0, frequency_hz: 0.05, phase_deg: 30.0}]
    q3:
      offset_deg: -90.0
      sines: [{amplitude: 15.0, frequency_hz: 0.07, phase_deg: 60.0}]

  walking:
    # A biped's torso while walking at ~0.8 steps/s per side: lateral sway at the stride
    # frequency (0.8 Hz), fore-aft pitch and vertical bob at the step frequency (1.6 Hz),
    # a little yaw. Translation: lateral CoM sway +-3 cm at 0.8 Hz (0.76 m/s^2), fore-aft
    # speed ripple +-5 cm/s at 1.6 Hz (0.5 m/s^2), vertical bob +-1 cm at 1.6 Hz (1.0 m/s^2).
    description: walking-like sway, 2-3 deg at 0.8/1.6 Hz, with walking accelerations
    q1:
      offset_deg: 0.0
      sines: [{amplitude: 2.0, frequency_hz: 0.8, phase_deg: 90.0}]
    q2:
      offset_deg: 90.0
      sines: [{amplitude: 3.0, frequency_hz: 0.8}]
    q3:
      offset_deg: -90.0
      sines:
        - {amplitude: 2.0, frequency_hz: 1.6, phase_deg: 45.0}
        - {amplitude: 0.5, frequency_hz: 0.13}
    translation:
      x: [{amplitude: 0.5, frequency_hz: 1.6, phase_deg: 45.0}]
      y: [{amplitude: 0.76, frequency_hz: 0.8}]
      z: [{amplitude: 1.0, frequency_hz: 1.6}]

  turning:
    # Turning on the spot at 28 deg/s (0.49 rad/s, ~80% of omega_max = 34 deg/s) while
    # swaying: the case where the I4 cross-axis error matters (w_z large, w_x, w_y non-zero).
    description: turning on the spot at 28 deg/s (near omega_max) while swaying
    q1:
      offset_deg: 0.0
      rate_deg_s: 28.0
    q2:
      offset_deg: 90.0
      sines: [{amplitude: 3.0, frequency_hz: 0.8}]
    q3:
      offset_deg: -90.0
      sines: [{amplitude: 2.0, frequency_hz: 1.6, phase_deg: 45.0}]
    translation:
      x: [{amplitude: 0.5, frequency_hz: 1.6, phase_deg: 45.0}]
      y: [{amplitude: 0.76, frequency_hz: 0.8}]

  fast_swing:
    # Walking-like sway plus two fast swings there and back (25 deg in 0.8 s: peak
    # 98 deg/s, ~3x omega_max): the gimbal hits its stop and the rates saturate briefly.
    description: sway plus two fast 25-deg swings (peak ~98 deg/s > omega_max)
    q1:
      offset_deg: 0.0
    q2:
      offset_deg: 90.0
      sines: [{amplitude: 3.0, frequency_hz: 0.8}]
      bumps: [{amplitude_deg: 25.0, duration_s: 0.8, at_fraction: 0.3}]
    q3:
      offset_deg: -90.0
      sines: [{amplitude: 2.0, frequency_hz: 1.6, phase_deg: 45.0}]
      bumps: [{amplitude_deg: -25.0, duration_s: 0.8, at_fraction: 0.65}]
    translation:
      y: [{amplitude: 0.76, frequency_hz: 0.8}]
