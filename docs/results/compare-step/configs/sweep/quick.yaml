# The quick sweep: the whole machinery on a tiny budget (not timed here).
#   biped sweep --config configs/sweep/quick.yaml --out runs/sweep-quick
# Two residual scales x one seed x 4k steps learn nothing: this checks the trials, the
# resume and the report; configs/sweep/residual_scale.yaml is an experiment.
name: quick
description: "hybrid, 1 seed x 4k steps, two action units (2 and 4 mm); paper; 2 severe scenarios x 1 episode"
train: {hybrid: train/hybrid.yaml}
seeds: [0]
timesteps: 4096
overrides:                   # whole top-level fields of every trial's training config
  n_envs: 1                  # one env worker per trial: two trials side by side on 2 cores
  ppo: {n_steps: 1024, batch_size: 256, n_epochs: 5, learning_rate: 3.0e-4}
  validation: {suite: scenarios/validation.yaml, only: [val_flat], episodes: 1, every_steps: 2048}
  checkpoint_every_steps: 2048
parameters:                  # dotted paths into the training config
  env.residual.max_translation: {grid: [0.002, 0.004]}
resources: {cpu: 1}          # per trial (n_envs workers need n_envs CPUs)
analytic: [paper]
reference: paper
evaluation:
  suite: scenarios/severe.yaml
  only: [flat, push_severe]
  episodes: 1
  bootstrap_reps: 200
jobs: 1
