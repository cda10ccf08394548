# Hybrid with the paper's double-support objective made to teach (training/train_config.py).
#   biped train --config configs/train/hybrid_ds.yaml --seed 0 --out runs/hybrid_ds-0
# Why: the first hybrid runs (configs/train/hybrid.yaml, 400k steps) drifted to a constant
# residual of ~0.2 units that left flat ground worse on every double-support figure than
# paper (mutual force 43 vs 30 N RMS, twist 5.5 vs 2.1 N·m, moment about n 4.0 vs 2.0 N·m).
# There twist and moment costs sit at u ~ 2.7 and 2 of their 2 N·m scales, where
# sat(u) = -(1 - exp(-u^2)) has no slope left, and a 0.2-unit bias cost 0.002 a tick. So:
# twist and moment scales 4 N·m (the paper's ~2 N·m at u = 0.5, the steep part), the
# double-support weights and the action cost up, upright and smoothness down; the costs'
# weights still sum to 0.9 < alive (a tick standing is always worth more than falling).
mode: hybrid
env:
  disturbances: disturbances/training.yaml
  reward:
    alive: 1.0
    progress: 10.0
    upright: 0.1
    mutual_force: 0.3
    twist: 0.1
    moment_n: 0.1
    rocking: 0.05
    slip: 0.1
    action: 0.1
    smoothness: 0.05
    fall: 100.0
  reward_scales:
    tilt_rad: 0.05
    mutual_force_share: 0.1
    twist_nm: 4.0
    moment_n_nm: 4.0
    rocking_deg: 1.0
    slip_m: 0.001
timesteps: 1000000
n_envs: 2
start_method: forkserver
torch_threads: 1
ppo:
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
policy:
  pi: [128, 128]
  vf: [128, 128]
  activation: tanh
  log_std_init: -2.0
  zero_init_action: true
normalize: {obs: true, reward: true, clip_obs: 10.0}
validation:
  suite: scenarios/validation.yaml
  episodes: 1
  every_steps: 100000
checkpoint_every_steps: 50000
