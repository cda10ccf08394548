# Support surface unlike the model (SPEC intro): level tiles at random heights (± max_step_m).
name: stepped_tiles
scenarios:
  - name: stepped_tiles_mild
    level: mild
    episodes: 6
    families:
      - family: tiles
        max_step_m: 0.001
  - name: stepped_tiles_hard
    level: hard
    episodes: 6
    families:
      - family: tiles
        max_step_m: 0.002
  - name: stepped_tiles_severe
    level: severe                # tuned paper: 7/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: tiles
        max_step_m: 0.00825
