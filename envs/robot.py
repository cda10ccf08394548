"""The biped's MuJoCo model: every name in one place, ids resolved once, config applied to a spec.

The robot (``envs/assets/biped.xml``) is built like the 2012 Bauman MSTU laboratory biped of
the paper: electro-hydraulic position-servo drives, a force-torque sensor (FTS) in each foot,
compliant feet made of four rubber cubes glued under the sole, a strapdown IMU in the torso.

Figures (nominal, all overridable from ``configs/robot.yaml`` through :class:`RobotConfig`):

- 1.21 m tall with straight legs, 40 kg: torso+pelvis one 24 kg body (CoM 0.12 m above the
  torso origin, which is 0.08 m above the hip centres); each leg 8 kg = hip yaw link 0.8,
  hip roll link 1.0, thigh 2.9, shank 1.8, ankle pitch link 0.4, ankle roll link 0.3,
  FTS housing 0.3, sole plate with cubes 0.5.
- Hips 0.18 m apart (y = ±0.09), thigh 0.32, shank 0.32, ankle axes 0.09 above the contact
  plane (ankle -> 0.03 -> sensor centre -> 0.06 -> contact plane). Hip axes yaw (z), roll (x),
  pitch (y) intersect; ankle pitch (y) and roll (x) intersect: closed-form IK.
- Sole 0.22 x 0.12 m; four 0.03 m cubes at its corners (centres at x = ±0.095, y = ±0.045).
  Cube contact: friction 0.9 (sliding), solref (0.015 s, damping ratio 1), solimp (0.6, 0.7,
  2 mm, 0.5, 2), condim 3, pyramidal cones; the cubes have geom priority so their parameters
  define the contact on any terrain. Resulting vertical stiffness (measured standing, in
  ``tests/test_model.py``): ≈5.6e5 N/m per foot, i.e. 0.35 mm sink under half the weight,
  ≈1.4e5 N/m per cube; with the cube centres ±0.045 m and ±0.095 m from the sole centre this
  is a roll stiffness ≈1.1e3 N·m/rad and a pitch stiffness ≈5e3 N·m/rad per foot (k·y², k·x²
  summed over the cubes; a linear estimate, MuJoCo's soft contact is not exactly a spring).
  The earlier, 5x stiffer contact (solimp 0.9/0.95) also walks, with 40 % more torso tilt.
- Position servos (MuJoCo ``position`` actuators): kp 3000 N·m/rad hip roll/pitch and knee,
  2500 ankle, 1500 hip yaw; kv 50/25/30 N·m·s/rad; force limits 250 N·m hip/knee, 150 ankle,
  100 hip yaw; armature 0.08 (0.05 yaw and ankle) kg·m²; joint damping 1 N·m·s/rad. Limited
  dynamic accuracy: ``servo.lag_s`` (first-order lag of the drive on its target, MuJoCo
  ``filterexact`` actuator dynamics, 0 = none) and ``servo.kp_scale`` (gain error).
- Physics: timestep 1 ms, integrator ``implicitfast`` (the stiff servo damping kv and joint
  damping are integrated implicitly, stable at 1 ms at a quarter of RK4's cost), pyramidal
  friction cones; control at 100 Hz = 10 substeps.

Collision bits: ground contype=1/conaffinity=1; cubes contype=2/conaffinity=1 (ground only);
links contype=4/conaffinity=1 (ground only, for fall detection; the legs never collide with
each other); visual geoms collide with nothing.

Force-torque sensors (SPEC F3, F4): the site ``{side}_fts`` sits on the sole body at the sensor
centre, axes aligned with the foot (frame D_j, R_Dj = I). MuJoCo reports the force the parent
(FTS housing, ankle side) exerts on the sole subtree, in the site frame; the ground-on-foot
wrench an ideal sensor measures is minus that (checked by ``tests/test_model.py``: standing
still, the two vertical forces sum to the weight above the soles).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from envs.sides import SIDES, side_index
from estimation.config import Config

IntArray = NDArray[np.int64]
FloatArray = NDArray[np.float64]

# --------------------------------------------------------------------------- names

LEG_JOINTS: tuple[str, ...] = (
    "hip_yaw",
    "hip_roll",
    "hip_pitch",
    "knee",
    "ankle_pitch",
    "ankle_roll",
)
LEG_LINKS: tuple[str, ...] = (
    "hip_yaw_link",
    "hip_roll_link",
    "thigh",
    "shank",
    "ankle_pitch_link",
    "ankle_roll_link",
    "fts",
    "sole",
)
N_CUBES = 4

TORSO_BODY = "torso"
ROOT_JOINT = "root"
FLOOR_GEOM = "floor"
IMU_SITE = "imu"
GYRO_SENSOR = "imu_gyro"
ACCEL_SENSOR = "imu_accel"
TRACK_CAMERA = "track"

# Collision bits (see module docstring): terrain geoms must use GROUND_* so the cubes touch them.
GROUND_CONTYPE = 1
GROUND_CONAFFINITY = 1

MODEL_PATH = Path(str(resources.files("envs.assets").joinpath("biped.xml")))


def joint_name(side: str, joint: str) -> str:
    """MuJoCo name of a leg joint (and of its actuator): ``f"{side}_{joint}"``."""
    return f"{side}_{joint}"


def link_name(side: str, link: str) -> str:
    return f"{side}_{link}"


def sole_body(side: str) -> str:
    return f"{side}_sole"


def fts_body(side: str) -> str:
    return f"{side}_fts"


def fts_site(side: str) -> str:
    return f"{side}_fts"


def sole_centre_site(side: str) -> str:
    """The sole centre on the contact plane: the foot's pole (SPEC D) and the planned point."""
    return f"{side}_sole_centre"


