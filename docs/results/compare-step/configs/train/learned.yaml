# PPO learned-only: the policy replaces the paper's corrector (training/rl/train_config.py TrainConfig).
#   biped train --config configs/train/learned.yaml --seed 0 --out runs/learned-0
mode: learned
env:                         # BipedWalkEnv fields (configs/env.yaml is the base)
  disturbances: disturbances/training.yaml
timesteps: 1000000
n_envs: 2                    # SubprocVecEnv workers (one per core)
workers: null                # null: one process per env; w: the n_envs spread over w processes,
                             #   each stepping its robots in one call (training/rl/vec_env.py).
                             #   n_envs 8, workers 2, ppo.n_steps 128: rollouts still of 1024
                             #   steps, from 8 robots (4 a worker), faster (biped bench train);
                             #   other samples than 2 robots' 512 steps, so another run
start_method: forkserver
torch_threads: 1
ppo:                         # rl-baselines3-zoo's Humanoid-like settings, lr for the small MLP
  n_steps: 512               # per env: rollouts of 1024 steps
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
  log_std_init: -2.0         # exploration std 0.14 units (0.4 mm, 0.002 rad) at the start
  zero_init_action: true     # starts as open loop (zero correction)
normalize: {obs: true, reward: true, clip_obs: 10.0}
validation:                  # model selection only: seeds 5000+, never evaluated on
  suite: scenarios/validation.yaml
  episodes: 1
  every_steps: 100000
checkpoint_every_steps: 50000
