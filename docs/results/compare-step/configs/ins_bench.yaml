# `biped ins-bench`: the paper's debugging stand (SPEC I5) in software. Embedded defaults
# live in training/tools/ins_stand/config.py; this file sets the bench's profiles and tuned gains.
# `--config FILE` merges another YAML file over this one (mappings key by key).
#
# Stand: R_dat = Rz(q1) Ry(-q2) Rz(q3) Rx(-pi/2); the platform is level at
# q = (0, 90, -90) deg. q1 turns the platform about world z (heading); q2 and q3 tilt it
# about two horizontal axes (roll and pitch of the platform). Angles in degrees here.

sample_hz: 100.0
motion_seconds: 60.0   # per profile, after the rest period (--seconds overrides)
rest_s: 4.0            # at rest at the start: I3 bias calibration, then I6 initial set
seed: 0
tune_seeds: [1000, 1001, 1002, 1003, 1004]   # --tune runs on these, not the reported seeds

imu_calibration:
  bias_window: 400     # I3 n: the whole 4 s rest at 100 Hz

# Gains: `biped ins-bench --tune` (training/tools/ins_stand/tune.py) over the whole drift sweep
# below: both its profiles (the walking sway and the robot's own walk, robot_walk) at every
# drift level, on the tune_seeds (not the reported drift_sweep.seeds; for robot_walk a seed
# also picks the walked episodes). One rule for every filter and for the shipped chain:
# lowest worst-case (over every profile and level) seed-mean tilt RMS; among the points
# within 5% of it, the smallest worst-case |heading drift| (to 0.1 deg/min). Grid results
# (154 points x 60 runs; worst-case tilt RMS deg, worst-case |heading drift| deg/min; every
# filter's tilt worst case is on robot_walk at 10x drift, the heading worst case is walking
# rw_10x, where the z gyro's own drift gives ~17.8 for every filter):
#   paper I8 (k_v, tau): 1.0, 0.5 -> 0.829, 17.8 (2.0/1.0: 0.830; 2.0/0.5, the bench's
#     choice before robot_walk: 0.834; 0.5/1.0: 1.338; 0.5/2.0, the robot's: 1.718, though
#     0.284 at robot_walk/gm_1x)
#   online bias (k_v, tau, k_b): 1.0, 1.0, 0.3 -> 0.530, 17.9 (2.0/2.0/1.0: 0.544;
#     0.5/0.5/0.3: 0.552; 1.0/0.5/0.3: 0.554; 1.0/1.0/1.0, the choice before robot_walk:
#     0.830, 0.795 at robot_walk/gm_1x; 0.5/2.0/0.1: 0.813; 0.5/2.0/0.03: 1.156). No point
#     of any grid is under 0.5 on robot_walk at 10x drift: this one is the lowest there
#     (gm_10x 0.527, rw_10x 0.530); at 1x the lowest is 0.251 (0.25/1.0/0.03).
#   Mahony (k_P, k_I): 0.3, 0.3 -> 0.576, 87.1 (0.3/0.1: 0.614, 34.6; 0.1/0.3: 0.621)
#   Madgwick (beta): 0.03 -> 1.296, 17.8 (0.1: 1.827; 0.01: 2.658)
#   shipped: variant 6 (0.530 against variant 4's 0.829): I8 as printed cannot hold the
#     sweep, its standing tilt grows with the drift, ~|b| (1/k_v + tau).
# On the reported seeds (README, INS table) variant 6 stays under 0.5 deg at every profile
# and level (worst 0.498, robot_walk/rw_10x) and beats the best ahrs filter everywhere but
# walking at 10x drift (0.356 / 0.364 against Mahony's 0.355 / 0.359).
paper:                      # variants 4 and 4': I8 as printed (proportional only)
  vertical_gain: 1.0        # k_v (1/s) of I8
  vertical_window_s: 0.5    # tau (s) of the I8 long-time average
online_bias:                # variant 6: I8 plus the online bias (beyond the paper)
  vertical_gain: 1.0
  vertical_window_s: 1.0
  online_bias_gain: 0.3     # k_b (1/s^2)