def fts_force_sensor(side: str) -> str:
    return f"{side}_fts_force"


def fts_torque_sensor(side: str) -> str:
    return f"{side}_fts_torque"


def cube_geom(side: str, k: int) -> str:
    return f"{side}_cube_{k}"


def sole_plate_geom(side: str) -> str:
    return f"{side}_sole_plate"


# --------------------------------------------------------------------------- configuration


class JointValues(Config):
    """One number per leg joint (the same on both legs)."""

    hip_yaw: float = Field(gt=0.0)
    hip_roll: float = Field(gt=0.0)
    hip_pitch: float = Field(gt=0.0)
    knee: float = Field(gt=0.0)
    ankle_pitch: float = Field(gt=0.0)
    ankle_roll: float = Field(gt=0.0)

    def get(self, joint: str) -> float:
        return float(getattr(self, joint))


class ServoConfig(Config):
    """Position-servo drives (electro-hydraulic, geared): gains, limits, limited accuracy."""

    kp: JointValues = JointValues(
        hip_yaw=1500.0,
        hip_roll=3000.0,
        hip_pitch=3000.0,
        knee=3000.0,
        ankle_pitch=2500.0,
        ankle_roll=2500.0,
    )
    kv: JointValues = JointValues(
        hip_yaw=30.0, hip_roll=50.0, hip_pitch=50.0, knee=50.0, ankle_pitch=25.0, ankle_roll=25.0
    )
    force_limit: JointValues = JointValues(
        hip_yaw=100.0,
        hip_roll=250.0,
        hip_pitch=250.0,
        knee=250.0,
        ankle_pitch=150.0,
        ankle_roll=150.0,
    )
    armature: JointValues = JointValues(
        hip_yaw=0.05, hip_roll=0.08, hip_pitch=0.08, knee=0.08, ankle_pitch=0.05, ankle_roll=0.05
    )
    damping: JointValues = JointValues(
        hip_yaw=1.0, hip_roll=1.0, hip_pitch=1.0, knee=1.0, ankle_pitch=1.0, ankle_roll=1.0
    )
    kp_scale: float = Field(default=1.0, gt=0.0, description="gain error: every kp times this")
    lag_s: float = Field(default=0.0, ge=0.0, description="first-order drive lag on the target, s")


