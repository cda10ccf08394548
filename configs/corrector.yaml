# Foot corrections (correction/): the paper's lmn corrector (SPEC D1-D9), the attitude
# stabiliser (S1-S2) and the Kajita 2010 / hrpsys stabiliser used for comparison.
# These are the embedded defaults written out; each section loads with
#   FootStiffnessConfig.from_yaml(path, "foot_stiffness"), CorrectorConfig.from_yaml(path, "lmn"),
#   AttitudeStabiliserConfig.from_yaml(path, "attitude"), KajitaConfig.from_yaml(path, "kajita").
# Units SI, angles in radians. Sign convention: every correction is a world-frame
# dS = (dx, dy, dz, dalpha, dbeta, dgamma) ADDED to the planned foot pose, and the foot yields
# along the excess ground-on-foot wrench: dS = C^-1 dF (see correction/lmn.py).

foot_stiffness:
  # 6x6 foot stiffness C in the sole frame about the sole centre (D9). The matrix in force is
  # `matrix:` below (it overrides `diagonal`): the closed-chain K_eff written by
  # `biped calibrate foot --chain --write`, i.e. the change of the ground-on-foot wrench per
  # commanded sole offset on the standing robot in double support (dF = -K_eff dS). Why not
  # the contact alone: the position servos (kp 2500-3000 N m/rad) are in series with the
  # rubber cubes and are the softer element in shear and rotation, the friction creeps
  # (viscous), and the other foot closes the chain, so K_eff is 3-47 % of the contact-only C
  # (`biped calibrate foot` without --chain, foot rig: diag 7.88e4, 7.88e4, 6.02e5, 1354,
  # 5566, 907); with that C, D9's corrections come out 2-30x too small.
  # `diagonal` is the embedded a-priori contact estimate, kept for reference. Its reasoning:
  # four rubber cubes under the sole corners, 0.2 m apart along x and
  # 0.1 m along y (x = +-0.1, y = +-0.05), each k_z = 1e5 N/m, shear k_s = k_z/3 (rubber is
  # near-incompressible, G = E/3):
  #   C_x = C_y = 4 k_s = 1.33e5 N/m       C_z = 4 k_z = 4.0e5 N/m
  #   C_alpha = k_z * sum(y^2) = 1.0e3 N m/rad  (about x, the narrow direction)
  #   C_beta  = k_z * sum(x^2) = 4.0e3 N m/rad  (about y)
  #   C_gamma = k_s * sum(x^2 + y^2) = 1.67e3 N m/rad
  diagonal: [1.33e5, 1.33e5, 4.0e5, 1.0e3, 4.0e3, 1.67e3]
  # [calibrated] written by `biped calibrate foot --chain --write` (envs/chain_calibration.py,
  # [calibrated] ChainRig): closed-chain K_eff of the standing robot, left foot: dF = -K_eff dS
  # [calibrated] for a commanded sole offset dS, mean over a 0.15 s hold, sole frame, about the
  # [calibrated] sole centre. The servos are in series with the cubes and softer in shear and
  # [calibrated] rotation, so this, not the contact-only C, is what D9 sees. diag 3993, 3329,
  # [calibrated] 1.923e+04, 638.9, 765.5, 150.3; K_eff/C diag 0.05, 0.04, 0.03, 0.47, 0.14, 0.17;
  # [calibrated] couplings x-beta +0.70, x-gamma +0.46, y-z +0.28, y-alpha -0.36, z-alpha -0.96,
  # [calibrated] z-beta -0.13, alpha-beta +0.11, beta-gamma +0.30; fit residual 4.0e-01. Written:
  # [calibrated] its diagonal, as the paper takes C diagonal in the sensor frame (kept, the leg's
  # [calibrated] couplings raised the yaw moment and the slip; the z-alpha one, the whole robot
  # [calibrated] rolling about the other foot, rocked it).
  matrix:
    - [3.992976e+03, 0.0, 0.0, 0.0, 0.0, 0.0]
    - [0.0, 3.328795e+03, 0.0, 0.0, 0.0, 0.0]
    - [0.0, 0.0, 1.922566e+04, 0.0, 0.0, 0.0]
    - [0.0, 0.0, 0.0, 6.388800e+02, 0.0, 0.0]
    - [0.0, 0.0, 0.0, 0.0, 7.654836e+02, 0.0]
    - [0.0, 0.0, 0.0, 0.0, 0.0, 1.502841e+02]

lmn:
  # D7/D8 safety margins k_o,max, k_n,max: the paper gives no value. Above 0.8 of the planned
  # load the foot carries the robot and its moments about m (outer edge) and n are needed for
  # balance, so they are left alone.
  k_old_max: 0.8
  k_new_max: 0.8
  # Which compensations act (D4 force along l, D6 moment about l, D7 about m, D8 about n).
  force_l: true
  moment_l: true
  moment_m: true
  moment_n: true
    # TUNED (the fair-baseline rule of the comparison, training/experiments/tune_baselines.py): shipped
    # value and 11 log-uniform points in [1/4, 4] x it, each walked on the same 16 episodes of
    # the training distribution (tuning seeds 7000-7015), the highest mean of stood + steps on
    # plan / planned; kajita got the same box and budget. Found by
    #   biped tune-baselines --candidates 12 --episodes 16 --jobs 2
    # paper: score 1.846 (15/16 standing) against 1.659 (13/16) for the hand-picked gains
    # (gain 10, leak 1.5, kp 100, kd 10); every candidate's figures:
    # docs/results/tune_baselines.json.
  time_law:
    # dS/dt = gain * dS_target - S / leak_time in double support (correction/time_law.py).
    # gain 10 1/s: the correction loop settles in ~0.1 s, a fraction of a 0.2-0.3 s double
    # support, with gain*dt = 0.1 at 100 Hz (discrete loop far from its limit of 2) and
    # margin for the servo lag. leak_time 1.5 s as hrpsys' time constants; residual error
    # 1/(1 + gain*leak_time) = 6 %.
    gain: 13.8        # TUNED (above); hand-picked 10
    leak_time: 1.09   # TUNED; hand-picked 1.5
    # Outside double support the correction decays with release_time (s) under the rate
    # limits ("decay"), or is zeroed at once ("reset", a jump of the foot pose).
    release_time: 0.2
    inactive: decay
    # Per-component limits. 10 mm / 0.1 rad is ~10x what the placeholder stiffness needs for
    # a 400 N / 40 N m excess (1 mm, 0.04 rad): room to act, not room to fall.
    max_displacement: 0.01
    max_rotation: 0.1
    # Rates: 10 mm in 0.2 s, 0.1 rad in 0.2 s.
    max_rate: 0.05
    max_angular_rate: 0.5

