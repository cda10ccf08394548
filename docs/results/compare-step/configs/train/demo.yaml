# The demo's training run (biped demo, step 4): the whole PPO machinery in ~30 s; 4096 steps
# learn nothing. configs/train/hybrid.yaml is the real configuration.
mode: hybrid
timesteps: 4096
n_envs: 2
ppo: {n_steps: 512, batch_size: 256, n_epochs: 2}
validation: null
checkpoint_every_steps: 2048