class LegMasses(Config):
    """Link masses of one leg (kg); inertias scale with them."""

    hip_yaw_link: float = Field(default=0.8, gt=0.0)
    hip_roll_link: float = Field(default=1.0, gt=0.0)
    thigh: float = Field(default=2.9, gt=0.0)
    shank: float = Field(default=1.8, gt=0.0)
    ankle_pitch_link: float = Field(default=0.4, gt=0.0)
    ankle_roll_link: float = Field(default=0.3, gt=0.0)
    fts: float = Field(default=0.3, gt=0.0)
    sole: float = Field(default=0.5, gt=0.0)


class ContactConfig(Config):
    """Rubber-cube contact: friction and MuJoCo soft-constraint parameters."""

    friction: float = Field(default=0.9, gt=0.0, description="sliding friction coefficient")
    torsional_friction: float = Field(default=0.005, ge=0.0)
    rolling_friction: float = Field(default=0.0001, ge=0.0)
    timeconst_s: float = Field(
        default=0.015, gt=0.0, description="solref[0]: compliance time constant"
    )
    dampratio: float = Field(default=1.0, gt=0.0, description="solref[1]")
    solimp: tuple[float, float, float, float, float] = (0.6, 0.7, 0.002, 0.5, 2.0)
    condim: Literal[1, 3, 4, 6] = 3
    impratio: float = Field(
        default=1.0, gt=0.0, description="friction-to-normal impedance ratio (less creep)"
    )
    cone: Literal["pyramidal", "elliptic"] = "pyramidal"


class ControllerConfig(Config):
    """Open-loop controller loop (envs/controller.py): init, CoM mapping, grading thresholds."""

    control_substeps: int = Field(default=10, ge=1, description="physics steps per 100 Hz tick")
    calibration_ticks: int = Field(
        default=100, ge=1, description="ticks standing still after settling: I3 bias, I6 level"
    )
    settle_s: float = Field(
        default=2.0, ge=0.0, description="settling at reset: the set-down sway dies out before I3"
    )
    joint_noise_rad: float = Field(
        default=0.0087, ge=0.0, description="uniform ± initial joint noise"
    )
    torso_vel_noise: float = Field(
        default=0.02, ge=0.0, description="uniform ± initial torso velocity"
    )
    velocity_feedforward: bool = Field(
        default=True, description="lead the servo target by (kv/kp) x target velocity"
    )
    deflection_compensation: bool = Field(
        default=True, description="offset servo targets by planned static torque / kp"
    )
    dynamics_filter_iterations: int = Field(
        default=1, ge=0, description="multibody-ZMP correction rounds of the planned CoM"
    )
    com_iterations: int = Field(
        default=1, ge=0, description="torso-from-CoM quasi-Newton rounds (0.06 mm at 1)"
    )
    fall_height: float = Field(
        default=0.45, gt=0.0, description="torso origin below this: fallen, m"
    )
    fall_tilt: float = Field(
        default=0.785, gt=0.0, description="torso tilt above this: fallen, rad"
    )
    touchdown_tolerance: float = Field(
        default=0.05, gt=0.0, description="landing xy error for a step"
    )
    touchdown_check_s: float = Field(
        default=0.05, ge=0.0, description="delay after touchdown to grade"
    )
    touchdown_min_force: float = Field(default=20.0, ge=0.0, description="N on a landed foot")


class RobotConfig(Config):
    """Everything build_spec applies to the MJCF, plus the controller loop's parameters."""

    timestep: float = Field(default=0.001, gt=0.0, le=0.005)
    integrator: Literal["implicitfast", "implicit", "rk4", "euler"] = "implicitfast"
    torso_mass: float = Field(default=24.0, gt=0.0)
    leg_masses: LegMasses = LegMasses()
    servo: ServoConfig = ServoConfig()
    contact: ContactConfig = ContactConfig()
    controller: ControllerConfig = ControllerConfig()


_INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
}


# --------------------------------------------------------------------------- spec and model


