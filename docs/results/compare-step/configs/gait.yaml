# Programmed walk (envs/gait.py, GaitConfig): 40 kg, 1.2 m biped, hips 0.18 m apart.
# Load with GaitConfig.from_yaml("configs/gait.yaml"); any subset of keys may be given.
step_length: 0.15          # m; forward distance from one foothold to the next foothold of the
                           #   other foot. Advances are L/2, L, ..., L, L/2, 0 (the last step
                           #   closes the feet side by side); the walk covers (n_steps - 2) L.
step_width: 0.18           # m; lateral distance between the sole centres (left at +w/2).
step_time: 0.6             # s; one step = double support, then single support (swing).
double_support_ratio: 0.25 # share of step_time in double support, in (0, 1).
n_steps: 24                # number of swing phases, the closing step included (>= 1).
com_height: 0.70           # m; constant CoM height above the ground, z_c of the cart-table.
swing_height: 0.04         # m; swing-foot sole clearance at mid-swing.
settle_time: 1.0           # s; standing on both feet (ZMP midway) before the first step.
stop_time: 1.5             # s; from the last landing to the end, final double support included.
preview_time: 1.6          # s; ZMP preview horizon.
dt: 0.01                   # s; plan tick, the 100 Hz control tick.
preview_weight_q: 1.0      # weight Q on the ZMP tracking error.
preview_weight_r: 1.0e-6   # weight R on the jerk increment.
zmp_transition: smooth     # reference ZMP between the feet in double support: linear | smooth.
first_swing: left          # foot that swings first: left | right.
gravity: 9.81              # m/s^2.
touchdown_speed_zero: true # swing foot lifts off and lands with zero velocity and acceleration
                           #   (false: sin(pi s) height, vertical speed at lift-off/touchdown).
