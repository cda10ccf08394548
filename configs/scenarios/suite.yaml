# The paper's disturbance list (SPEC intro) x levels: nominal + each family, mild, hard and
# severe, and one combination of families (combined.yaml).
#
# CALIBRATION (open-loop walk, no corrector; 24-step walk of configs/gait.yaml, 6 seeds
# 0-5 per level; target: "hard" falls in about 1/3 to 2/3 of the episodes). Measured at
# commit 18af7b3 (controller ee190d7..5cc1442) with
#   .venv/bin/biped evaluate --mode open-loop --suite configs/scenarios/suite.yaml --jobs 2
#
#   scenario              magnitude                              falls  steps done /24
#   flat                  -                                      0/6    24.0
#   tilted_tiles_mild     tilt <= 0.5 deg                        1/6    18.2
#   tilted_tiles_hard     tilt <= 0.875 deg                      2/6     9.5
#   stepped_tiles_mild    step <= 1 mm                           1/6    21.7
#   stepped_tiles_hard    step <= 2 mm                           2/6    11.0
#   heightfield_mild      bumps <= 1 mm                          0/6    23.0
#   heightfield_hard      bumps <= 2 mm                          4/6    13.2
#   push_mild             60 N x 0.1 s, random dir, t in 3-12 s  0/6    19.7
#   push_hard             120 N x 0.1 s                          4/6    12.2
#   mass_errors_mild      2 kg, CoM 1 cm, inertia 10 %           1/6    18.5
#   mass_errors_hard      8 kg, CoM 5 cm, inertia 40 %           3/6     7.7
#   drive_errors_mild     lag 50 ms, kp x0.8 (+-10 %)            0/6    24.0
#   drive_errors_hard     lag 80 ms, kp x0.8 (+-10 %)            4/6    14.3
#   landing_errors_mild   1.5 mm xy, 0.5 mm z, 0.25 deg          1/6    13.5
#   landing_errors_hard   2.5 mm xy, 1 mm z, 0.5 deg             2/6    11.3
#
# Sweeps behind the choice (same seeds, falls/6): tilt 0.25: 0, 0.5: 1, 0.75: 0, 0.875: 2,
# 1.0: 5, 1.25: 6; step 1 mm: 1, 2 mm: 2, 2.5 mm: 6, 3 mm: 5; bumps 1 mm: 0, 2 mm: 3-4,
# 3 mm: 3; push 60 N: 0, 80 N: 0, 100 N: 1, 120 N: 4, 150 N: 5; mass (5 kg, 3 cm, 30 %): 1;
# drives: lag 60 ms / kp 0.3: 0, 100 ms / 0.3: 0 (but 5 steps: it shuffles, does not fall),
# 80 ms / 1.0: 3, 100 ms / 1.0: 6, 150 ms / 1.0: 5.
# The open-loop walk is stiff (position servos, rigid plan): sub-degree tilts and
# millimetre steps already make it fall, far below the "few degrees, mm to cm" of the
# paper's wording. With 6 seeds a fall rate is known to about +-20 %, and falls are not
# monotonic in magnitude at this sample size. Re-measure when the controller changes.
#
# RE-MEASURED on the final loop (main after the speed-ups; the README's suite table):
#   .venv/bin/biped evaluate --mode open-loop paper kajita --out runs/final
#   open-loop falls/6 (steps done /24):
#   flat                  0/6    24.0
#   tilted_tiles_mild     0/6    17.7
#   tilted_tiles_hard     3/6    12.3
#   stepped_tiles_mild    1/6    22.0
#   stepped_tiles_hard    4/6    11.8
#   heightfield_mild      0/6    20.7
#   heightfield_hard      5/6    12.0
#   push_mild             0/6    19.3
#   push_hard             3/6    12.5
#   mass_errors_mild      1/6    20.2
#   mass_errors_hard      3/6    7.8
#   drive_errors_mild     0/6    24.0
#   drive_errors_hard     4/6    14.2
#   landing_errors_mild   1/6    12.8
#   landing_errors_hard   3/6    8.5
# The hard levels stay in 3/6 to 5/6 (heightfield_hard 5/6, a little above 2/3).
#
# SEVERE CALIBRATION (paper mode, the corrector on; 24-step walk, seeds 0-5; target: paper
# falls in about 1/3 to 2/3 of the episodes). Final levels measured at the merge of the
# severe levels with
#   .venv/bin/biped evaluate --mode open-loop paper kajita --suite configs/scenarios/severe.yaml
#       --only <the eight *_severe scenarios> --jobs 2
#   scenario               magnitude                              open-loop  paper  kajita
#   tilted_tiles_severe    tilt <= 3.5 deg                        6/6        3/6    6/6
#   stepped_tiles_severe   step <= 5.5 mm                         6/6        3/6    6/6
#   heightfield_severe     bumps <= 8 mm                          6/6        3/6    6/6
#   push_severe            135 N x 0.1 s                          5/6        2/6    5/6
#   mass_errors_severe     12 kg, CoM 8 cm, inertia 60 %          3/6        3/6    6/6
#   drive_errors_severe    lag 115 ms, kp x1 (+-10 %)             6/6        4/6    6/6
#   landing_errors_severe  9 mm xy, 3.5 mm z, 1.75 deg tilt/yaw   6/6        2/6    6/6
#   combined_severe        tiles 1.75 deg/2.5 mm + 90 N + 5 kg   6/6        3/6    5/6
# Paper-mode sweeps behind the choice (same seeds, falls/6): tilt 2: 0, 2.5: 1, 3: 2,
# 3.5: 3, 4: 4, 6: 6; step 5 mm: 2, 5.5: 3, 6: 4, 7: 6; bumps 5 mm: 0, 6: 1, 7: 3, 8: 3,
# 9: 4, 10: 5; push 130 N: 2, 135: 2, 140: 4, 150: 5, 200: 5; mass 10 kg: 2, 12: 3, 16: 3;
# drives (lag ms, spread %, kp): 80-100 ms at kp x1 or lower: 0-1, 110: 1, 115: 4, 120: 5;
# landing 5 mm: 0, 7: 1, 8: 2, 9: 2, 10: 5. On seeds 100-105 the same levels gave: tilt 4/6,
# step 4/6, bumps 3/6, push 3/6, mass 3/6, drives 1/6, landing 4/6, combined 5/6: the
# levels hold off the calibration seeds, the drive level least (a sharp threshold in lag).
# No plausible drive error makes paper mode fall (lag <= 80 ms, kp x0.5-1.3: 0/6).
name: paper_disturbances
description: "nominal + each family of the paper's list at mild, hard, severe levels + a combination"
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
