"""The sensing stage of a control tick: simulator truth -> raw codes -> the paper's estimates.

This is the only place where the controller's *observations* touch simulator truth, and it
touches it exactly as the hardware would: the true foot wrenches, body rate and specific
force go through the forward models of ``envs/sensors.py`` to ADC codes, and everything the
controller (and a policy) sees afterwards is what ``estimation/`` makes of those codes:

- F1-F3: each foot's 8 codes -> sensor-frame wrench (``FootSensorProcessor``);
- I1-I8: gyro and accelerometer codes -> torso orientation R_n (``AttitudeEstimator``);
- the sensor frames in the world: R_n times the leg's forward kinematics at the *commanded*
  joint angles (the controller's own state, no encoders needed with stiff position servos);
- F4-style transfer of each wrench to the world frame, about its own sole centre (the pole
  of SPEC D), which is what the lmn corrector and the Kajita stabiliser consume.

Calibration at reset, as on the real robot before a run: zero codes of each foot sensor
are read with the feet unloaded (F1's zero codes), the gyro bias is averaged over the ticks
of standing still before the walk (I3), and R_n is levelled from the accelerometer mean over
the same ticks (I6).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray
from pydantic import Field

from envs import kernels, kinematics, robot
from envs.kernels import layouts
from envs.kernels.sensing import estimate_tick
from envs.kernels.sensors import sensor_codes
from envs.sensors import AccelModel, FootSensorModel, GyroModel, SensorErrors
from estimation.attitude import AttitudeConfig, AttitudeEstimate, AttitudeEstimator
from estimation.checks import finite_array
from estimation.config import Config
from estimation.fts import FootSensorProcessor, FootWrench, FtsCalibration
from estimation.ins import ImuCalibration
from estimation.ins import specific_force as specific_force_of

FloatArray = NDArray[np.float64]
# the compiled stage's result buffers, field by field (looked up once: the unpacking is per tick)
_NUMBER = {name: field.span for name, field in layouts.ESTIMATE.fields.items()}
_FLAG = {name: field.span for name, field in layouts.FLAGS.fields.items()}


class SensingConfig(Config):
    """Sensor hardware, its errors and the estimators' settings (configs/sensors.yaml)."""

    ideal: bool = Field(default=False, description="all sensor errors off (tests, baselines)")
    errors: SensorErrors = Field(default_factory=SensorErrors)
    fts: FtsCalibration = Field(default_factory=FtsCalibration)
    imu: ImuCalibration = Field(default_factory=ImuCalibration)
    attitude: AttitudeConfig = Field(default_factory=AttitudeConfig)
    zero_calibration_samples: int = Field(default=50, ge=1, description="F1 zero codes, unloaded")

    @property
    def sensor_errors(self) -> SensorErrors:
        return SensorErrors.ideal() if self.ideal else self.errors

    @property
    def effective_attitude(self) -> AttitudeConfig:
        """The estimator settings; ideal gyros have no cross-axis error for I4 to undo."""
        if self.ideal:
            return self.attitude.model_copy(update={"cross_axis_correction": False})
        return self.attitude


@dataclass(frozen=True)
class RawCodes:
    """One tick of the hardware's ADC codes: what the paper's processing starts from."""

    gyro: FloatArray  # (3,)
    accel: FloatArray  # (3,)
    fts: FloatArray  # (2, 8) [left, right]


@dataclass(frozen=True)
class CodeScales:
    """What a sensor fault needs of the hardware (``envs/disturbances/sensor_fault.py``): each
    ADC's top code, the gyro's zero codes, the accelerometer's gains (m/s² per code)."""

    fts_top: float
    imu_top: float
    gyro_zero: tuple[float, ...]
    accel_gain: tuple[float, ...]