def _set_mass(body: mujoco.MjsBody, mass: float) -> None:
    """Set a body's mass, scaling its inertia with it (same shape, same CoM)."""
    scale = mass / float(body.mass)
    body.mass = mass
    body.inertia = np.asarray(body.inertia) * scale


def build_spec(cfg: RobotConfig, path: str | Path | None = None) -> mujoco.MjSpec:
    """Load the MJCF as an editable :class:`mujoco.MjSpec` and apply ``cfg`` to it.

    Terrain and disturbance code may edit the returned spec (add geoms, change masses, ...)
    before ``spec.compile()``.
    """
    spec = mujoco.MjSpec.from_file(str(path or MODEL_PATH))
    spec.option.timestep = cfg.timestep
    spec.option.integrator = _INTEGRATORS[cfg.integrator]
    spec.option.impratio = cfg.contact.impratio
    spec.option.cone = (
        mujoco.mjtCone.mjCONE_ELLIPTIC
        if cfg.contact.cone == "elliptic"
        else mujoco.mjtCone.mjCONE_PYRAMIDAL
    )
    _set_mass(spec.body(TORSO_BODY), cfg.torso_mass)
    servo = cfg.servo
    contact = cfg.contact
    friction = [contact.friction, contact.torsional_friction, contact.rolling_friction]
    for side in SIDES:
        for link in LEG_LINKS:
            _set_mass(spec.body(link_name(side, link)), float(getattr(cfg.leg_masses, link)))
        for joint in LEG_JOINTS:
            name = joint_name(side, joint)
            jnt = spec.joint(name)
            jnt.armature = servo.armature.get(joint)
            jnt.damping = [servo.damping.get(joint), 0.0, 0.0]
            act = spec.actuator(name)
            kp = servo.kp.get(joint) * servo.kp_scale
            kv = servo.kv.get(joint)
            act.gainprm[0] = kp
            act.biasprm[1] = -kp
            act.biasprm[2] = -kv
            limit = servo.force_limit.get(joint)
            act.forcerange = [-limit, limit]
            if servo.lag_s > 0.0:
                act.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
                act.dynprm[0] = servo.lag_s
            else:
                act.dyntype = mujoco.mjtDyn.mjDYN_NONE
        for k in range(N_CUBES):
            geom = spec.geom(cube_geom(side, k))
            geom.friction = friction
            geom.solref = [contact.timeconst_s, contact.dampratio]
            geom.solimp = list(contact.solimp)
            geom.condim = contact.condim
    spec.geom(FLOOR_GEOM).friction = friction
    return spec


def load_model(cfg: RobotConfig | None = None) -> mujoco.MjModel:
    """Compile the configured robot on flat ground."""
    return build_spec(cfg or RobotConfig()).compile()


# --------------------------------------------------------------------------- ids


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    index = int(mujoco.mj_name2id(model, obj, name))
    if index < 0:
        raise ValueError(f"model has no {obj.name.removeprefix('mjOBJ_').lower()} named {name!r}")
    return index


