# The step pilot's second stage (issue 22, item 7): hybrid over the capture-point stepper
# (hybrid_base: paper-step; action groups foot, step, com) with the two arms whose training
# return rose in configs/compare/pilot_step.yaml: the critic's warm-up (100k steps,
# training/rl/critic_warmup.py) with a gentle exploration (std e^-3, the CoM group e^-4:
# PPO's default e^-2 made 18 of 24 training episodes fall, docs/results/exploration_noise/),
# and the same with large conservative updates (8,192 steps a rollout, lr 1e-4, target KL
# 0.02). Their seed-0 runs began under pilot_step.yaml (the same configs) and moved here.
# 2 seeds x 1M steps, 8 robots over 2 workers, validation on the severe scenarios every 100k
# steps; evaluated on the hard and severe levels against paper and paper-step.
# A record, not to resume: the gentle arm stopped at its 750k checkpoint (validation 1.39 at
# 100k, 0.57 at 700k: it does not hold); the gentle-batch arm, still rising at 606k, moved
# with its seed-0 run to configs/compare/pilot_gentle_batch.yaml (docs/results/pilot-gentle-batch/).
# Early signal wanted: validation still rising after 200k steps on both seeds, and fewer
# severe falls than paper-step. Only then the 5-seed experiment (item 8).
name: pilot_gentle
description: "hybrid over paper-step: critic warm-up with gentle exploration, with and without large conservative updates; 2 seeds x 1M steps"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step_gentle
    train: train/hybrid.yaml
    overrides: &gentle
      n_envs: 8
      workers: 2
      ppo: {n_steps: 128, batch_size: 256, n_epochs: 5, learning_rate: 3.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
      env:
        hybrid_base: paper-step
        action: {groups: [foot, step, com]}
      validation:
        suite: scenarios/validation.yaml
        only: [val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 2
        every_steps: 100000
      critic_warmup_steps: 100000
      policy: {log_std_init: -3.0, log_std_init_by_group: {com: -4.0}}
  - name: hybrid_step_gentle_batch
    train: train/hybrid.yaml
    overrides:
      <<: *gentle
      ppo: {n_steps: 1024, batch_size: 2048, n_epochs: 5, learning_rate: 1.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5,
            target_kl: 0.02}
analytic: [paper, paper-step]
reference: paper-step
evaluation:
  suite: scenarios/suite.yaml
  only: [tilted_tiles_hard, stepped_tiles_hard, heightfield_hard, push_hard,
         mass_errors_hard, drive_errors_hard, landing_errors_hard,
         tilted_tiles_severe, stepped_tiles_severe, heightfield_severe, push_severe,
         mass_errors_severe, drive_errors_severe, landing_errors_severe, combined_severe]
  bootstrap_reps: 2000
jobs: 2
