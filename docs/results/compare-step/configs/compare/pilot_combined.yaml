# The step pilot's sixth stage (issue 22, item 7): the two changes that each fell less than
# paper-step on the 48 severe validation episodes, together, before the experiment takes
# either. The gentle-batch recipe (configs/compare/pilot_gentle_batch.yaml: the critic's
# warm-up for 100k steps, exploration std e^-3 with the CoM group at e^-4, 8,192-step
# rollouts, lr 1e-4, target KL 0.02; it tied paper-step) with
#   - pilot_dense's three: the severe training distribution (disturbances/
#     training_severe.yaml), the privileged critic (truth for the value only) and the
#     gyros' body rate for the actor;
#   - pilot_step_state's observation: the step_state group (the stepper's DCM error
#     estimate, its shift, the next touchdown's adjustment so far and the time to it).
# The validation is 6 episodes on each of the 8 severe validation scenarios (48), every
# 250k steps, as pilot_step_state's.
# 2 seeds x 1M steps, 8 robots over 2 workers; evaluated on the hard and severe levels.
#   biped compare --config configs/compare/pilot_combined.yaml --out docs/results/pilot-combined --resume
# Early signal wanted: fewer validation falls than paper-step's 16/48 on both seeds, and
# fewer than either pilot alone; else the experiment takes the better single recipe.
# Not run on its own: two seeds x 1M on 48 episodes could not tell 12 falls from 13 (each
# pilot's interval is +-8 pp). The experiment (configs/compare/step.yaml) took this recipe
# and its hybrid_step seed 0 validations at 500k and 1M were the pilot, to restart on
# pilot_dense's recipe if that run fell more than 13 of 48 there.
# Read: 17 at 508k, 16 at 1M (paper-step 16; docs/results/pilot-combined/): the experiment
# restarted on pilot_dense's recipe.
name: pilot_combined
description: "hybrid over paper-step, the gentle-batch recipe with the severe training distribution, a privileged critic, the body rate and step_state; 48-episode validation; 2 seeds x 1M steps"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step_combined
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
          groups: [attitude, foot_wrenches, loading, body_rate, step_state]
          privileged: [com_error, capture_point, contact_forces, torso_tilt, push, feet]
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