@dataclass(frozen=True)
class RobotIds:
    """Every id and address the code needs, resolved by name once (rows: left, right).

    Attributes
    ----------
    torso_body, imu_site, floor_geom : int
    root_qpos, root_qvel : int
        Addresses of the free joint (qpos: xyz + quaternion wxyz; qvel: world linear velocity
        then body-frame angular velocity).
    joint_ids, joint_qpos, joint_qvel, actuator_ids : (2, 6) int arrays, joints in LEG_JOINTS
        order.
    sole_bodies, fts_bodies, fts_sites, sole_centre_sites : (2,) int arrays
    cube_geoms : (2, 4) int array
    foot_geoms : tuple of two frozensets, every geom of each sole body (cubes and plate)
    foot_of_geom : (ngeom,) int array, 0 / 1 for a geom of the left / right sole body, else -1
    gyro_adr, accel_adr : int, sensordata addresses (3 values each)
    fts_force_adr, fts_torque_adr : (2,) int arrays, sensordata addresses (3 values each)
    fts_index : (2, 6) int array, sensordata indices of each FTS (force; torque)
    """

    torso_body: int
    imu_site: int
    floor_geom: int
    root_qpos: int
    root_qvel: int
    joint_ids: IntArray
    joint_qpos: IntArray
    joint_qvel: IntArray
    actuator_ids: IntArray
    sole_bodies: IntArray
    fts_bodies: IntArray
    fts_sites: IntArray
    sole_centre_sites: IntArray
    cube_geoms: IntArray
    foot_geoms: tuple[frozenset[int], frozenset[int]]
    foot_of_geom: IntArray
    gyro_adr: int
    accel_adr: int
    fts_force_adr: IntArray
    fts_torque_adr: IntArray
    fts_index: IntArray

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> RobotIds:
        obj = mujoco.mjtObj
        joint_ids = np.array(
            [[_id(model, obj.mjOBJ_JOINT, joint_name(s, j)) for j in LEG_JOINTS] for s in SIDES]
        )
        sole_bodies = np.array([_id(model, obj.mjOBJ_BODY, sole_body(s)) for s in SIDES])
        root = _id(model, obj.mjOBJ_JOINT, ROOT_JOINT)

        def sensor_adr(name: str) -> int:
            return int(model.sensor_adr[_id(model, obj.mjOBJ_SENSOR, name)])

        foot_geoms = tuple(
            frozenset(int(g) for g in np.flatnonzero(model.geom_bodyid == b)) for b in sole_bodies
        )
        force_adr = np.array([sensor_adr(fts_force_sensor(s)) for s in SIDES])
        torque_adr = np.array([sensor_adr(fts_torque_sensor(s)) for s in SIDES])
        foot_of_geom = np.full(model.ngeom, -1, dtype=np.int64)
        for j, geoms in enumerate(foot_geoms):
            foot_of_geom[sorted(geoms)] = j
        return cls(
            torso_body=_id(model, obj.mjOBJ_BODY, TORSO_BODY),
            imu_site=_id(model, obj.mjOBJ_SITE, IMU_SITE),
            floor_geom=_id(model, obj.mjOBJ_GEOM, FLOOR_GEOM),
            root_qpos=int(model.jnt_qposadr[root]),
            root_qvel=int(model.jnt_dofadr[root]),
            joint_ids=joint_ids,
            joint_qpos=np.asarray(model.jnt_qposadr[joint_ids], dtype=np.int64),
            joint_qvel=np.asarray(model.jnt_dofadr[joint_ids], dtype=np.int64),
            actuator_ids=np.array(
                [
                    [_id(model, obj.mjOBJ_ACTUATOR, joint_name(s, j)) for j in LEG_JOINTS]
                    for s in SIDES
                ]
            ),
            sole_bodies=sole_bodies,
            fts_bodies=np.array([_id(model, obj.mjOBJ_BODY, fts_body(s)) for s in SIDES]),
            fts_sites=np.array([_id(model, obj.mjOBJ_SITE, fts_site(s)) for s in SIDES]),
            sole_centre_sites=np.array(
                [_id(model, obj.mjOBJ_SITE, sole_centre_site(s)) for s in SIDES]
            ),
            cube_geoms=np.array(
                [
                    [_id(model, obj.mjOBJ_GEOM, cube_geom(s, k)) for k in range(N_CUBES)]
                    for s in SIDES
                ]
            ),
            foot_geoms=(foot_geoms[0], foot_geoms[1]),
            foot_of_geom=foot_of_geom,
            gyro_adr=sensor_adr(GYRO_SENSOR),
            accel_adr=sensor_adr(ACCEL_SENSOR),
            fts_force_adr=force_adr,
            fts_torque_adr=torque_adr,
            fts_index=np.array(
                [
                    [*range(force, force + 3), *range(torque, torque + 3)]
                    for force, torque in zip(force_adr.tolist(), torque_adr.tolist(), strict=True)
                ],
                dtype=np.int64,
            ),
        )


