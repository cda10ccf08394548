# The training distribution of BipedWalk-v0 (schema: envs/distribution.py). Each episode draws
# an entry by weight and a magnitude factor uniformly in its scale range; layouts, directions
# and times come from the episode's seed. The magnitudes are each family's severe level
# (configs/scenarios/*.yaml, calibrated so that paper mode falls in 1/3-2/3 of the episodes);
# factors up to 1.25 cover a little beyond it, factors from 0 the easy cases, so a policy
# sees every magnitude between nominal and past severe. Evaluation seeds (0-5 and the
# validation suite's 5000+) are never drawn here on purpose: episode seeds are hashed from
# the env's seed, and evaluation pins its own.
name: training
description: "every family of the paper's list, 0 to 1.25 x its severe level, and combinations"
entries:
  - weight: 0.5
    scenario: {name: flat, families: []}
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: tilted_tiles
      families: [{family: tiles, max_tilt_deg: 4.375}]
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: stepped_tiles
      families: [{family: tiles, max_step_m: 0.00825}]
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: heightfield
      families: [{family: heightfield, amplitude_m: 0.012}]
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: push
      families: [{family: push, force_n: 148.5, duration_s: 0.1, start_window_s: [3.0, 12.0]}]
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: mass_errors
      families:
        - {family: mass_errors, added_mass_kg: 12.0, com_offset_m: 0.08, inertia_fraction: 0.6}
  - weight: 0.5
    scale: [0.0, 1.25]
    scenario:
      name: drive_errors
      families: [{family: drive_errors, servo_lag_s: 0.115, kp_scale: 1.0, spread_fraction: 0.1}]
  - weight: 1.0
    scale: [0.0, 1.25]
    scenario:
      name: landing_errors
      families:
        - {family: landing_errors, position_m: 0.0135, height_m: 0.00525, tilt_deg: 2.625, yaw_deg: 2.625}
  - weight: 1.5
    scale: [0.0, 1.25]
    scenario:
      name: combined
      families:
        - {family: tiles, max_tilt_deg: 2.1875, max_step_m: 0.003125}
        - {family: push, force_n: 112.5, duration_s: 0.1, start_window_s: [3.0, 12.0]}
        - {family: mass_errors, added_mass_kg: 6.25, com_offset_m: 0.03125, inertia_fraction: 0.3125}
