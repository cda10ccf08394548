# The step pilot's fifth stage (issue 22, item 7): what a step decision needs to see. The
# actor of every earlier step pilot saw R_n, the two wrenches and the planned loading only:
# not the capture-point stepper's DCM error nor its shift, not how far the next touchdown
# was already moved, not when it comes, not the tilt rate. Here the gentle-batch recipe
# (configs/compare/pilot_gentle_batch.yaml: the critic's warm-up for 100k steps,
# exploration std e^-3 with the CoM group at e^-4, 8,192-step rollouts, lr 1e-4, target KL
# 0.02; it tied paper-step, 16/48 against 16/48 validation falls) with two more actor
# groups, both from the estimators and the plan only:
#   - step_state (envs/observations.py): the stepper's DCM error estimate, its shift, the
#     next touchdown's adjustment so far and the time to it;
#   - body_rate: the attitude system's processed gyro rates.
# The validation is 6 episodes on each of the 8 severe validation scenarios (48, item 6),
# every 250k steps: the 2-episode validation of the earlier pilots could not tell a rise
# from its noise (docs/results/pilot-gentle-batch/validation48/).
# 2 seeds x 1M steps, 8 robots over 2 workers; evaluated on the hard and severe levels.
#   biped compare --config configs/compare/pilot_step_state.yaml --out docs/results/pilot-step-state --resume
# Early signal wanted: fewer validation falls than paper-step's 16/48 on both seeds.
# Read: seed 0 to 1M, validation falls 16, 15, 13 (754k, its best), 17 of 48 at 1M; seed 1
# to 1M, 17, 14, 14 (754k, its best), 14. Both seeds' best fall less than paper-step, their
# finals 17 and 14: a small lead, no longer rising after 500k (docs/results/
# pilot-step-state/validation48/ pairs the two best with paper-step).
name: pilot_step_state
description: "hybrid over paper-step, the gentle-batch recipe with the step_state and body_rate observations; 48-episode validation; 2 seeds x 1M steps"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step_observed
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
        observation:
          groups: [attitude, foot_wrenches, loading, body_rate, step_state]
      validation:
        suite: scenarios/validation.yaml
        only: [val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 6
        every_steps: 250000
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
