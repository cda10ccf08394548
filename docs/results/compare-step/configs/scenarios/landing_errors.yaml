# Landing errors (SPEC D: landing is never exact): each landing foot is off its planned pose
# by an offset the plan and the corrector do not know.
name: landing_errors
scenarios:
  - name: landing_errors_mild
    level: mild
    episodes: 6
    families:
      - family: landing_errors
        position_m: 0.0015
        height_m: 0.0005
        tilt_deg: 0.25
        yaw_deg: 0.25
  - name: landing_errors_hard
    level: hard
    episodes: 6
    families:
      - family: landing_errors
        position_m: 0.0025
        height_m: 0.001
        tilt_deg: 0.5
        yaw_deg: 0.5
  - name: landing_errors_severe
    level: severe                # tuned paper: 9/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: landing_errors
        position_m: 0.0135
        height_m: 0.00525
        tilt_deg: 2.625
        yaw_deg: 2.625
