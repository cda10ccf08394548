"""One bench run: per profile, truth -> codes -> every variant -> tilt and heading figures.

A profile's truth is the stand's (:mod:`.stand`, ``kind: stand``) or a recording of the
robot's walk (:mod:`.robot_walk`, ``kind: robot_walk``); both reach the variants the same
way: seeded codes (:mod:`.synth`), the rest's codes for I3, the true start, and the truth
at the instants each estimate refers to.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from estimation.rotations import heading_of, tilt_between
from training.tools.ins_stand.config import AnyProfile, BenchConfig, ProfileConfig, RobotWalkProfile
from training.tools.ins_stand.robot_walk import record_walk
from training.tools.ins_stand.stand import stand_motion
from training.tools.ins_stand.synth import SensorRecord, profile_rng, synthesize
from training.tools.ins_stand.variants import VARIANTS, RunInput, VariantSpec, run_variant

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class VariantScore:
    """Figures of one variant on one profile (degrees; heading drift in deg/min)."""

    tilt_rms_deg: float
    tilt_max_deg: float
    heading_drift_deg_per_min: float
    final_heading_error_deg: float
    saturated_fraction: float
    tilt_deg: FloatArray = field(repr=False)  # (m,) tilt error over time, for plots

    def figures(self) -> dict[str, float]:
        return {
            "tilt_rms_deg": self.tilt_rms_deg,
            "tilt_max_deg": self.tilt_max_deg,
            "heading_drift_deg_per_min": self.heading_drift_deg_per_min,
            "final_heading_error_deg": self.final_heading_error_deg,
            "saturated_fraction": self.saturated_fraction,
        }


@dataclass(frozen=True)
class ProfileResult:
    name: str
    description: str
    motion_seconds: float
    peak_rate_deg_s: float
    peak_accel_m_s2: float
    time_s: FloatArray  # (m,) motion time of each scored sample
    scores: dict[str, VariantScore]


def timeline(config: BenchConfig, motion_s: float) -> tuple[FloatArray, int]:
    """Sample instants (rest then motion) and the number of rest samples."""
    dt = 1.0 / config.sample_hz
    n_rest = round(config.rest_s * config.sample_hz)
    n_total = n_rest + round(motion_s * config.sample_hz)
    return np.arange(n_total, dtype=np.float64) * dt, n_rest


def score(
    estimated: FloatArray, truth: FloatArray, time_s: FloatArray, saturated: NDArray[np.bool_]
) -> VariantScore:
    """Tilt error RMS/max (``tilt_between``) and heading drift (least-squares slope)."""
    tilt = np.degrees([tilt_between(e, r) for e, r in zip(estimated, truth, strict=True)])
    heading_error = np.unwrap(
        [heading_of(e) - heading_of(r) for e, r in zip(estimated, truth, strict=True)]
    )
    heading_error = np.degrees(
        heading_error - 2.0 * np.pi * np.round(heading_error[0] / (2 * np.pi))
    )
    slope = float(np.polyfit(time_s / 60.0, heading_error, 1)[0]) if time_s.size > 1 else 0.0
    return VariantScore(
        tilt_rms_deg=float(np.sqrt(np.mean(tilt**2))),
        tilt_max_deg=float(np.max(tilt)),
        heading_drift_deg_per_min=slope,
        final_heading_error_deg=float(heading_error[-1]),
        saturated_fraction=float(np.mean(saturated)),
        tilt_deg=tilt,
    )


@dataclass(frozen=True)
class PreparedProfile:
    """Truth and codes of one profile: the variants' common input and the scoring truth."""

    run: RunInput
    truth: FloatArray  # (m, 3, 3) true attitude at the half-tick instants t_k + dt/2, motion
    time_s: FloatArray  # (m,) motion time of those instants
    motion_s: float
    peak_rate_deg_s: float  # largest true body-rate component over the run
    peak_accel_m_s2: float  # largest |acceleration| (world) over the run


def motion_seconds(profile: AnyProfile, config: BenchConfig) -> float:
    """The profile's own ``seconds``, else the bench's ``motion_seconds``."""
    return profile.seconds if profile.seconds is not None else config.motion_seconds


def prepare(name: str, profile: AnyProfile, config: BenchConfig, seed: int) -> PreparedProfile:
    """Truth of the profile (stand or robot walk), then codes through the seeded sensor
    models (:mod:`.synth`), one generator per (seed, profile name)."""
    if isinstance(profile, RobotWalkProfile):
        return prepare_robot_walk(name, profile, config, seed)
    return prepare_stand(name, profile, config, seed)


def _codes(
    omega: FloatArray, force: FloatArray, config: BenchConfig, seed: int, name: str
) -> SensorRecord:
    return synthesize(
        omega_body=omega,
        specific_force=force,
        cal=config.imu_calibration,
        errors=config.errors(),
        rng=profile_rng(seed, name),
    )


