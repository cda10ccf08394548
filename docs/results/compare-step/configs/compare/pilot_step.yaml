# Pilot of the step authority with the learning changes of issue 22 together (items 1-5, 7):
# hybrid over the capture-point stepper (hybrid_base: paper-step; action groups foot, step,
# com) plain, against the same with all of: a critic that reads the privileged truth
# groups, the actor's body rate and last action with a 3-frame memory, the capture reward,
# a longer horizon (gamma 0.995, lambda 0.97), episodes truncated 3 s after their last push,
# and the severe training distribution (0.8-1.25 x the severe levels). 2 seeds x 1M steps,
# 8 robots over 2 workers, validation on the severe scenarios every 100k steps; evaluated on
# the hard and severe levels against paper and paper-step.
#   biped compare --config configs/compare/pilot_step.yaml --out docs/results/pilot-step [--resume]
# Two arms added after plain's seed 0 lost return from ~100k steps on (and the bundle's from
# its start): plain with the critic's warm-up (the actor frozen for the first 100k steps,
# training/rl/critic_warmup.py), and plain with updates of 8 times the data at a third of
# the rate, bounded by a KL target (8,192 steps a rollout: the field's locomotion PPO
# updates on ~10^5; 1,024 is under one episode of the 8 robots). And a fifth, after white
# exploration noise of std e^-2 on every action entry was measured to make 18 of 24 training
# episodes of paper-step fall (1 of 24 without; 16 of 24 with the noise on the CoM group
# alone): the warm-up with an exploration of std e^-3 (foot, step) and e^-4 (CoM), and that
# with the large conservative updates; those two moved on to configs/compare/pilot_gentle.yaml
# with their seed-0 runs. These four arms were stopped at their last checkpoints once their
# early signal was read (README, "The step pilot"); they are a record, not to be resumed.
# Early signals (the report's learning curves, metrics.csv's action_std, the critic's fall
# AUC of training/experiments/value_signal.py): validation still rising after 200k steps,
# falls against paper-step on the severe level. Should the bundle help, the experiment
# ablates it; should it not, no single change of it is run for days.
name: pilot_step
description: "hybrid over paper-step: plain, critic warm-up, large conservative updates, every learning change; seed 0, stopped early"
seeds: [0, 1]
timesteps: 1000000
arms:
  - name: hybrid_step
    train: train/hybrid.yaml
    overrides: &common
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
  - name: hybrid_step_warmup
    train: train/hybrid.yaml
    overrides:
      <<: *common
      env:
        hybrid_base: paper-step
        action: {groups: [foot, step, com]}
      critic_warmup_steps: 100000
  - name: hybrid_step_batch
    train: train/hybrid.yaml
    overrides:
      <<: *common
      ppo: {n_steps: 1024, batch_size: 2048, n_epochs: 5, learning_rate: 1.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5,
            target_kl: 0.02}
      env:
        hybrid_base: paper-step
        action: {groups: [foot, step, com]}
  - name: hybrid_step_bundle
    train: train/hybrid.yaml
    overrides:
      <<: *common
      ppo: {n_steps: 128, batch_size: 256, n_epochs: 5, learning_rate: 3.0e-4, gamma: 0.995,
            gae_lambda: 0.97, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5}
      truncate_after_push_s: 3.0
      env:
        hybrid_base: paper-step
        action: {groups: [foot, step, com]}
        disturbances: disturbances/training_severe.yaml
        observation:
          groups: [attitude, foot_wrenches, loading, body_rate, last_action]
          history: 3
          privileged: [com_error, capture_point, contact_forces, torso_tilt, push, feet]
        reward: {capture: 0.5}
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
