# The fast layout given the plain hybrid's training time (issue 9): the layout experiment's
# batched arm (16 robots over 2 workers x 64 steps) trained for 800k steps, about the wall
# time of the plain hybrid's 400k (2 SubprocVecEnv robots x 512), on the same validation
# and evaluation; the analytic modes' episodes are the variants experiment's, copied (same
# configs, same bits). Compare with docs/results/compare-layout (same evaluation episodes).
#   biped compare --config configs/compare/layout_time.yaml --out docs/results/compare-layout-time [--resume]
name: layout_time
description: "hybrid on 16 batched robots over 2 workers x 64 steps, 2 seeds x 800k steps (the plain hybrid's 400k in wall time); paper, kajita, open loop; flat, hard and severe levels"
seeds: [0, 1]
timesteps: 800000
arms:
  - name: hybrid_batched
    train: train/hybrid.yaml
    overrides:
      validation:
        suite: scenarios/validation.yaml
        only: [val_flat, val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 2
        every_steps: 100000
      n_envs: 16
      workers: 2
      ppo: {n_steps: 64, batch_size: 256, n_epochs: 5, learning_rate: 3.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
analytic: [paper, kajita, open-loop]
reference: paper
evaluation:
  suite: scenarios/suite.yaml
  only: [flat, tilted_tiles_hard, stepped_tiles_hard, heightfield_hard, push_hard,
         mass_errors_hard, drive_errors_hard, landing_errors_hard,
         tilted_tiles_severe, stepped_tiles_severe, heightfield_severe, push_severe,
         mass_errors_severe, drive_errors_severe, landing_errors_severe, combined_severe]
  bootstrap_reps: 2000
jobs: 2