attitude:
  enabled: true      # false: the lmn corrector alone (ablation of S1-S2)
  # tau = -(kp * tilt + kd * tilt_rate) on the support foot/feet, shared by k (D2), turned into a
  # foot rotation by C^-1 (S2). Project's choice for a ~40 kg robot: 0.1 rad of tilt asks 10 N m,
  # a 25 mm CoP shift under 400 N; kd/kp = 0.1 s damps the sway. With C_beta = 4e3 N m/rad
  # that is a 2.5 mrad foot pitch.
  kp: 397.0          # N m/rad; TUNED (the lmn time law's note); hand-picked 100
  kd: 37.9           # N m s/rad; TUNED; hand-picked 10
  max_moment: 40.0   # N m, norm of tau: a 0.1 m CoP shift under 400 N, the sole's half-length
  max_rotation: 0.1  # rad per component of the foot rotation
  max_rate: 1.0      # rad/s per component

kajita:
  # Kajita et al. 2010 (IROS) as in hrpsys-base rtc/Stabilizer (correction/kajita.py).
  # TUNED by the same rule and budget as the paper's gains (the time law's note): score
  # 1.529 (12/16 standing) against 0.938 (7/16) for the hrpsys values, which were made for
  # another robot.
  rot_damping: [146.0, 146.0]  # N m s/rad about foot x, y; TUNED, hrpsys default 100
  rot_time_constant: 0.79      # s; TUNED, hrpsys 1.5
  rot_limit: 0.17453292519943295  # rad = 10 deg (hrpsys)
  # D_z: hrpsys lists 3500 N s/m for z. With our C_z = 4e5 N/m the force-difference loop's time
  # constant is D_z / C_z: 3500 gives 9 ms, below one 10 ms tick (hrpsys runs at 500 Hz-1 kHz),
  # so we take the upper end of hrpsys' range, 35000 N s/m -> 88 ms.
  pos_damping: 9800.0      # TUNED; the untuned 35000 reasoned above
  pos_time_constant: 0.39  # s; TUNED, hrpsys 1.5
  pos_limit: 0.025        # m, on z (the feet move by -+ z/2) (hrpsys)

# One unit of a policy's action (learned and hybrid modes, envs/correction_stage.py
# ResidualConfig): 3 mm and 0.015 rad (0.86 deg) per unit, the size of the paper's own
# corrections on the severe levels; 1 cm / 0.05 rad per unit put the feet off their steps.
residual:
  max_translation: 0.003
  max_rotation: 0.015

# The step channel (envs/stepping.py): how far and when a command may move the next
# touchdown, and the CoM reference offset of a policy's com group. 8 cm is about the
# capture-point offset of a severe push (0.37 m/s x sqrt(0.7 m / 9.81) ~ 10 cm, issue 21);
# 0.14 m between the sole centres keeps 2 cm between the 12 cm wide soles.
step:
  max_shift_x: 0.08     # m
  max_shift_y: 0.08     # m
  max_timing: 0.1       # s
  min_width: 0.14       # m
  min_swing_left: 0.08  # s; a touchdown this near is committed
  tolerance: 0.002      # m; a smaller change is no rebuild
  replan_interval: 5    # ticks between rebuilds at least
  max_com_shift: 0.03   # m

# The paper-step mode's capture-point stepper (correction/capture_point.py): the next
# touchdown moved by gain x the DCM error beyond the deadband x exp(omega T). The deadbands
# keep the undisturbed walk on its plan: sideways the estimate errs by about 1 cm, forward
# by 3-4 cm in mid-swing (the torso's pitch sway seen through R_n).
# TUNED by the fair-baseline rule (training/experiments/tune_baselines.py; the paper's corrector under
# it keeps its own tuned gains): 12 candidates x 16 tuning episodes (seeds 7000-7015 of the
# training distribution, never evaluation or validation seeds),
#   biped tune-baselines --mode paper-step --candidates 12 --episodes 16 --jobs 2
# winner candidate 10, score 1.859 (15/16 standing) against 1.685 (13/16) for the
# hand-picked gain 1, deadbands 0.04 / 0.015 m, 0.03 s; the tuned paper alone scored 1.846
# (15/16) on the same episodes (docs/results/tune_baselines.json). The winner's forward
# deadband, 12 cm, all but switches the forward step off: it steps sideways, on large errors.
# docs/results/tune-paper-step/tuning.json.
stepper:
  gain: 0.96
  deadband_x: 0.118
  deadband_y: 0.050
  velocity_time_constant: 0.020  # s
  lateral_only: false

# What a hybrid's residual refines: paper (the step group alone moves a touchdown) or
# paper-step (the step group refines the stepper's shift).
hybrid_base: paper
