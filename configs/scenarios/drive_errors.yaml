# Drives of limited dynamic accuracy (SPEC intro): first-order servo lag and kp gain error.
name: drive_errors
scenarios:
  - name: drive_errors_mild
    level: mild
    episodes: 6
    families:
      - family: drive_errors
        servo_lag_s: 0.05
        kp_scale: 0.8
        spread_fraction: 0.1
  - name: drive_errors_hard
    level: hard
    episodes: 6
    families:
      - family: drive_errors
        servo_lag_s: 0.08
        kp_scale: 0.8
        spread_fraction: 0.1
