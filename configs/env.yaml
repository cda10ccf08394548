# The Gymnasium env BipedWalk-v0 (envs/walk_env.py; schema envs/env_config.py EnvConfig).
# gymnasium.make("BipedWalk-v0", mode="paper", ...) overrides any field below.
mode: hybrid               # paper | learned | hybrid | open-loop | kajita
config_dir: null           # robot/gait/sensor/estimator/corrector files; null = this directory
ideal_sensors: false       # true: every sensor error off (baselines, tests)
disturbances: disturbances/training.yaml   # relative to config_dir; null = flat ground
observation:
  # default: the card's R_n, foot wrenches, k_н; optional: phase, support, body_rate,
  # analytic_correction, last_action, sensor_health (envs/observations.py)
  groups: [attitude, foot_wrenches, loading]
reward:                    # weight of each term (envs/rewards.py); reward = sum of them
  alive: 1.0
  progress: 10.0
  upright: 0.5
  mutual_force: 0.5
  twist: 0.1
  moment_n: 0.1
  rocking: 0.1
  slip: 0.5
  action: 0.1
  smoothness: 0.5
  fall: 100.0
residual: null             # one action unit; null = corrector.yaml's residual section
episode_figures: true      # grade the episode as run_episode does (info at its end)
render_width: 320
render_height: 240
