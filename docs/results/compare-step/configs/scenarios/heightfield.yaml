# Support surface unlike the model (SPEC intro): smooth random bumps, peak |height| amplitude_m.
name: heightfield
scenarios:
  - name: heightfield_mild
    level: mild
    episodes: 6
    families:
      - family: heightfield
        amplitude_m: 0.001
  - name: heightfield_hard
    level: hard
    episodes: 6
    families:
      - family: heightfield
        amplitude_m: 0.002
  - name: heightfield_severe
    level: severe                # tuned paper: 6/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: heightfield
        amplitude_m: 0.012
