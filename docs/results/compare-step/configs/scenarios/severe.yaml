# The severe levels only (and the nominal walk): the levels at which the paper's corrector
# falls in about a third to two thirds of the episodes, for comparing it with learned
# policies. Calibration and sweeps: the SEVERE RECALIBRATION (tuned corrector) and SEVERE
# CALIBRATION blocks of suite.yaml.
name: severe
description: "nominal + each family of the paper's list and one combination, severe level"
levels: [nominal, severe]
include:
  - flat.yaml
  - tilted_tiles.yaml
  - stepped_tiles.yaml
  - heightfield.yaml
  - pushes.yaml
  - mass_errors.yaml
  - drive_errors.yaml
  - landing_errors.yaml
  - combined.yaml