# --------------------------------------------------------------------------- true wrenches


def sensor_offsets(model: mujoco.MjModel, ids: RobotIds) -> FloatArray:
    """(2, 3) each foot's sensor centre relative to its sole centre, in the sole frame.

    Both sites sit in the sole body, so this is a constant of the model: the lever that
    carries a sensor-frame moment down to the sole centre (the pole of SPEC D).
    """
    return np.asarray(
        model.site_pos[ids.fts_sites] - model.site_pos[ids.sole_centre_sites], dtype=np.float64
    )


def fts_true_wrench(sensordata: FloatArray, ids: RobotIds, side: str) -> FloatArray:
    """Wrench an ideal foot FTS measures: ground on foot, sensor frame D_j, about its centre.

    This is the wrench the sole transmits to the ankle through the sensor (SPEC F3's ᴰF_j):
    the ground's wrench on the sole minus the sole's own weight and inertia (0.5 kg). MuJoCo's
    force/torque sensors on the sole-body site report the parent's (ankle side's) action on
    the sole, so the ground-on-foot reading is their negative. ``sensordata`` is MuJoCo's
    sensor vector after ``mj_forward``/``mj_step`` (``data.sensordata``) or its mean over a
    control tick.

    Returns
    -------
    (6,) array ``(Fx, Fy, Fz, Mx, My, Mz)`` in N and N·m.
    """
    return -np.asarray(sensordata[ids.fts_index[side_index(side)]], dtype=np.float64)


_PYRAMIDAL = int(mujoco.mjtCone.mjCONE_PYRAMIDAL)
_SIDE_ROWS = np.arange(2)[:, None]  # [left, right] against a row of contacts
_YZX, _ZXY = [1, 2, 0], [2, 0, 1]  # the cross product's index orders


def _cross_sum(levers: FloatArray, forces: FloatArray) -> FloatArray:
    """Σ levers[i] × forces[i] (cheaper than np.cross on the 100 Hz path)."""
    x, y, z = levers.T
    fx, fy, fz = forces.T
    return np.array([float(y @ fz - z @ fy), float(z @ fx - x @ fz), float(x @ fy - y @ fx)])


def contact_local_forces(model: mujoco.MjModel, data: mujoco.MjData, rows: IntArray) -> FloatArray:
    """``mj_contactForce`` of the contacts ``rows`` at once: (n, 6) in each contact's frame.

    The decoding ``mj_contactForce`` does, vectorised over contacts (``tests/
    test_contact_wrenches.py`` compares it with MuJoCo's): an excluded contact
    (``efc_address < 0``) has no force; a pyramidal cone's ``2 (dim - 1)`` edge forces f give
    the normal ``Σ f`` and tangential ``(f_2i − f_2i+1) μ_i``; an elliptic cone's ``dim`` rows
    are the force itself. Unused components are zero.
    """
    contact = data.contact
    local = np.zeros((rows.size, 6))
    address = contact.efc_address[rows]
    dims = contact.dim[rows]
    efc = data.efc_force
    pyramidal = int(model.opt.cone) == _PYRAMIDAL  # (an int compare: the enum's costs ~1 µs)
    addresses, dim_list = address.tolist(), dims.tolist()
    first = dim_list[0]
    if min(addresses) >= 0 and min(dim_list) == first == max(dim_list):
        groups: list[tuple[int, NDArray[np.intp] | slice]] = [(first, slice(None))]  # usual
    else:
        active = address >= 0
        groups = [
            (dim, np.flatnonzero(active & (dims == dim)))
            for dim in sorted(set(dims[active].tolist()))
        ]
    for dim, group in groups:
        start = address[group]
        if not pyramidal:
            local[group, :dim] = efc[start[:, None] + np.arange(dim)]
        elif dim == 1:
            local[group, 0] = efc[start]
        else:
            edges = efc[start[:, None] + np.arange(2 * (dim - 1))]
            local[group, 0] = edges.sum(axis=1)
            friction = contact.friction[rows[group], : dim - 1]
            local[group, 1:dim] = (edges[:, 0::2] - edges[:, 1::2]) * friction
    return local