@dataclass(frozen=True)
class Estimates:
    """What the controller knows after the sensing stage of one tick (no simulator truth).

    Attributes
    ----------
    attitude:
        I6-I8 output: ``rotation`` R_n (world <- torso), corrected body rate, specific force.
    feet:
        F1-F3, F5 output per foot [left, right]: sensor-frame wrench and channel health.
    sole_pos:
        (2, 3) sole centres relative to the IMU, world-aligned (R_n times the leg FK).
    sole_rot:
        (2, 3, 3) sole orientations in the world (R_n times the leg FK).
    wrench_world:
        (2, 6) ground-on-foot wrenches in world axes, each about its own sole centre.
    """

    attitude: AttitudeEstimate
    feet: tuple[FootWrench, FootWrench]
    sole_pos: FloatArray
    sole_rot: FloatArray
    wrench_world: FloatArray

    @property
    def normal_forces(self) -> FloatArray:
        """(2,) vertical force of the ground on each foot (N)."""
        return self.wrench_world[:, 2].copy()


def foot_sensor_parameters(cal: FtsCalibration) -> FloatArray:
    """One foot processor's calibration as a :data:`~envs.kernels.layouts.FOOT_SENSOR` vector
    (``envs.kernels.fts.fts_step``'s settings)."""
    return layouts.FOOT_SENSOR.pack(
        {
            "zero_codes": cal.zero_codes,
            "gains": cal.gains,
            "matrix": cal.matrix(),
            "full_scale": float(cal.full_scale_code),
            "stuck_ticks": float(cal.stuck_ticks),
        }
    )


