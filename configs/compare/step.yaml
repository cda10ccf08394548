# The experiment of issue 22 (item 8): can learning add to the paper's controller where the
# paper cannot step? Three learned arms, 5 training seeds each, the same budget and the same
# recipe: pilot_dense's (configs/compare/pilot_dense.yaml), the gentle-batch updates (the
# critic's warm-up for 100k steps, exploration std e^-3 with the CoM group at e^-4, 8,192-step
# rollouts, lr 1e-4, target KL 0.02) with the severe training distribution, the privileged
# critic and the body rate: 13 and 13 falls at 1M on its two seeds' 48 severe validation
# episodes, against paper-step's 16. The arms:
#   hybrid_step  over the capture-point stepper (paper-step), the foot, the next step's place
#                and time, and a CoM offset (action: foot, step, com);
#   hybrid_foot  the residual on the foot pose over paper (the card's hybrid, action: foot);
#   learned      the same three groups in place of the corrector and the stepper.
# Beside them the analytic modes: paper, paper-step (the stepping gate's baseline), kajita,
# open loop; evaluated on the flat, hard and severe levels of every family (suite seeds 0-5,
# never seen in training, whose episode seeds are hashed from the run seed, nor in
# validation, seeds 5000+; 24 seeds a severe scenario, 0-23), paired per (scenario, seed) with
# paper and with paper-step.
# Model selection on the 8 severe validation scenarios x 6 episodes every 500k steps
# (item 6), with its own interval.
#   biped compare --config configs/compare/step.yaml --out docs/results/compare-step --resume
# Cost on 2 cores: about 3 h a run (3M steps at ~300 steps/s, 6 validations of 48
# episodes), 15 runs: about 45 h across sessions, seed by seed across the arms (an
# experiment stopped halfway has every arm at the same seeds), then about 3.5 h of
# evaluation. Resumable: a finished run is kept, an interrupted one continues from its last
# checkpoint (every 50k).
# First started with pilot_dense's recipe plus the step_state observation (the combination
# of the two pilots that each fell less than paper-step), its hybrid_step seed 0 standing as
# the combination's pilot with the rule written before it ran: restart on pilot_dense's
# recipe if it falls more than 13 of 48 at 500k or 1M. It fell 17 and 16
# (docs/results/pilot-combined/): restarted on 2026-12-24 without step_state.
name: step
description: "hybrid over paper-step (foot, step, CoM), hybrid over paper (foot), learned-only (foot, step, CoM) x 5 seeds x 3M steps, pilot_dense's recipe; paper, paper-step, kajita, open loop; flat, hard and severe levels, severe on 24 seeds a scenario"
seeds: [0, 1, 2, 3, 4]
timesteps: 3000000
arms:
  - name: hybrid_step
    train: train/hybrid.yaml
    overrides: &recipe
      n_envs: 8
      workers: 2
      ppo: {n_steps: 1024, batch_size: 2048, n_epochs: 5, learning_rate: 1.0e-4, gamma: 0.99,
            gae_lambda: 0.95, clip_range: 0.2, ent_coef: 0.0, vf_coef: 0.5, max_grad_norm: 0.5,
            target_kl: 0.02}
      env:
        hybrid_base: paper-step
        action: {groups: [foot, step, com]}
        disturbances: &disturbances disturbances/training_severe.yaml
        observation: &observation
          groups: [attitude, foot_wrenches, loading, body_rate]
          privileged: [com_error, capture_point, contact_forces, torso_tilt, push, feet]
      validation:
        suite: scenarios/validation.yaml
        only: [val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 6
        every_steps: 500000
      critic_warmup_steps: 100000
      policy: {log_std_init: -3.0, log_std_init_by_group: {com: -4.0}}
  - name: hybrid_foot
    train: train/hybrid.yaml
    overrides:
      <<: *recipe
      env:
        hybrid_base: paper
        action: {groups: [foot]}
        disturbances: *disturbances
        observation: *observation
      policy: {log_std_init: -3.0}
  - name: learned
    train: train/learned.yaml
    overrides:
      <<: *recipe
      env:
        action: {groups: [foot, step, com]}
        disturbances: *disturbances
        observation: *observation
analytic: [paper, paper-step, kajita, open-loop]
reference: paper
also_against: [paper-step]   # each arm's falls paired with the stepper's too
evaluation:
  suite: scenarios/suite.yaml
  only: [flat, tilted_tiles_hard, stepped_tiles_hard, heightfield_hard, push_hard,
         mass_errors_hard, drive_errors_hard, landing_errors_hard,
         tilted_tiles_severe, stepped_tiles_severe, heightfield_severe, push_severe,
         mass_errors_severe, drive_errors_severe, landing_errors_severe, combined_severe]
  # Decided on 2026-12-24 with hybrid_step-0 at 1.8M steps, before any evaluation episode:
  # the severe level, where the comparison is decided, on 24 seeds a scenario (0-23, none
  # seen in training, validation 5000+ or tuning 7000+) instead of the file's 6. A run's
  # paired Δ falls is a mean over episodes of -1/0/+1 whose standard error is sqrt(q/n), q
  # the share of episodes where just one of the two falls (0.10-0.19 for pilot_dense's four
  # policies against paper-step on the 48 validation episodes): 5-6 pp over 48 severe
  # episodes, as large as the effect the pilots suggest (13 against paper-step's 16 of 48,
  # 6 pp), and 2.5-3 pp over 192, so that the interval over the 5 seeds can answer.
  # Cost: 240 episodes a contender instead of 96, the evaluation about 3.5 h instead of 1.5.
  # Flat and hard keep their 6 seeds.
  episodes_by_level: {severe: 24}
  bootstrap_reps: 2000
jobs: 2
