# Support surface unlike the model (SPEC intro): box tiles tilted up to max_tilt_deg.
name: tilted_tiles
scenarios:
  - name: tilted_tiles_mild
    level: mild
    episodes: 6
    families:
      - family: tiles
        max_tilt_deg: 0.5
  - name: tilted_tiles_hard
    level: hard
    episodes: 6
    families:
      - family: tiles
        max_tilt_deg: 0.875
  - name: tilted_tiles_severe
    level: severe                # tuned paper: 5/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: tiles
        max_tilt_deg: 4.375
