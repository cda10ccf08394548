# VALIDATION suite: for model selection during training ONLY (choosing checkpoints and
# hyper-parameters). Never report it as a result and never train on its seeds: results are
# measured on suite.yaml / severe.yaml (seeds 0-5) and on held-out scenarios and seeds that
# are not in the repository.
#
# The same families as the evaluation suites at mild-, hard- and severe-like magnitudes (the
# severe-like ones moved with the severe recalibration on the tuned paper corrector, by the
# same factor per family, suite.yaml)
# (near each level's, deliberately not equal to them, so that selection does not favour a
# policy tuned to the exact evaluation magnitudes; a little below severe where the fall
# rate grows slowly with magnitude, a little above it for pushes and drives, where paper
# mode's falls jump from none to most within 10 %), with seeds 5000-5003 or 5000-5005 (disjoint from the
# evaluation seeds 0-5: other tile layouts, bumps, push times and directions, error signs,
# sensor errors), 4 episodes each, 6 (5000-5005) at the severe level, where model selection
# is decided (issue 22, item 6). tests/test_scenarios.py checks that the seeds are
# disjoint from every other shipped scenario file.
name: validation
description: "model selection only: families at mild/hard/severe-like magnitudes, seeds 5000+"
scenarios:
  - name: val_flat
    level: nominal
    episodes: 4
    first_seed: 5000
    families: []
  - name: val_tilted_tiles_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: tiles
        max_tilt_deg: 0.6
  - name: val_tilted_tiles_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: tiles
        max_tilt_deg: 1.0
  - name: val_tilted_tiles_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: tiles
        max_tilt_deg: 4.0625
  - name: val_stepped_tiles_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: tiles
        max_step_m: 0.0012
  - name: val_stepped_tiles_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: tiles
        max_step_m: 0.0025
  - name: val_stepped_tiles_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: tiles
        max_step_m: 0.0075
  - name: val_heightfield_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: heightfield
        amplitude_m: 0.0012
  - name: val_heightfield_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: heightfield
        amplitude_m: 0.0025
  - name: val_heightfield_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: heightfield
        amplitude_m: 0.01125
  - name: val_push_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: push
        force_n: 70.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
  - name: val_push_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: push
        force_n: 110.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
  - name: val_push_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: push
        force_n: 154.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
  - name: val_mass_errors_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: mass_errors
        added_mass_kg: 2.5
        com_offset_m: 0.015
        inertia_fraction: 0.12
  - name: val_mass_errors_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: mass_errors
        added_mass_kg: 7.0
        com_offset_m: 0.04
        inertia_fraction: 0.35
  - name: val_mass_errors_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: mass_errors
        added_mass_kg: 11.0
        com_offset_m: 0.07
        inertia_fraction: 0.55
  - name: val_drive_errors_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: drive_errors
        servo_lag_s: 0.04
        kp_scale: 0.85
        spread_fraction: 0.1
  - name: val_drive_errors_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: drive_errors
        servo_lag_s: 0.075
        kp_scale: 0.85
        spread_fraction: 0.1
  - name: val_drive_errors_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: drive_errors
        servo_lag_s: 0.12
        kp_scale: 1.0
        spread_fraction: 0.1
  - name: val_landing_errors_mild
    level: mild
    episodes: 4
    first_seed: 5000
    families:
      - family: landing_errors
        position_m: 0.00175
        height_m: 0.0006
        tilt_deg: 0.3
        yaw_deg: 0.3
  - name: val_landing_errors_hard
    level: hard
    episodes: 4
    first_seed: 5000
    families:
      - family: landing_errors
        position_m: 0.003
        height_m: 0.0012
        tilt_deg: 0.6
        yaw_deg: 0.6
  - name: val_landing_errors_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: landing_errors
        position_m: 0.01275
        height_m: 0.004875
        tilt_deg: 2.4
        yaw_deg: 2.4
  - name: val_combined_severe
    level: severe
    episodes: 6
    first_seed: 5000
    families:
      - family: tiles
        max_tilt_deg: 2.0
        max_step_m: 0.0028125
      - family: push
        force_n: 106.25
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
      - family: mass_errors
        added_mass_kg: 5.625
        com_offset_m: 0.028125
        inertia_fraction: 0.275
