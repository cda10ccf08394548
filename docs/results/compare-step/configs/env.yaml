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
reward:                    # weight of each term (envs/rewards.py); reward = sum of them.
                           # Costs are bounded in [-1, 0] and their weights sum to 0.9 < alive:
                           # a tick standing is always worth more than falling.
  alive: 1.0
  progress: 10.0           # per step on plan
  upright: 0.1
  mutual_force: 0.3        # the paper's double-support objective: mutual force along l,
  twist: 0.1               #   twist about l,
  moment_n: 0.1            #   moment about n
  rocking: 0.05
  slip: 0.1
  action: 0.1
  smoothness: 0.05
  fall: 100.0
  capture: 0.0             # true DCM against the plan's (issue 22): off
reward_scales:             # where each saturating cost reaches u = 1 (envs/rewards.py)
  tilt_rad: 0.05
  mutual_force_share: 0.1  # of the body weight
  twist_nm: 4.0            # the paper's ~2 N·m at u = 0.5 (2 N·m, the first reward's,
  moment_n_nm: 4.0         #   saturated a residual that doubled them)
  rocking_deg: 1.0
  slip_m: 0.001
  capture_m: 0.05          # m of DCM error
residual: null             # one action unit; null = corrector.yaml's residual section
episode_figures: true      # grade the episode as run_episode does (info at its end)
render_width: 320
render_height: 240
