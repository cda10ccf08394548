# Several of the paper's disturbances at once (SPEC intro): a support surface unlike the
# model (tiles both tilted and stepped), an unmodelled push and a simplified planning model
# (torso mass, CoM and inertia errors). Each part is at about half its own severe level.
name: combined
scenarios:
  - name: combined_severe
    level: severe                # paper mode: 3/6 falls (suite.yaml, SEVERE CALIBRATION)
    description: "tiles 1.75 deg / 2.5 mm + 90 N push + 5 kg, 2.5 cm, 25 % torso error"
    episodes: 6
    families:
      - family: tiles
        max_tilt_deg: 1.75
        max_step_m: 0.0025
      - family: push
        force_n: 90.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
      - family: mass_errors
        added_mass_kg: 5.0
        com_offset_m: 0.025
        inertia_fraction: 0.25
