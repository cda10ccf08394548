# The paper's disturbance list (SPEC intro) x levels. UNCALIBRATED: magnitudes from
# /work/shared/REFERENCES.md ranges, to be replaced by measured open-loop fall rates.
name: paper_disturbances
description: "nominal + each family of the paper's list at a mild and a hard level"
include:
  - flat.yaml
  - tilted_tiles.yaml
  - stepped_tiles.yaml
  - heightfield.yaml
  - pushes.yaml
  - mass_errors.yaml
  - drive_errors.yaml
  - landing_errors.yaml
