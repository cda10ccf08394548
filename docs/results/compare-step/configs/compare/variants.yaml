# What to try when hybrid does not beat paper (issue 8): the full experiment's hybrid against
# a curriculum, a residual unit half as large, and both; 2 seeds, 400k steps; model
# selection on 2 episodes per validation scenario every 100k steps (the full experiment's 1
# episode puts every scenario at seed 5000, whose draws are shared and correlated).
# Evaluated as the full experiment.
#   biped compare --config configs/compare/variants.yaml --out docs/results/compare-variants [--resume]
# Wall time on 2 cores: about 2.5 h of training (8 runs x ~19 min with their validation)
# and 20 min of evaluation.
name: variants
description: "hybrid vs its curriculum, half residual unit and both, 2 seeds x 400k steps; paper, kajita, open loop; flat, hard and severe levels"
seeds: [0, 1]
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
        episodes: 2
        every_steps: 100000
  - name: hybrid_curriculum
    train: train/hybrid.yaml
    overrides:
      <<: *validation
      curriculum: {start: 0.25, full_at: 0.5}
  - name: hybrid_half_unit
    train: train/hybrid.yaml
    overrides:
      <<: *validation
      env:
        disturbances: disturbances/training.yaml
        residual: {max_translation: 0.0015, max_rotation: 0.0075}
  - name: hybrid_curriculum_half_unit
    train: train/hybrid.yaml
    overrides:
      <<: *validation
      curriculum: {start: 0.25, full_at: 0.5}
      env:
        disturbances: disturbances/training.yaml
        residual: {max_translation: 0.0015, max_rotation: 0.0075}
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