def contact_wrenches(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: RobotIds,
    about: Literal["fts", "sole_centre"] = "fts",
    frame: Literal["sensor", "world"] = "sensor",
) -> FloatArray:
    """True ground-on-foot wrenches (2, 6) [left, right] from the contact solver.

    Sums the contact forces of every contact of a geom of each sole body (the four cubes,
    and the plate if it ever touches), as a force on the foot: one vectorised pass over the
    contacts for both feet (:func:`contact_wrench` for one foot).

    Parameters
    ----------
    about : "fts" (sensor centre, the default) or "sole_centre" (the pole on the contact
        plane, SPEC D).
    frame : "sensor" (foot axes, D_j; the default) or "world".

    Returns
    -------
    (2, 6) array, rows (force; moment about the chosen point) in the chosen frame; a foot
    without contacts has a zero row.
    """
    if about not in ("fts", "sole_centre") or frame not in ("sensor", "world"):
        raise ValueError(f"about/frame must be fts|sole_centre / sensor|world: {about}, {frame}")
    if data.ncon == 0:
        return np.zeros((2, 6))
    contact = data.contact
    owner = ids.foot_of_geom[contact.geom]  # (ncon, 2): side of geom1 / geom2, -1 if none
    rows = np.flatnonzero(owner.max(axis=1) >= 0)
    if rows.size == 0:
        return np.zeros((2, 6))
    owner = owner[rows]
    # sign[j, k]: contact k's force counted on foot j, as ground on foot; the force is
    # geom1's on geom2, so it is flipped where the foot is geom1 (that wins over geom2)
    sign = np.where(owner[:, 0] == _SIDE_ROWS, -1.0, owner[:, 1] == _SIDE_ROWS)
    local = contact_local_forces(model, data, rows)
    axes = contact.frame[rows].reshape(-1, 3, 3)  # rows: normal, tangent 1, tangent 2 (world)
    # each contact's force and torsion in world axes, by one einsum (the sums of two)
    world = np.einsum("nki,nij->nkj", local.reshape(-1, 2, 3), axes)
    forces, torsions = world[:, 0], world[:, 1]
    # Σ s (p − c) × f = Σ s (p × f) − c × Σ s f, with c the point of each foot; p × f
    # componentwise in np.cross's operation order (y fz − z fy, z fx − x fz, x fy − y fx)
    pos = contact.pos[rows]
    torsions += pos[:, _YZX] * forces[:, _ZXY] - pos[:, _ZXY] * forces[:, _YZX]
    out = np.concatenate([sign @ forces, sign @ torsions], axis=1)
    sites = ids.fts_sites if about == "fts" else ids.sole_centre_sites
    for j, ((cx, cy, cz), (sx, sy, sz, mx, my, mz)) in enumerate(
        zip(data.site_xpos[sites].tolist(), out.tolist(), strict=True)
    ):
        out[j, 3:] = (mx - (cy * sz - cz * sy), my - (cz * sx - cx * sz), mz - (cx * sy - cy * sx))
    if frame == "sensor":
        # Rᵀ F and Rᵀ M of both feet by one stacked matmul: per vector the BLAS call Rᵀ @ v
        rot_t = data.site_xmat[ids.fts_sites].reshape(2, 1, 3, 3).transpose(0, 1, 3, 2)
        out = (rot_t @ out.reshape(2, 2, 3, 1)).reshape(2, 6)
    return out


def contact_wrench(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: RobotIds,
    side: str,
    about: Literal["fts", "sole_centre"] = "fts",
    frame: Literal["sensor", "world"] = "sensor",
) -> FloatArray:
    """True ground-on-foot wrench of one foot from the contact solver (:func:`contact_wrenches`).

    Returns
    -------
    (6,) array (force; moment about the chosen point) in the chosen frame.
    """
    j = side_index(side)
    return contact_wrenches(model, data, ids, about, frame)[j].copy()
