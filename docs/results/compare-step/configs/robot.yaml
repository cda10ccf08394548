# Robot model (envs/robot.py, RobotConfig): applied by build_spec to envs/assets/biped.xml.
# Load with RobotConfig.from_yaml("configs/robot.yaml"); any subset of keys may be given.
# Units SI, angles in radians. These are the embedded defaults (tests/test_model.py checks).
timestep: 0.001            # s; physics step (10 substeps per 100 Hz control tick)
integrator: implicitfast   # stiff servo damping integrated implicitly; implicit | rk4 | euler
torso_mass: 24.0           # kg; torso + pelvis as one body (inertia scales with the mass)
leg_masses:                # kg per link, the same on both legs (8.0 per leg)
  hip_yaw_link: 0.8
  hip_roll_link: 1.0
  thigh: 2.9
  shank: 1.8
  ankle_pitch_link: 0.4
  ankle_roll_link: 0.3
  fts: 0.3                 # force-torque sensor housing (ankle side of the measurement)
  sole: 0.5                # sole plate + four rubber cubes (below the measurement)
servo:                     # electro-hydraulic position servos (MuJoCo position actuators)
  kp:                      # N·m/rad
    hip_yaw: 1500.0
    hip_roll: 3000.0
    hip_pitch: 3000.0
    knee: 3000.0
    ankle_pitch: 2500.0
    ankle_roll: 2500.0
  kv:                      # N·m·s/rad
    hip_yaw: 30.0
    hip_roll: 50.0
    hip_pitch: 50.0
    knee: 50.0
    ankle_pitch: 25.0
    ankle_roll: 25.0
  force_limit:             # N·m, symmetric
    hip_yaw: 100.0
    hip_roll: 250.0
    hip_pitch: 250.0
    knee: 250.0
    ankle_pitch: 150.0
    ankle_roll: 150.0
  armature:                # kg·m², reflected rotor inertia
    hip_yaw: 0.05
    hip_roll: 0.08
    hip_pitch: 0.08
    knee: 0.08
    ankle_pitch: 0.05
    ankle_roll: 0.05
  damping:                 # N·m·s/rad, joint viscous damping
    hip_yaw: 1.0
    hip_roll: 1.0
    hip_pitch: 1.0
    knee: 1.0
    ankle_pitch: 1.0
    ankle_roll: 1.0
  kp_scale: 1.0            # gain error of the drives: every kp times this (disturbance)
  lag_s: 0.0               # s; first-order drive lag on the target (0 = none; disturbance)
contact:                   # rubber cubes under the soles (they have geom priority)
  friction: 0.9            # sliding friction coefficient (floor gets the same)
  torsional_friction: 0.005
  rolling_friction: 0.0001
  timeconst_s: 0.015       # solref[0], s
  dampratio: 1.0           # solref[1]
  solimp: [0.6, 0.7, 0.002, 0.5, 2.0]   # d0, dwidth, width m, midpoint, power
  condim: 3
  impratio: 1.0            # friction-to-normal impedance ratio
  cone: pyramidal          # friction cone: pyramidal | elliptic
controller:                # open-loop controller loop (envs/controller.py)
  control_substeps: 10     # physics steps per control tick
  settle_s: 2.0            # s; settling at reset (the set-down sway must die out before I3)
  calibration_ticks: 100   # ticks standing still after settling: I3 gyro bias, I6 levelling
  joint_noise_rad: 0.0087  # uniform ± initial joint-angle noise (0.5°)
  torso_vel_noise: 0.02    # m/s uniform ± initial torso velocity noise
  velocity_feedforward: true     # lead servo targets by (kv/kp) x target velocity
  deflection_compensation: true  # offset servo targets by planned static torque / nominal kp
  dynamics_filter_iterations: 1  # multibody-ZMP correction rounds of the planned CoM (0 = off)
  com_iterations: 1        # quasi-Newton rounds mapping planned CoM to torso position (0.06 mm)
  fall_height: 0.45        # m; torso origin below this height: fallen
  fall_tilt: 0.785         # rad; torso tilt above this: fallen
  touchdown_tolerance: 0.05   # m; horizontal landing error for a step to count
  touchdown_check_s: 0.05     # s; delay after a planned touchdown before grading it
  touchdown_min_force: 20.0   # N; vertical force the landed foot must carry
