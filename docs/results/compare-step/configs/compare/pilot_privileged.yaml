# Pilot of the asymmetric critic (issue 22, items 1 and 7): plain hybrid against hybrid whose
# critic also reads the privileged truth groups (envs/privileged.py: CoM and its velocity
# against the plan, the DCM against each sole, loads, tilt, the push, sole errors); the actor
# of both reads the same 20 numbers. foot group, 2 seeds x 1M steps, 8 robots over 2 workers
# (rollouts of 1024 steps, as hybrid.yaml's), validation on the severe scenarios, 2 episodes
# each every 100k steps; evaluated on the hard and severe levels against paper.
#   biped compare --config configs/compare/pilot_privileged.yaml --out docs/results/pilot-privileged [--resume]
# Early signals (the report's learning curves, metrics.csv's action_std): validation still
# rising after 200k steps, the exploration std, falls against paper on the severe level.
name: pilot_privileged
description: "hybrid vs hybrid with a privileged critic, 2 seeds x 1M steps; paper; hard and severe levels"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid
    train: train/hybrid.yaml
    overrides: &common
      n_envs: 8
      workers: 2
      ppo: {n_steps: 128, batch_size: 256, n_epochs: 5, learning_rate: 3.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
      validation:
        suite: scenarios/validation.yaml
        only: [val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 2
        every_steps: 100000
  - name: hybrid_privileged
    train: train/hybrid.yaml
    overrides:
      <<: *common
      env:
        disturbances: disturbances/training.yaml
        observation:
          privileged: [com_error, capture_point, contact_forces, torso_tilt, push, feet]
analytic: [paper]
reference: paper
evaluation:
  suite: scenarios/suite.yaml
  only: [tilted_tiles_hard, stepped_tiles_hard, heightfield_hard, push_hard,
         mass_errors_hard, drive_errors_hard, landing_errors_hard,
         tilted_tiles_severe, stepped_tiles_severe, heightfield_severe, push_severe,
         mass_errors_severe, drive_errors_severe, landing_errors_severe, combined_severe]
  bootstrap_reps: 2000
jobs: 2
