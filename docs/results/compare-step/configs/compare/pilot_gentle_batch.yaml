# The step pilot's third stage (issue 22, item 7): the one recipe whose validation still rose
# after 200k steps in configs/compare/pilot_gentle.yaml, hybrid over the capture-point
# stepper (hybrid_base: paper-step; action groups foot, step, com) with the critic's warm-up
# (100k steps), a gentle exploration (std e^-3, the CoM group e^-4) and large conservative
# updates (8,192 steps a rollout, lr 1e-4, target KL 0.02). Its seed-0 run began under
# pilot_gentle.yaml (the same config; moved here at its 606k checkpoint with that
# experiment's config snapshot); the gentle arm with PPO's small updates stopped there at
# 750k (validation 1.39 at 100k, 0.57 at 700k: the pilot said no, so no more CPU on it).
# 2 seeds x 1M steps, 8 robots over 2 workers, validation on the severe scenarios every 100k
# steps; evaluated on the hard and severe levels against paper and paper-step.
#   biped compare --config configs/compare/pilot_gentle_batch.yaml --out docs/results/pilot-gentle-batch --resume
# Early signal wanted: validation still rising after 200k steps on both seeds, and fewer
# severe falls than paper-step. Only then the 5-seed experiment (item 8).
# Read (a record, not to resume): seed 0 rose to 1.45 at 606k-705k and fell back to 1.25 at
# 1M; on the 48 severe validation episodes its best falls 16 times, paper-step 16
# (docs/results/pilot-gentle-batch/validation48/): it ties. Seed 1 stopped at 205k.
name: pilot_gentle_batch
description: "hybrid over paper-step: critic warm-up, gentle exploration and large conservative updates; 2 seeds x 1M steps"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step_gentle_batch
    train: train/hybrid.yaml
    overrides:
      n_envs: 8
      workers: 2
      ppo: {n_steps: 1024, batch_size: 2048, n_epochs: 5, learning_rate: 1.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5,
            target_kl: 0.02}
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