def prepare_robot_walk(
    name: str, profile: RobotWalkProfile, config: BenchConfig, seed: int
) -> PreparedProfile:
    """The recorded walk of bench seed ``seed`` (:func:`.robot_walk.record_walk`): sample k
    is the mean over tick k, graded against the truth at that tick's end (its midpoint plus
    half a tick, as the stand's)."""
    motion_s = motion_seconds(profile, config)
    dt = 1.0 / config.sample_hz
    walk = record_walk(
        profile, seed, motion_s=motion_s, rest_s=config.rest_s, sample_hz=config.sample_hz
    )
    motion = walk.motion
    n_rest = walk.rest_omega_body.shape[0]
    record = _codes(
        np.concatenate([walk.rest_omega_body, motion.omega_body]),
        np.concatenate([walk.rest_specific_force, motion.specific_force]),
        config,
        seed,
        name,
    )
    world_force = np.einsum("nij,nj->ni", motion.rotation, motion.specific_force)
    accel_world = world_force - np.array([0.0, 0.0, walk.gravity])
    run = RunInput(
        rest_gyro_codes=record.gyro_codes[:n_rest],
        gyro_codes=record.gyro_codes[n_rest:],
        accel_codes=record.accel_codes[n_rest:],
        start_rotation=motion.start_rotation,
        dt=dt,
    )
    return PreparedProfile(
        run=run,
        truth=motion.rotation,
        time_s=(np.arange(motion.ticks, dtype=np.float64) + 1.0) * dt,
        motion_s=motion.ticks * dt,
        peak_rate_deg_s=float(np.degrees(np.max(np.abs(motion.omega_body)))),
        peak_accel_m_s2=float(np.max(np.linalg.norm(accel_world, axis=1))),
    )


def prepare_stand(
    name: str, profile: ProfileConfig, config: BenchConfig, seed: int
) -> PreparedProfile:
    """Stand truth (:func:`.stand.stand_motion`) at the sample instants and half a tick on."""
    motion_s = motion_seconds(profile, config)
    t, n_rest = timeline(config, motion_s)
    dt = 1.0 / config.sample_hz
    samples = stand_motion(profile, t, config.rest_s, motion_s)
    record = _codes(samples.omega_body, samples.specific_force, config, seed, name)
    # half-tick instants from just before the first motion sample: [0] is the start
    halfway_t = t[n_rest - 1 :] + 0.5 * dt
    halfway = stand_motion(profile, halfway_t, config.rest_s, motion_s)
    run = RunInput(
        rest_gyro_codes=record.gyro_codes[:n_rest],
        gyro_codes=record.gyro_codes[n_rest:],
        accel_codes=record.accel_codes[n_rest:],
        start_rotation=halfway.rotation[0],
        dt=dt,
    )
    return PreparedProfile(
        run=run,
        truth=halfway.rotation[1:],
        time_s=halfway_t[1:] - config.rest_s,
        motion_s=motion_s,
        peak_rate_deg_s=float(np.degrees(np.max(np.abs(samples.omega_body)))),
        peak_accel_m_s2=float(np.max(np.linalg.norm(samples.accel_world, axis=1))),
    )


def run_profile(
    name: str,
    profile: AnyProfile,
    config: BenchConfig,
    seed: int,
    variants: Sequence[VariantSpec] = VARIANTS,
) -> ProfileResult:
    """Every variant on the same codes of one profile."""
    prepared = prepare(name, profile, config, seed)
    scores = {}
    for spec in variants:
        result = run_variant(spec, prepared.run, config)
        scores[spec.key] = score(
            result.rotations, prepared.truth, prepared.time_s, result.saturated
        )
    return ProfileResult(
        name=name,
        description=profile.description,
        motion_seconds=prepared.motion_s,
        peak_rate_deg_s=prepared.peak_rate_deg_s,
        peak_accel_m_s2=prepared.peak_accel_m_s2,
        time_s=prepared.time_s,
        scores=scores,
    )


def _run_one(job: tuple[str, AnyProfile, BenchConfig, int]) -> ProfileResult:
    name, profile, config, seed = job
    return run_profile(name, profile, config, seed)


def run_bench(
    config: BenchConfig, seed: int, jobs: int = 1, names: Sequence[str] | None = None
) -> list[ProfileResult]:
    """The configured profiles (``names`` only, if given), in config order; ``jobs > 1`` runs
    profiles in processes.

    Results do not depend on ``jobs``: each profile has its own generator.
    """
    work = [
        (name, profile, config, seed)
        for name, profile in config.profiles.items()
        if names is None or name in names
    ]
    if jobs <= 1 or len(work) == 1:
        return [_run_one(job) for job in work]
    with ProcessPoolExecutor(max_workers=min(jobs, len(work))) as pool:
        return list(pool.map(_run_one, work))
