# The quick comparison (<= 10 minutes on 2 cores): the whole pipeline on a tiny budget.
#   biped compare --config configs/compare/quick.yaml --out runs/compare-quick
# Two seeds x 8k steps cannot learn anything: this checks the machinery and shows the
# report's form; configs/compare/full.yaml is the experiment.
name: quick
description: "hybrid and learned-only, 2 seeds x 8k steps; paper, kajita, open loop; 4 severe scenarios x 2 episodes"
seeds: [0, 1]
timesteps: 8192
arms:
  - name: hybrid
    train: train/hybrid.yaml
    overrides: {validation: {suite: scenarios/validation.yaml, only: [val_flat, val_push_severe], episodes: 1, every_steps: 4096}, checkpoint_every_steps: 4096}
  - name: learned
    train: train/learned.yaml
    overrides: {validation: {suite: scenarios/validation.yaml, only: [val_flat, val_push_severe], episodes: 1, every_steps: 4096}, checkpoint_every_steps: 4096}
analytic: [paper, kajita, open-loop]
reference: paper
evaluation:
  suite: scenarios/severe.yaml
  only: [flat, tilted_tiles_severe, push_severe, landing_errors_severe]
  episodes: 2
  bootstrap_reps: 1000
jobs: 2
