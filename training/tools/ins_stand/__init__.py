"""``biped ins-bench``: the paper's debugging stand (SPEC I5) in software.

The stand's three joints move through motion profiles (configs/ins_bench.yaml); the true
platform attitude R_dat, body rate and specific force follow analytically
(:mod:`.stand`). A ``robot_walk`` profile instead replays the truth recorded from the
robot's own simulated walk (:mod:`.robot_walk`). The gyro and accelerometer codes come from
the seeded sensor models of :mod:`envs.sensors` (:mod:`.synth`); every estimator variant
runs on the same codes (:mod:`.variants`) and is scored on tilt error and heading drift
(:mod:`.trials`, :mod:`.report`). ``--sweep`` adds the drift sweep: the sweep's profiles
(the walking sway and the robot's walk) at several gyro drift levels, every variant,
several seeds (:mod:`.sweep`). ``--tune`` runs the gain grids over that sweep on the tuning
seeds (:mod:`.tune`).
"""
