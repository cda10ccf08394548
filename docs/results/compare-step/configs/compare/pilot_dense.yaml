# The step pilot's fourth stage (issue 22, item 7): the gentle-batch recipe
# (configs/compare/pilot_gentle_batch.yaml: the critic's warm-up for 100k steps, exploration
# std e^-3 with the CoM group at e^-4, 8,192-step rollouts, lr 1e-4, target KL 0.02) given
# the three changes that make each step of the budget tell more about a fall:
#   - the severe training distribution (item 5, disturbances/training_severe.yaml: every
#     magnitude at 0.8-1.25 x its severe level, where paper falls a third to two thirds of
#     the time, instead of 0-1.25 x);
#   - the privileged critic (item 1: the CoM error, capture point, contact forces, true tilt,
#     the push and the feet, for the value only; the actor never reads them);
#   - the gyros' body rate for the actor (item 2: the tilt rate a step decision needs, from
#     the attitude system's processed rates, not truth).
# The bundle of pilot_step.yaml had these with PPO's default noise and small updates, and
# lost return from the start; gentle-batch alone rose to validation 1.45 at 606k and fell
# back to 1.23-1.33 by 900k (seed 0), about paper-step's 1.34.
# 2 seeds x 1M steps, 8 robots over 2 workers, validation on the severe scenarios every 100k
# steps (2 episodes each: a pilot's cheap signal); evaluated on the hard and severe levels.
#   biped compare --config configs/compare/pilot_dense.yaml --out docs/results/pilot-dense --resume
# Early signal wanted: validation above paper-step's and still rising after 200k steps on
# both seeds. Only then the 5-seed experiment (item 8, configs/compare/step.yaml).
# Read: on the 48 severe validation episodes, seed 0's best (401k) and final fall 13 times
# against paper-step's 16 (final: paired -6.2 pp [-14.6, +2.1]; docs/results/pilot-dense/
# validation48/), seed 1's best (803k) 11 (-10.4 [-18.8, -2.1]) and final 13 (-6.2 [-16.7,
# +4.2]; validation48-seed1/). Fewer falls than paper-step on both seeds: the best recipe so
# far. Next: with step_state too (configs/compare/pilot_combined.yaml), then the experiment.
name: pilot_dense
description: "hybrid over paper-step, the gentle-batch recipe with the severe training distribution, a privileged critic and the body rate; 2 seeds x 1M steps"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step_dense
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
        disturbances: disturbances/training_severe.yaml
        observation:
          groups: [attitude, foot_wrenches, loading, body_rate]
          privileged: [com_error, capture_point, contact_forces, torso_tilt, push, feet]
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
