# Several of the paper's disturbances at once (SPEC intro): a support surface unlike the
# model (tiles both tilted and stepped), an unmodelled push and a simplified planning model
# (torso mass, CoM and inertia errors). Each part is at about half its own severe level.
name: combined
scenarios:
  - name: combined_severe
    level: severe                # tuned paper: 5/12 falls (suite.yaml, SEVERE RECALIBRATION)
    description: "tiles 2.19 deg / 3.1 mm + 112.5 N push + 6.25 kg, 3.1 cm, 31 % torso error"
    episodes: 6
    families:
      - family: tiles
        max_tilt_deg: 2.1875
        max_step_m: 0.003125
      - family: push
        force_n: 112.5
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
      - family: mass_errors
        added_mass_kg: 6.25
        com_offset_m: 0.03125
        inertia_fraction: 0.3125