class Sensing:
    """Reads the hardware's raw codes from MuJoCo and runs the paper's estimators on them."""

    def __init__(
        self,
        model: mujoco.MjModel,
        ids: robot.RobotIds,
        cfg: SensingConfig,
        geometry: kinematics.LegGeometry,
    ) -> None:
        self.cfg = cfg
        self._model = model
        self._ids = ids
        self._geometry = geometry
        self._dt = float(model.opt.timestep)  # replaced by the tick period on reset
        # the FTS site sits in the sole body: its offset from the sole centre is a constant
        self._sensor_offset = robot.sensor_offsets(model, ids)
        self._imu_in_torso = np.asarray(model.site_pos[ids.imu_site], dtype=np.float64)
        self._imu_in_torso_list: list[float] = self._imu_in_torso.tolist()
        self._sensor_offset_list: list[list[float]] = self._sensor_offset.tolist()
        self._feet = [FootSensorProcessor(cfg.fts) for _ in robot.SIDES]
        self.attitude = AttitudeEstimator(cfg.imu, cfg.effective_attitude)
        self._fts_models: list[FootSensorModel] = []
        self._gyro: GyroModel | None = None
        self._accel: AccelModel | None = None
        # the tick means of the sensor vector the last calibration used (truth, never an
        # observation; the INS bench's robot-walk recorder replays them as its rest)
        self.calibration_sensordata: FloatArray = np.zeros((0, model.nsensordata))
        # the compiled hardware models' inputs (envs.kernels.sensors), packed on reset
        self._fts_index = np.ascontiguousarray(ids.fts_index, dtype=np.int64)
        self._leg_constants = layouts.leg_constants(geometry)
        self._sensor_offset_c = np.ascontiguousarray(self._sensor_offset, dtype=np.float64)
        self._sensor_parameters: FloatArray | None = None
        self._sensor_parameters_dt = float("nan")
        # the compiled estimation stage's settings and the estimators' live states
        self._estimation_parameters: tuple[Any, ...] | None = None
        self._split: FloatArray = np.zeros((8, 6))
        self._draws = 0
        self._rng: np.random.Generator | None = None  # the models' generator, from reset

    def reset(self, rng: np.random.Generator, tick_dt: float, rest: FloatArray) -> None:
        """New episode: draw the hardware's errors, calibrate, level R_n.

        ``rest`` (n, nsensordata) holds the tick means of MuJoCo's sensor vector over the
        robot's standing still before the walk: the at-rest samples of I3 and the vertical
        of I6 (its last row also starts the F1 filters).
        """
        errors = self.cfg.sensor_errors
        self._dt = tick_dt
        self.calibration_sensordata = np.array(rest, dtype=np.float64)
        self._fts_models = [FootSensorModel(self.cfg.fts, errors.fts, rng) for _ in robot.SIDES]
        self._gyro = GyroModel(self.cfg.imu, errors.gyro, rng)
        self._accel = AccelModel(self.cfg.imu, errors.accel, rng)
        zero_wrench = np.zeros(6)
        samples = self.cfg.zero_calibration_samples
        for j, model in enumerate(self._fts_models):
            # F1 zero codes, read with the feet in the air before the robot is set down
            unloaded = np.mean([model.codes(zero_wrench) for _ in range(samples)], axis=0)
            calibration = self.cfg.fts.model_copy(update={"zero_codes": tuple(unloaded)})
            self._feet[j] = FootSensorProcessor(calibration)
            self._feet[j].reset(model.codes(self._true_fts(rest[-1], j)))
        imu = [self._true_imu(row) for row in rest]
        self.attitude.calibrate_bias(np.array([self._gyro.codes(w, tick_dt) for w, _ in imu]))
        accel_codes = np.mean([self._accel.codes(f) for _, f in imu], axis=0)
        self.attitude.reset_level(specific_force_of(accel_codes, self.cfg.imu), heading=0.0)
        self._rng = rng
        self._pack_sensor_parameters()
        self._pack_estimation_parameters()

    def _pack_sensor_parameters(self) -> None:
        """The models' settings and this episode's drawn errors, for
        ``envs.kernels.sensors.sensor_codes`` (a :data:`~envs.kernels.layouts.SENSORS` vector).

        The models are not changed after :meth:`reset` (their drawn errors are the episode's
        hardware); the drift is state and is passed on each tick.
        """
        gyro, accel, feet = self._gyro, self._accel, self._fts_models
        assert gyro is not None and accel is not None
        split = feet[0].split
        if not (split.flags.c_contiguous and np.array_equal(split, feet[1].split)):
            self._sensor_parameters = None  # the kernel's layout assumptions do not hold
            return
        g, a, f = gyro.errors, accel.errors, feet[0].errors
        decay, step_std, noise = gyro.step_factors(self._dt)
        switches = {
            "cross_axis": g.cross_axis,
            "gimbal_stop": g.gimbal_stop,
            "drift": g.drift_rate_rw > 0.0,
            "gyro_noise_on": g.noise_density > 0.0,
            "accel_noise_on": a.noise_std > 0.0,
            "fts_noise_on": f.noise_codes > 0.0,
            "overload_stop": f.overload_stop,
        }
        packed = layouts.SENSORS.pack(
            {
                "k_alpha": gyro.cal.k_alpha,
                "omega_max": gyro.cal.omega_max,
                "gyro_bias": gyro.bias,
                "gyro_zero": gyro.cal.gyro_zero_codes,
                "gyro_gain_pos": gyro.true_gain_pos,
                "gyro_gain_neg": gyro.true_gain_neg,
                "accel_scale": accel.scale,
                "accel_offset": accel.offset,
                "accel_zero": accel.cal.accel_zero_codes,
                "accel_gain": accel.cal.accel_gains,
                "accel_noise": a.noise_std,
                "accel_range": a.range_m_s2,
                "imu_top": float(2**accel.cal.adc_bits - 1),
                "fts_gain": [*feet[0].true_gains, *feet[1].true_gains],
                "fts_zero": [*feet[0].true_zero_codes, *feet[1].true_zero_codes],
                "fts_noise": f.noise_codes,
                "fts_limit": f.overload_fz / 4.0,
                "fts_top": float(2 ** feet[0].cal.adc_bits - 1),
                "drift_decay": decay,
                "drift_step_std": step_std,
                "gyro_noise": noise,
                **switches,
            }
        )
        self._sensor_parameters = packed
        self._sensor_parameters_dt = self._dt
        self._split = np.array(split, dtype=np.float64)
        # the tick's normal draws: 3 per gyro drift, gyro noise, accelerometer noise; 8 per
        # foot's noise
        three = ("drift", "gyro_noise_on", "accel_noise_on")
        self._draws = 3 * sum(switches[k] for k in three) + 16 * int(switches["fts_noise_on"])

    def _true_fts(self, sensordata: FloatArray, j: int) -> FloatArray:
        return robot.fts_true_wrench(sensordata, self._ids, robot.SIDES[j])

    def _true_imu(self, sensordata: FloatArray) -> tuple[FloatArray, FloatArray]:
        gyro, accel = self._ids.gyro_adr, self._ids.accel_adr
        return sensordata[gyro : gyro + 3].copy(), sensordata[accel : accel + 3].copy()

    def read(
        self,
        sensordata: FloatArray,
        joint_targets: FloatArray,
        corrupt: Callable[[RawCodes], RawCodes] | None = None,
    ) -> Estimates:
        """One tick: codes from the true sensor signals, then the paper's processing of them.

        ``sensordata`` is MuJoCo's sensor vector averaged over the last tick (the analog
        front end's anti-aliasing, see ``Controller.step_physics``); ``joint_targets``
        (2, 6) are the joint angles the controller commanded last tick. ``corrupt``, when
        given, changes the codes before the processing (a sensor fault,
        ``envs/disturbances/sensor_fault.py``).
        """
        codes = self.sample_codes(sensordata)
        if corrupt is not None:
            codes = corrupt(codes)
        return self.estimate(codes, joint_targets)

    @property
    def code_scales(self) -> CodeScales:
        """The hardware's code ranges, zero codes and gains (what a fault acts on)."""
        imu = self.cfg.imu
        return CodeScales(
            fts_top=float(2**self.cfg.fts.adc_bits - 1),
            imu_top=float(2**imu.adc_bits - 1),
            gyro_zero=tuple(float(c) for c in imu.gyro_zero_codes),
            accel_gain=tuple(float(g) for g in imu.accel_gains),
        )

    def sample_codes(self, sensordata: FloatArray) -> RawCodes:
        """The hardware: true signals -> raw ADC codes (``envs/sensors.py`` forward models)."""
        if self._gyro is None or self._accel is None:
            raise RuntimeError("Sensing.sample_codes() before reset()")
        if kernels.enabled() and self._sensor_parameters is not None:
            codes = self._sample_codes_compiled(sensordata)
            if codes is not None:
                return codes
        gyro, accel = self._ids.gyro_adr, self._ids.accel_adr
        wrenches = -sensordata[self._ids.fts_index]  # (2, 6) = robot.fts_true_wrench per foot
        gyro_codes = self._gyro.codes(sensordata[gyro : gyro + 3], self._dt)
        accel_codes = self._accel.codes(sensordata[accel : accel + 3])
        fts = np.empty((2, 8))
        fts[0] = self._fts_models[0].codes(wrenches[0])
        fts[1] = self._fts_models[1].codes(wrenches[1])
        return RawCodes(gyro=gyro_codes, accel=accel_codes, fts=fts)

    def _pack_estimation_parameters(self) -> None:
        """The estimators' settings for ``envs.kernels.sensing.estimate_tick`` (from their public
        calibrations and settings) and their live states (``AttitudeEstimator.state``,
        ``FootSensorProcessor.state``: the same arrays for an estimator's lifetime, advanced
        in place by either path); ``None`` where the kernel does not cover the settings."""
        self._estimation_parameters = None
        est, cal, cfg = self.attitude, self.cfg.imu, self.cfg.effective_attitude
        feet = self._feet
        fts_sections = feet[0].filter.sections
        if not np.array_equal(fts_sections, feet[1].filter.sections):
            return  # one sections array serves both feet in the kernel
        attitude = layouts.ATTITUDE.pack(
            {
                "accel_zero": cal.accel_zero_codes,
                "accel_gain": cal.accel_gains,
                "gyro_zero": cal.gyro_zero_codes,
                "gyro_gain_pos": cal.gyro_gain_pos,
                "gyro_gain_neg": cal.gyro_gain_neg,
                "omega_max": cal.omega_max,
                "k_alpha": cal.k_alpha,
                "full_scale": float(cal.full_scale_code),
                "vertical_window": cfg.vertical_window_s,
                "vertical_gain": cfg.vertical_gain,
                "online_bias_gain": cfg.online_bias_gain,
                "online_bias_limit": cfg.online_bias_limit,
                "bias_compensation": cfg.bias_compensation,
                "cross_axis_correction": cfg.cross_axis_correction,
                "vertical_correction": cfg.vertical_correction,
            }
        )
        fts = np.stack([foot_sensor_parameters(foot.cal) for foot in feet])
        frame = layouts.FRAMES.pack(
            {
                "geometry": self._leg_constants,
                "imu": self._imu_in_torso,
                "sensor_offset": self._sensor_offset,
            }
        )
        a = est.state
        states = [foot.state for foot in feet]
        self._estimation_parameters = (
            attitude,
            np.ascontiguousarray(est.accel_filter.sections),
            (a.rotation, a.averaged_specific_force, a.online_bias, a.static_bias,
             a.accel_filter.z1, a.accel_filter.z2),
            fts,
            np.ascontiguousarray(fts_sections),
            *((f.filter.z1, f.filter.z2, f.last_codes, f.unchanged_ticks) for f in states),
            frame,
        )  # fmt: skip

    def _estimate_compiled(self, codes: RawCodes, joint_targets: FloatArray) -> Estimates | None:
        """:meth:`estimate` by ``envs.kernels.sensing.estimate_tick`` (same bits, the states
        advanced in place); ``None`` when the kernel refuses an input (nothing changed: the
        readable path then raises its error). The estimate's arrays are views of one buffer
        per tick (and one of flags)."""
        assert self._estimation_parameters is not None
        attitude, accel_sections, attitude_state, fts, fts_sections, left, right, frame = (
            self._estimation_parameters
        )
        out = np.empty(layouts.ESTIMATE.size)
        flags = np.empty(layouts.FLAGS.size, dtype=np.bool_)
        status = estimate_tick(
            codes.gyro, codes.accel, codes.fts, joint_targets, self._dt, attitude,
            accel_sections, attitude_state, fts, fts_sections, left, right, frame, out, flags,
        )  # fmt: skip
        if status != 0:
            return None
        number, flag = _NUMBER, _FLAG
        return Estimates(
            attitude=AttitudeEstimate(
                rotation=out[number["rotation"]].reshape(3, 3),
                omega=out[number["omega"]],
                specific_force=out[number["specific_force"]],
                rate_saturated=flags[flag["rate_saturated"]],
                bias=out[number["bias"]],
            ),
            feet=(
                FootWrench(
                    wrench=out[number["left_wrench"]],
                    beam_forces=out[number["left_beams"]],
                    saturated=flags[flag["left_saturated"]],
                    stuck=flags[flag["left_stuck"]],
                ),
                FootWrench(
                    wrench=out[number["right_wrench"]],
                    beam_forces=out[number["right_beams"]],
                    saturated=flags[flag["right_saturated"]],
                    stuck=flags[flag["right_stuck"]],
                ),
            ),
            sole_pos=out[number["sole_pos"]].reshape(2, 3),
            sole_rot=out[number["sole_rot"]].reshape(2, 3, 3),
            wrench_world=out[number["wrench_world"]].reshape(2, 6),
        )

    def _sample_codes_compiled(self, sensordata: FloatArray) -> RawCodes | None:
        """:meth:`sample_codes` by ``envs.kernels.sensors.sensor_codes`` (same bits, same draws).

        The models' standard normal draws of one tick, taken as one draw of their total count
        (a ``Generator`` draws them one after another either way: the same numbers); ``None``
        when the kernel refuses an input (the readable models then raise their error).
        """
        assert self._gyro is not None and self._sensor_parameters is not None
        assert self._rng is not None
        if self._sensor_parameters_dt != self._dt:  # the drift's factors are per dt
            self._pack_sensor_parameters()
        normals = self._rng.standard_normal(self._draws) if self._draws else np.empty(0)
        drift = self._gyro.drift.copy()
        gyro, accel, fts = np.empty(3), np.empty(3), np.empty((2, 8))
        status = sensor_codes(
            np.ascontiguousarray(sensordata, dtype=np.float64), self._fts_index,
            self._ids.gyro_adr, self._ids.accel_adr, self._sensor_parameters, self._split,
            normals, drift, gyro, accel, fts,
        )  # fmt: skip
        if status != 0:
            return None
        self._gyro.drift = drift
        return RawCodes(gyro=gyro, accel=accel, fts=fts)

    def estimate(self, codes: RawCodes, joint_targets: FloatArray) -> Estimates:
        """The paper's processing of one tick's codes (F1-F5, I1-I8), then the frame changes."""
        if kernels.enabled() and self._estimation_parameters is not None:
            compiled = self._estimate_compiled(codes, joint_targets)
            if compiled is not None:
                return compiled
        attitude = self.attitude.update(codes.gyro, codes.accel, self._dt)
        fts = finite_array(codes.fts, "fts codes", (2, 8))
        feet = (self._feet[0].update(fts[0]), self._feet[1].update(fts[1]))
        # the frame changes on Python floats: FK of each leg, R_n times it, the wrench rotated
        # into the world and its moment carried from the sensor centre down to the sole
        # centre: F4 (estimation.fts.wrench_about_sole) unrolled, in the operation order of
        # its compiled copy (envs.kernels.sensing.frame_changes), which numpy's BLAS products
        # in wrench_about_sole do not share; tests/test_fast_paths.py binds this to F4 and the
        # FK, tests/test_kernels.py the compiled copy to this, bit for bit
        n00, n01, n02, n10, n11, n12, n20, n21, n22 = attitude.rotation.ravel().tolist()
        ix, iy, iz = self._imu_in_torso_list
        sole_pos, sole_rot, wrench_world = [], [], []
        targets = finite_array(joint_targets, "joint_targets", (2, 6))
        for j, side in enumerate(robot.SIDES):
            leg_pos, leg_rot = kinematics.leg_fk(side, targets[j], self._geometry)
            px, py, pz = leg_pos.tolist()
            t = leg_rot.ravel().tolist()
            px, py, pz = px - ix, py - iy, pz - iz
            sole_pos.append(
                (
                    n00 * px + n01 * py + n02 * pz,
                    n10 * px + n11 * py + n12 * pz,
                    n20 * px + n21 * py + n22 * pz,
                )
            )
            r = (
                n00 * t[0] + n01 * t[3] + n02 * t[6],
                n00 * t[1] + n01 * t[4] + n02 * t[7],
                n00 * t[2] + n01 * t[5] + n02 * t[8],
                n10 * t[0] + n11 * t[3] + n12 * t[6],
                n10 * t[1] + n11 * t[4] + n12 * t[7],
                n10 * t[2] + n11 * t[5] + n12 * t[8],
                n20 * t[0] + n21 * t[3] + n22 * t[6],
                n20 * t[1] + n21 * t[4] + n22 * t[7],
                n20 * t[2] + n21 * t[5] + n22 * t[8],
            )
            sole_rot.append(r)
            fx, fy, fz, mx, my, mz = feet[j].wrench.tolist()
            ox, oy, oz = self._sensor_offset_list[j]
            wx = r[0] * fx + r[1] * fy + r[2] * fz
            wy = r[3] * fx + r[4] * fy + r[5] * fz
            wz = r[6] * fx + r[7] * fy + r[8] * fz
            lx = r[0] * ox + r[1] * oy + r[2] * oz
            ly = r[3] * ox + r[4] * oy + r[5] * oz
            lz = r[6] * ox + r[7] * oy + r[8] * oz
            wrench_world.append(
                (
                    wx,
                    wy,
                    wz,
                    (r[0] * mx + r[1] * my + r[2] * mz) + (ly * wz - lz * wy),
                    (r[3] * mx + r[4] * my + r[5] * mz) + (lz * wx - lx * wz),
                    (r[6] * mx + r[7] * my + r[8] * mz) + (lx * wy - ly * wx),
                )
            )
        return Estimates(
            attitude=attitude,
            feet=feet,
            sole_pos=np.array(sole_pos),
            sole_rot=np.array(sole_rot).reshape(2, 3, 3),
            wrench_world=np.array(wrench_world),
        )
