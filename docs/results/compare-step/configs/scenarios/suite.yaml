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
# SEVERE RECALIBRATION on the tuned paper corrector (biped tune-baselines; the calibration
# below was made with the hand-picked gains, where paper fell in 23 of 48 severe episodes;
# tuned, it fell in 7 of 54). Each family's old severe level times a factor, the factor
# whose tuned-paper fall rate is nearest 1/2 (within 1/3-2/3 where any is), on seeds
# 100-111 (not the evaluation seeds 0-5; 12 episodes a point), paper mode, realistic sensors:
#   .venv/bin/python docs/results/severe_recalibration.py OUT.jsonl (records: the .jsonl beside it)
#   family          falls/12 at x1.0  x1.25  x1.5  x2.0   chosen   new severe magnitude
#   tilted_tiles        3        5      10     11      x1.25    tilt <= 4.375 deg
#   stepped_tiles       0        4       7     12      x1.5     step <= 8.25 mm
#   heightfield         0        3       6      8      x1.5     bumps <= 12 mm
#   push (x1.1: 7, x1.15: 6/8)  3        8      11     12      x1.1     148.5 N x 0.1 s
#   mass_errors         5        6       7      -      x1.0     12 kg, 8 cm, 60 % (kept)
#   drive_errors        2        1      10      8      x1.0     115 ms lag (kept: a cliff;
#                                                               at x1.25 it stands still,
#                                                               2.8 of 24 steps)
#   landing_errors      0        2       9     12      x1.5     13.5 mm xy, 5.25 mm z, 2.625 deg
#   combined            3        5       9     12      x1.25    tiles 2.19 deg / 3.1 mm,
#                                                               112.5 N, 6.25 kg / 3.1 cm / 31 %
# drive_errors (2/12) and landing_errors (9/12) have no factor inside 1/3-2/3 on this grid.
# The training distribution (configs/disturbances/training.yaml) and the validation suite's
# severe-like scenarios moved by the same factors. The table below is the old calibration's.
#
# SEVERE (paper mode) CALIBRATION (the paper's corrector, realistic sensors; same walk and
# seeds 0-5; target: "severe" makes paper mode fall in about 1/3 to 2/3 of the episodes, as
# the open-loop "hard" levels above, where paper mode falls 0 of 90). Measured at commit
# c6ea403 (controller as main 00c30f1) with
#   .venv/bin/biped evaluate --mode open-loop paper kajita --suite configs/scenarios/severe.yaml
#       --only <the eight *_severe scenarios> --jobs 2
#
#   scenario               magnitude                           falls/6 (steps done /24)
#                                                              open-loop  paper     kajita
#   tilted_tiles_severe    tilt <= 3.5 deg                     6 (8.0)    3 (14.0)  6 (9.3)
#   stepped_tiles_severe   step <= 5.5 mm                      6 (6.7)    3 (14.0)  6 (8.8)
#   heightfield_severe     bumps <= 8 mm                       6 (9.7)    3 (14.0)  6 (8.0)
#   push_severe            135 N x 0.1 s, t in 3-12 s          5 (10.8)   2 (18.3)  5 (12.3)
#   mass_errors_severe     12 kg, CoM 8 cm, inertia 60 %       3 (6.8)    3 (10.3)  6 (0.5)
#   drive_errors_severe    lag 115 ms, kp x1.0 (+-10 %)        6 (2.2)    4 (4.2)   6 (2.5)
#   landing_errors_severe  9 mm xy, 3.5 mm z, 1.75 deg         6 (4.5)    2 (14.0)  6 (7.3)
#   combined_severe        tiles 1.75 deg + 2.5 mm, 90 N push, 6 (6.2)    3 (10.2)  5 (4.8)
#                          5 kg / 2.5 cm / 25 % torso error
#
# Sweeps behind the choice (paper mode, seeds 0-5, falls/6): tilt 2 deg: 0, 2.5: 1, 3: 2,
# 3.5: 3, 4: 4, 6: 6; step 5 mm: 2, 5.5: 3, 6: 4, 7: 6, 8: 6, 10: 6, 20: 6; bumps 5 mm: 0,
# 6: 1, 7: 3, 8: 3, 9: 4, 10: 5, 20: 6; push (0.1 s) 120 N: 0, 130: 2, 135: 2, 140: 4,
# 150: 5, 175: 5, 200: 5, 300: 6, 400: 6; mass (kg, CoM cm, inertia %) (8, 5, 40): 0,
# (10, 6, 50): 2, (12, 8, 60): 3, (16, 10, 80): 3; landing (xy mm, z mm, tilt = yaw deg)
# (2.5, 1, 0.5): 0, (5, 2, 1): 0, (7, 3, 1.5): 1, (8, 3, 1.5): 2, (9, 3.5, 1.75): 2,
# (9.5, 3.5, 1.75): 4, (9, 4, 2): 4, (10, 4, 2): 5; combined (tilt deg, step mm, push N,
# kg / cm / %) (1.5, 2, 80, 4/2/20): 2, (1.75, 2.5, 90, 5/2.5/25): 3, (2, 3, 100, 6/3/30): 4,
# (2.5, 4, 120, 8/5/40): 6; drives (lag ms, kp x, spread) (80, 0.8, 0.1): 0,
# (120, 0.8, 0.1): 0 (5.5 steps), (160, 0.8, 0.1): 0 (1.2 steps), (80, 0.6, 0.3): 0,
# (100, 0.5, 0.2): 0, (100, 1.0, 0.1): 0, (100, 1.0, 0.3): 1, (100, 1.2, 0.1): 1,
# (110, 1.0, 0.1): 1, (115, 1.0, 0.1): 4, (120, 1.0, 0.1): 5, (80, 1.5, 0.1): 0,
# (90, 1.3, 0.1): 0, (90, 1.5, 0.1): 3, (60, 2.0, 0.1): 0 (0 steps: it stands).
# Check on other seeds (100-105, paper, falls/6): tilt 3.5: 4, step 5.5: 4, bumps 8: 3,
# push 135: 3 (140: 5), mass 12 kg: 3, drive 115 ms: 1 (90 ms x1.5: 0), landing 9 mm: 4
# (9.5 mm: 4), combined: 5. So each severe level is 2/6-4/6 on seeds 0-5 and 5/12-8/12
# over both seed sets.
# The terrain levels are the paper's "tiles tilted a few degrees, steps of a few mm". Pushes
# and drives are cliffs: paper mode goes from no falls to most within 10 % of magnitude.
# Drive errors cannot make paper mode fall at plausible values (lag <= 80 ms with kp
# x0.6-1.5: no falls; lag 100 ms: at most 1/6; a low kp makes it shuffle, steps lost but
# upright); it falls only from a lag of about 110 ms at nominal kp (or 90 ms with kp 50 %
# too high), a drive of about 1.4 Hz bandwidth, beyond plausible: drive_errors_severe (115 ms) is the least
# implausible level that falls, and it also stops the walk (4 of 24 steps).
# The mass error is large too (half the 24 kg torso, sign random); paper mode falls as
# often as open loop there (3/6 each): the double-support corrector does not see a wrong
# planning model.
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
