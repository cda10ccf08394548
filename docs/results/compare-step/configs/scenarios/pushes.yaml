# Unmodelled forces (SPEC intro): one horizontal push on the torso, random direction, at a
# random time while walking (the walk steps from 1 s to about 15 s).
name: pushes
scenarios:
  - name: push_mild
    level: mild
    episodes: 6
    families:
      - family: push
        force_n: 60.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
  - name: push_hard
    level: hard
    episodes: 6
    families:
      - family: push
        force_n: 120.0
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
  - name: push_severe
    level: severe                # tuned paper: 7/12 falls (suite.yaml, SEVERE RECALIBRATION)
    episodes: 6
    families:
      - family: push
        force_n: 148.5
        duration_s: 0.1
        start_window_s: [3.0, 12.0]
