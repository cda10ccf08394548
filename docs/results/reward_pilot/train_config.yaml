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
timesteps: 400000
n_envs: 2
start_method: forkserver
torch_threads: 1
ppo:
  n_steps: 512
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
policy:
  pi:
  - 128
  - 128
  vf:
  - 128
  - 128
  activation: tanh
  log_std_init: -2.0
  zero_init_action: true
normalize:
  obs: true
  reward: true
  clip_obs: 10.0
validation:
  suite: scenarios/validation.yaml
  only:
  - val_flat
  - val_tilted_tiles_severe
  - val_stepped_tiles_severe
  - val_heightfield_severe
  - val_push_severe
  - val_mass_errors_severe
  - val_drive_errors_severe
  - val_landing_errors_severe
  - val_combined_severe
  episodes: 1
  every_steps: 50000
checkpoint_every_steps: 50000
