"""Every flat vector that crosses into or out of a kernel, declared once, field by field.

A kernel takes its settings as one float64 vector and writes its results into one buffer:
numba compiles scalar reads at constant offsets (``p[C_GAIN]``) into plain loads, where a
dataclass or a dict would cost an unboxing per call. The offsets are where a silent bug
would hide: a setting packed one place off reads as another setting. So each vector is a
:class:`Layout`, an ordered tuple of named fields with their sizes, and both sides read it:

- the packers (``envs/sensing.py``, ``envs/correction_stage.py``, :func:`leg_constants`)
  build a vector by field name with :meth:`Layout.pack`, which raises a ``ValueError``
  naming the field for a missing, unknown or wrongly sized setting;
- the kernels read the module-level offsets below, computed from the same layouts at import
  (numba freezes module-level ints into the compiled code as constants);
- the callers that unpack a result buffer take :meth:`Layout.view` of a field by name.

Changing a layout changes every kernel's compiled code: the kernels' on-disk cache is
stamped with the whole package's sources (``envs/kernels/runtime.py``), not one file's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from envs.kinematics import LegGeometry

FloatArray = NDArray[np.float64]
Scalar = TypeVar("Scalar", bound=np.generic)


@dataclass(frozen=True)
class Field:
    """One named run of ``size`` values at ``offset`` in a :class:`Layout`."""

    name: str
    size: int
    offset: int

    @property
    def span(self) -> slice:
        return slice(self.offset, self.offset + self.size)


class Layout:
    """An ordered tuple of named fields of a flat vector; the offsets follow from the sizes.

    Parameters
    ----------
    name
        What the vector is (in error messages).
    fields
        ``(name, size)`` in vector order; names unique, sizes positive.
    """

    def __init__(self, name: str, fields: tuple[tuple[str, int], ...]) -> None:
        self.name = name
        offset = 0
        declared: dict[str, Field] = {}
        for field_name, size in fields:
            if field_name in declared:
                raise ValueError(f"{name}: field {field_name!r} declared twice")
            if size < 1:
                raise ValueError(f"{name}: field {field_name!r} has size {size}")
            declared[field_name] = Field(field_name, size, offset)
            offset += size
        self.fields: Mapping[str, Field] = declared
        self.size = offset
        self._spans = {field_name: field.span for field_name, field in declared.items()}

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, size={self.size})"

    def offset(self, name: str) -> int:
        """Where field ``name`` starts (``ValueError`` naming an unknown field)."""
        return self._field(name).offset

    def view(self, buffer: NDArray[Scalar], name: str) -> NDArray[Scalar]:
        """Field ``name`` of a (``size``,) buffer of this layout: a flat view (no copy).

        Per tick, on the buffer the caller made of this size: no shape check here.
        """
        span = self._spans.get(name)
        if span is None:
            span = self._field(name).span  # raises, naming the field
        return buffer[span]

    def pack(self, values: Mapping[str, ArrayLike]) -> FloatArray:
        """The vector of these ``values`` by field name, as float64 (booleans as 1.0/0.0).

        Raises
        ------
        ValueError
            Naming the layout and the field: a field without a value, a value for no field,
            or a value whose size is not its field's.
        """
        missing = [name for name in self.fields if name not in values]
        unknown = [name for name in values if name not in self.fields]
        if missing or unknown:
            parts = [f"missing {missing}"] if missing else []
            parts += [f"unknown {unknown}"] if unknown else []
            raise ValueError(f"{self.name}: " + "; ".join(parts))
        packed = np.empty(self.size)
        for name, field in self.fields.items():
            value = np.asarray(values[name], dtype=np.float64).ravel()
            if value.size != field.size:
                raise ValueError(
                    f"{self.name}: field {name!r} takes {field.size} values, got {value.size}"
                )
            packed[field.span] = value
        return packed

    def _field(self, name: str) -> Field:
        field = self.fields.get(name)
        if field is None:
            raise ValueError(f"{self.name}: no field {name!r} (fields: {list(self.fields)})")
        return field


# ---------------------------------------------------------------------------------------------
# the leg geometry (envs.kinematics.LegGeometry.constants; kernels.kinematics)
# ---------------------------------------------------------------------------------------------

GEOMETRY = Layout(
    "leg geometry",
    (
        ("hip", 6),  # left hip (x, y, z), right hip (x, y, z), torso frame
        ("thigh", 1),
        ("shank", 1),
        ("ankle_height", 1),
        ("max_reach", 1),
        ("min_reach", 1),
        ("low", 6),  # joint limits, robot.LEG_JOINTS order
        ("high", 6),
    ),
)
GEOMETRY_SIZE = GEOMETRY.size
G_HIP = GEOMETRY.offset("hip")
G_THIGH = GEOMETRY.offset("thigh")
G_SHANK = GEOMETRY.offset("shank")
G_HEIGHT = GEOMETRY.offset("ankle_height")
G_MAX = GEOMETRY.offset("max_reach")
G_MIN = GEOMETRY.offset("min_reach")
G_LOW = GEOMETRY.offset("low")
G_HIGH = GEOMETRY.offset("high")


def leg_constants(geometry: LegGeometry) -> FloatArray:
    """The scalars of ``envs.kinematics.LegGeometry.constants`` as a :data:`GEOMETRY` vector."""
    k = geometry.constants
    return GEOMETRY.pack(
        {
            "hip": [*k.hip["left"], *k.hip["right"]],
            "thigh": k.thigh,
            "shank": k.shank,
            "ankle_height": k.ankle_height,
            "max_reach": k.max_reach,
            "min_reach": k.min_reach,
            "low": k.low,
            "high": k.high,
        }
    )


# ---------------------------------------------------------------------------------------------
# the sensor hardware's settings and drawn errors (envs.sensing packs at reset; kernels.sensors)
# ---------------------------------------------------------------------------------------------

SENSORS = Layout(
    "sensor models",
    (
        ("k_alpha", 3),  # the gyro's I4 cross-axis factors
        ("omega_max", 3),  # the gimbal stop, rad/s
        ("gyro_bias", 3),
        ("gyro_zero", 3),
        ("gyro_gain_pos", 3),  # the true gains, rad/s per code
        ("gyro_gain_neg", 3),
        ("accel_scale", 3),
        ("accel_offset", 3),
        ("accel_zero", 3),
        ("accel_gain", 3),
        ("accel_noise", 1),
        ("accel_range", 1),
        ("imu_top", 1),  # the IMU ADC's top code
        ("fts_gain", 16),  # true gains, left foot's 8 then the right's
        ("fts_zero", 16),  # true zero codes, the same order
        ("fts_noise", 1),
        ("fts_limit", 1),  # F5: the overload stop's force per vertical beam
        ("fts_top", 1),
        ("drift_decay", 1),  # the gyro drift's per-tick factors (GyroModel.step_factors)
        ("drift_step_std", 1),
        ("gyro_noise", 1),
        # switches (1.0 on)
        ("cross_axis", 1),
        ("gimbal_stop", 1),
        ("drift", 1),
        ("gyro_noise_on", 1),
        ("accel_noise_on", 1),
        ("fts_noise_on", 1),
        ("overload_stop", 1),
    ),
)
S_K_ALPHA = SENSORS.offset("k_alpha")
S_OMEGA_MAX = SENSORS.offset("omega_max")
S_BIAS = SENSORS.offset("gyro_bias")
S_GYRO_ZERO = SENSORS.offset("gyro_zero")
S_GAIN_POS = SENSORS.offset("gyro_gain_pos")
S_GAIN_NEG = SENSORS.offset("gyro_gain_neg")
S_SCALE = SENSORS.offset("accel_scale")
S_OFFSET = SENSORS.offset("accel_offset")
S_ACCEL_ZERO = SENSORS.offset("accel_zero")
S_ACCEL_GAIN = SENSORS.offset("accel_gain")
S_ACCEL_NOISE = SENSORS.offset("accel_noise")
S_ACCEL_RANGE = SENSORS.offset("accel_range")
S_IMU_TOP = SENSORS.offset("imu_top")
S_FTS_GAIN = SENSORS.offset("fts_gain")
S_FTS_ZERO = SENSORS.offset("fts_zero")
S_FTS_NOISE = SENSORS.offset("fts_noise")
S_FTS_LIMIT = SENSORS.offset("fts_limit")
S_FTS_TOP = SENSORS.offset("fts_top")
S_DECAY = SENSORS.offset("drift_decay")
S_STEP_STD = SENSORS.offset("drift_step_std")
S_GYRO_NOISE = SENSORS.offset("gyro_noise")
S_CROSS_AXIS = SENSORS.offset("cross_axis")
S_GIMBAL_STOP = SENSORS.offset("gimbal_stop")
S_DRIFT = SENSORS.offset("drift")
S_GYRO_NOISE_ON = SENSORS.offset("gyro_noise_on")
S_ACCEL_NOISE_ON = SENSORS.offset("accel_noise_on")
S_FTS_NOISE_ON = SENSORS.offset("fts_noise_on")
S_OVERLOAD_STOP = SENSORS.offset("overload_stop")

# ---------------------------------------------------------------------------------------------
# the estimators' settings (envs.sensing packs from their public calibrations)
# ---------------------------------------------------------------------------------------------

ATTITUDE = Layout(
    "attitude estimator",
    (
        ("accel_zero", 3),
        ("accel_gain", 3),
        ("gyro_zero", 3),
        ("gyro_gain_pos", 3),
        ("gyro_gain_neg", 3),
        ("omega_max", 3),  # the range check
        ("k_alpha", 3),  # I4
        ("full_scale", 1),
        ("vertical_window", 1),  # I8's average, s
        ("vertical_gain", 1),
        ("online_bias_gain", 1),  # k_b (0: off, the paper's I8)
        ("online_bias_limit", 1),
        ("bias_compensation", 1),  # switches (1.0 on): I3, I4, I8
        ("cross_axis_correction", 1),
        ("vertical_correction", 1),
    ),
)
A_ACCEL_ZERO = ATTITUDE.offset("accel_zero")
A_ACCEL_GAIN = ATTITUDE.offset("accel_gain")
A_GYRO_ZERO = ATTITUDE.offset("gyro_zero")
A_GAIN_POS = ATTITUDE.offset("gyro_gain_pos")
A_GAIN_NEG = ATTITUDE.offset("gyro_gain_neg")
A_OMEGA_MAX = ATTITUDE.offset("omega_max")
A_K_ALPHA = ATTITUDE.offset("k_alpha")
A_FULL_SCALE = ATTITUDE.offset("full_scale")
A_WINDOW = ATTITUDE.offset("vertical_window")
A_GAIN = ATTITUDE.offset("vertical_gain")
A_BIAS_GAIN = ATTITUDE.offset("online_bias_gain")
A_BIAS_LIMIT = ATTITUDE.offset("online_bias_limit")
A_BIAS_COMPENSATION = ATTITUDE.offset("bias_compensation")
A_CROSS_AXIS = ATTITUDE.offset("cross_axis_correction")
A_VERTICAL = ATTITUDE.offset("vertical_correction")

FOOT_SENSOR = Layout(
    "foot sensor",
    (
        ("zero_codes", 8),  # F1's C0
        ("gains", 8),  # F2
        ("matrix", 48),  # F3's K, (6, 8) row-major
        ("full_scale", 1),  # F5
        ("stuck_ticks", 1),  # 0: no stuck detection
    ),
)
F_ZERO = FOOT_SENSOR.offset("zero_codes")
F_GAIN = FOOT_SENSOR.offset("gains")
F_MATRIX = FOOT_SENSOR.offset("matrix")
F_FULL_SCALE = FOOT_SENSOR.offset("full_scale")
F_STUCK = FOOT_SENSOR.offset("stuck_ticks")

FRAMES = Layout(
    "frame constants",
    (
        ("geometry", GEOMETRY.size),  # a GEOMETRY vector
        ("imu", 3),  # the IMU in the torso frame
        ("sensor_offset", 6),  # each foot sensor's centre from its sole centre, left then right
    ),
)
E_GEOMETRY = FRAMES.offset("geometry")
E_IMU = FRAMES.offset("imu")
E_OFFSET = FRAMES.offset("sensor_offset")

# the estimation stage's results (floats): R_n, ω, q, bias; per foot wrench and beam forces;
# sole positions, rotations and wrenches in the world
ESTIMATE = Layout(
    "estimate",
    (
        ("rotation", 9),
        ("omega", 3),
        ("specific_force", 3),
        ("bias", 3),
        ("left_wrench", 6),
        ("left_beams", 8),
        ("right_wrench", 6),
        ("right_beams", 8),
        ("sole_pos", 6),
        ("sole_rot", 18),
        ("wrench_world", 12),
    ),
)
E_ROTATION = ESTIMATE.offset("rotation")
E_OMEGA = ESTIMATE.offset("omega")
E_Q = ESTIMATE.offset("specific_force")
E_BIAS = ESTIMATE.offset("bias")
E_LEFT_WRENCH = ESTIMATE.offset("left_wrench")
E_LEFT_BEAMS = ESTIMATE.offset("left_beams")
E_RIGHT_WRENCH = ESTIMATE.offset("right_wrench")
E_RIGHT_BEAMS = ESTIMATE.offset("right_beams")
E_SOLE_POS = ESTIMATE.offset("sole_pos")
E_SOLE_ROT = ESTIMATE.offset("sole_rot")
E_WORLD = ESTIMATE.offset("wrench_world")

# ... and its flags (bools): rate saturated; per foot saturated channels, then stuck ones
FLAGS = Layout(
    "estimate flags",
    (
        ("rate_saturated", 3),
        ("left_saturated", 8),
        ("right_saturated", 8),
        ("left_stuck", 8),
        ("right_stuck", 8),
    ),
)
B_RATE = FLAGS.offset("rate_saturated")
B_LEFT_SATURATED = FLAGS.offset("left_saturated")
B_RIGHT_SATURATED = FLAGS.offset("right_saturated")
B_LEFT_STUCK = FLAGS.offset("left_stuck")
B_RIGHT_STUCK = FLAGS.offset("right_stuck")

# ---------------------------------------------------------------------------------------------
# the paper's correctors' settings (envs.correction_stage packs from their public settings)
# ---------------------------------------------------------------------------------------------

CORRECTION = Layout(
    "paper correction",
    (
        ("k_max", 2),  # D7/D8 margins k_o,max, k_n,max
        ("force_l", 1),  # switches (1.0 on): D4, D6, D7, D8
        ("moment_l", 1),
        ("moment_m", 1),
        ("moment_n", 1),
        ("gain", 1),  # the time law
        ("leak_time", 1),
        ("release_time", 1),
        ("reset", 1),  # 1.0: "reset" when inactive, 0.0: "decay"
        ("limit", 2),  # (m, rad)
        ("rate", 2),  # (m/s, rad/s)
        ("lmn_diagonal", 1),  # 1.0 when C⁻¹ is diagonal (correction.lmn._Compliance's shortcut)
        ("lmn_compliance", 36),  # C⁻¹ row-major
        ("stabiliser_enabled", 1),  # S1-S2
        ("kp", 1),
        ("kd", 1),
        ("max_moment", 1),
        ("max_rotation", 1),
        ("max_rate", 1),
        ("stabiliser_diagonal", 1),
        ("stabiliser_compliance", 36),
        # 2.0: the exponent of ``m ** 2``, read from memory so that LLVM cannot turn the pow
        # into a product (kernels.scalars.moment_norm)
        ("square_exponent", 1),
    ),
)
C_K_MAX = CORRECTION.offset("k_max")
C_FORCE_L = CORRECTION.offset("force_l")
C_MOMENT_L = CORRECTION.offset("moment_l")
C_MOMENT_M = CORRECTION.offset("moment_m")
C_MOMENT_N = CORRECTION.offset("moment_n")
C_GAIN = CORRECTION.offset("gain")
C_LEAK = CORRECTION.offset("leak_time")
C_RELEASE = CORRECTION.offset("release_time")
C_RESET = CORRECTION.offset("reset")
C_LIMIT = CORRECTION.offset("limit")
C_RATE = CORRECTION.offset("rate")
C_DIAGONAL = CORRECTION.offset("lmn_diagonal")
C_COMPLIANCE = CORRECTION.offset("lmn_compliance")
C_S_ENABLED = CORRECTION.offset("stabiliser_enabled")
C_S_KP = CORRECTION.offset("kp")
C_S_KD = CORRECTION.offset("kd")
C_S_MAX_MOMENT = CORRECTION.offset("max_moment")
C_S_MAX_ROTATION = CORRECTION.offset("max_rotation")
C_S_MAX_RATE = CORRECTION.offset("max_rate")
C_S_DIAGONAL = CORRECTION.offset("stabiliser_diagonal")
C_S_COMPLIANCE = CORRECTION.offset("stabiliser_compliance")
C_SQUARE_EXPONENT = CORRECTION.offset("square_exponent")

# ---------------------------------------------------------------------------------------------
# the truth record's copies (envs.physics.PhysicsStage.truth; kernels.physics.truth_gather)
# ---------------------------------------------------------------------------------------------

TRUTH = Layout(
    "truth record",
    (
        ("torso_pos", 3),
        ("torso_rot", 9),
        ("torso_vel", 3),
        ("com", 3),
        ("foot_pos", 6),
        ("foot_rot", 18),
        ("fts_wrench", 12),
    ),
)
T_TORSO_POS = TRUTH.offset("torso_pos")
T_TORSO_ROT = TRUTH.offset("torso_rot")
T_TORSO_VEL = TRUTH.offset("torso_vel")
T_COM = TRUTH.offset("com")
T_FOOT_POS = TRUTH.offset("foot_pos")
T_FOOT_ROT = TRUTH.offset("foot_rot")
T_FTS = TRUTH.offset("fts_wrench")