# The rule's choice over the whole sweep (printed as "shipped" by the bench), which the robot
# ships too (configs/estimation.yaml, the same gains; a test binds the two). The trade: the
# robot's earlier chain, I8 as printed with k_v 0.5, tau 2 s, was better at the robot's own
# drift (on the robot's 17 s episodes 0.25 against 0.38 deg) and fails from 3x drift on
# (1.77 deg at robot_walk/rw_10x); tests/test_ins_bench.py re-measures both. The robot's
# walk is recorded with the shipped chain in its loop: with variant 6 there, robot_walk's
# 10x cells read 0.500 / 0.501 on the reported seeds (0.497 / 0.498 on the walk recorded
# with the earlier chain). The robot's I3 averages its 1 s of standing calibration, this
# bench's the 4 s rest.
shipped: paper_online_bias
mahony:
  k_p: 0.3
  k_i: 0.3
madgwick:
  gain: 0.03

tuning:  # grids of --tune (every point runs at every drift_sweep level, on tune_seeds)
  paper_vertical_gain: [0.2, 0.5, 1.0, 2.0, 4.0]
  paper_vertical_window_s: [0.1, 0.25, 0.5, 1.0, 2.0]
  online_vertical_gain: [0.25, 0.5, 1.0, 2.0]
  online_vertical_window_s: [0.5, 1.0, 2.0, 4.0]
  online_bias_gain: [0.01, 0.03, 0.1, 0.3, 1.0, 3.0]
  mahony_k_p: [0.03, 0.1, 0.3, 1.0]
  mahony_k_i: [0.0, 0.01, 0.03, 0.1, 0.3, 1.0, 3.0]
  madgwick_gain: [0.001, 0.003, 0.01, 0.03, 0.1]

# `--sweep`: the walking profile at each gyro drift level below, every variant, mean over
# `seeds` (reported; disjoint from tune_seeds). A level replaces only the gyro drift of
# configs/sensors.yaml (bias, scale, noise, I4 error, accelerometer errors all kept).
# drift_rate_rw is the drive (rad/s/sqrt(s)); 1-sigma drift per axis after t seconds:
# Gauss-Markov rw*sqrt(tau/2 (1 - exp(-2t/tau))), random walk rw*sqrt(t). At the end of a
# 64 s run (4 s rest + 60 s): gm_1x 7.2e-4 rad/s (0.04 deg/s, configs/sensors.yaml's own),
# gm_10x 7.2e-3 (0.41 deg/s); rw_1x 9.6e-4 (0.06 deg/s), rw_3x 2.9e-3 (0.16 deg/s, about
# the issue's "0.2 deg/s over two minutes"), rw_10x 9.6e-3 (0.55 deg/s).
drift_sweep:
  profiles: [walking, robot_walk]   # every profile at every level
  motion_seconds: null   # null: each profile's (the bench's motion_seconds)
  seeds: [0, 1, 2, 3, 4]
  levels:
    gm_1x: {model: gauss_markov, drift_rate_rw: 1.2e-4, drift_tau_s: 100.0}
    gm_3x: {model: gauss_markov, drift_rate_rw: 3.6e-4, drift_tau_s: 100.0}
    gm_10x: {model: gauss_markov, drift_rate_rw: 1.2e-3, drift_tau_s: 100.0}
    rw_1x: {model: random_walk, drift_rate_rw: 1.2e-4}
    rw_3x: {model: random_walk, drift_rate_rw: 3.6e-4}
    rw_10x: {model: random_walk, drift_rate_rw: 1.2e-3}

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

  robot_walk:
    # The robot's own simulated walk (training/tools/ins_stand/robot_walk.py): paper mode, the
    # shipped controller and estimators in the loop; the true torso rate, specific force
    # (IMU site, tick means) and orientation of every 100 Hz tick, replayed through the
    # bench's sensor models. The episodes walk back to back (the next one turned to the
    # heading the last one ended at, a 1 s standing bridge closing the ~0.1-0.2 deg tilt
    # difference of the two standing poses) until the profile's 60 s are filled: flat,
    # push_hard, tilted_tiles_hard (16.9 s each) and the first 6.3 s of heightfield_hard.
    # The rest is the robot standing still for rest_s before its first step. A bench seed
    # walks the episodes of that seed (reported 0-4, tuning 1000-1004: different walks).
    kind: robot_walk
    description: the robot's own walk (paper mode), four scenarios back to back
    mode: paper
    suite: scenarios/suite.yaml
    scenarios: [flat, push_hard, tilted_tiles_hard, heightfield_hard]
    episode_seconds: null  # null: the whole plan (16.9 s)
    bridge_s: 1.0
