# The real experiment: hybrid (PPO residual on the paper's corrector) and learned-only, 5
# training seeds each with one budget, the observation ablation for hybrid (the card's
# default plus the gait phase and the paper's own dS), all evaluated with paper, kajita and
# open loop on the hard and severe levels of every family (seeds 0-5: never seen in training,
# whose episode seeds are hashed from the run seed, nor in validation, seeds 5000+). The
# reward is configs/env.yaml's (the second one; the first one's stopped experiment is
# docs/results/compare-reward1/), the severe levels those recalibrated on the tuned paper
# corrector (configs/scenarios/suite.yaml).
#   biped compare --config configs/compare/full.yaml --out docs/results/compare-full [--resume]
# Wall time on 2 cores: about 3.5 h of training (13 runs x 400k steps, ~16 min a run with
# its validation) and about 25 min of evaluation; resumable (finished runs are kept, an
# interrupted one continues from its last checkpoint, evaluated episodes are kept).
name: full
description: "hybrid and learned-only x 5 seeds, hybrid with phase + analytic dS x 3 seeds, 400k steps each; paper, kajita, open loop; flat, hard and severe levels"
seeds: [0, 1, 2, 3, 4]
timesteps: 400000
arms:
  - name: hybrid
    train: train/hybrid.yaml
    overrides: &validation
      validation:
        suite: scenarios/validation.yaml
        only: [val_flat, val_tilted_tiles_severe, val_stepped_tiles_severe, val_heightfield_severe,
               val_push_severe, val_mass_errors_severe, val_drive_errors_severe,
               val_landing_errors_severe, val_combined_severe]
        episodes: 1
        every_steps: 50000
  - name: learned
    train: train/learned.yaml
    overrides: *validation
  - name: hybrid_phase_ds
    train: train/hybrid.yaml
    seeds: [0, 1, 2]
    overrides:
      <<: *validation
      env:
        disturbances: disturbances/training.yaml
        observation: {groups: [attitude, foot_wrenches, loading, phase, analytic_correction]}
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
