# Simplified planning model (SPEC intro): the torso's mass, CoM and inertia differ from the
# model the plan and the IK use.
name: mass_errors
scenarios:
  - name: mass_errors_mild
    level: mild
    episodes: 6
    families:
      - family: mass_errors
        added_mass_kg: 2.0
        com_offset_m: 0.01
        inertia_fraction: 0.1
  - name: mass_errors_hard
    level: hard
    episodes: 6
    families:
      - family: mass_errors
        added_mass_kg: 8.0
        com_offset_m: 0.05
        inertia_fraction: 0.4
  - name: mass_errors_severe
    level: severe                # tuned paper: 5/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: mass_errors
        added_mass_kg: 12.0
        com_offset_m: 0.08
        inertia_fraction: 0.6
