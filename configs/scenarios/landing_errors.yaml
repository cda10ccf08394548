# Landing errors (SPEC D: landing is never exact): each landing foot is off its planned pose
# by an offset the plan and the corrector do not know.
name: landing_errors
scenarios:
  - name: landing_errors_mild
    level: mild
    episodes: 6
    families:
      - family: landing_errors
        position_m: 0.005
        height_m: 0.002
        tilt_deg: 1.0
        yaw_deg: 1.0
  - name: landing_errors_hard
    level: hard
    episodes: 6
    families:
      - family: landing_errors
        position_m: 0.015
        height_m: 0.006
        tilt_deg: 3.0
        yaw_deg: 3.0
