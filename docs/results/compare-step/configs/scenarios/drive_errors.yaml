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
  # Beyond plausible drives: with lag <= 80 ms and kp x0.6-1.5 paper mode never falls (a
  # lower kp makes it shuffle, not fall); it falls only from a lag of about 110 ms up, at
  # nominal kp (suite.yaml, SEVERE CALIBRATION).
  - name: drive_errors_severe
    level: severe                # tuned paper: 2/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: drive_errors
        servo_lag_s: 0.115
        kp_scale: 1.0
        spread_fraction: 0.1
