# How large one action unit of the hybrid residual should be, and the learning rate with it.
#   biped sweep --config configs/sweep/residual_scale.yaml --out runs/sweep-residual_scale
# The translation unit takes a grid around the shipped 3 mm (the rotation unit stays at
# corrector.yaml's 0.015 rad); the learning rate is drawn log-uniformly, twice (search.samples),
# each draw crossed with the grid: 3 x 2 configurations x 3 seeds = 18 trials of 200k steps,
# 2 env workers and 2 CPUs each (one at a time on 2 cores; a Ray cluster with --address
# runs as many side by side as its CPUs allow).
name: residual_scale
description: "hybrid: action unit (2, 3, 4.5 mm) x 2 learning-rate draws (loguniform 1e-4..1e-3), 3 seeds x 200k steps"
train: {hybrid: train/hybrid.yaml}
seeds: [0, 1, 2]
timesteps: 200000
overrides:
  validation: {suite: scenarios/validation.yaml, episodes: 1, every_steps: 50000}
  checkpoint_every_steps: 50000
parameters:
  env.residual.max_translation: {grid: [0.002, 0.003, 0.0045]}
  ppo.learning_rate: {loguniform: [1.0e-4, 1.0e-3]}
search: {samples: 2, seed: 0}  # two learning-rate draws, each crossed with the grid
resources: {cpu: 2}
max_concurrent: null
analytic: [paper, kajita]
reference: paper
evaluation:
  suite: scenarios/severe.yaml
  episodes: 2
  bootstrap_reps: 2000
jobs: 2
