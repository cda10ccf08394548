"""The robot's own walk as an INS bench profile (``kind: robot_walk``): recorded truth.

The stand profiles (:mod:`.stand`) are smooth sways; the robot's walk is not: foot impacts,
CoM accelerations, pushes and tilted ground reach I8 through the accelerometer. This module
records that motion from the simulation so the bench can run every variant on it.

Recording. The robot walks its programmed plan (configs/, as ``biped walk``: the shipped
controller and estimators in the loop) in the profile's ``mode`` (paper) through the
profile's scenarios (``suite``, configs/scenarios/suite.yaml). At every 100 Hz tick the
recorder keeps the truth the robot's own sensing stage turns into codes (envs/sensing.py):
the tick mean of MuJoCo's gyro and accelerometer at the IMU site (body rate and specific
force in the torso frame: the site has the torso's axes), and the torso orientation at the
tick's end, the instant the estimate made from that tick is graded against (envs/grading.py;
the bench's midpoint convention, :mod:`.variants`). The bench then replays this truth
through its own seeded sensor models (:mod:`.synth`) at each drift level. Everything is
simulated locally and deterministically (same seed, same record); records are cached in
memory for the process.

Length. One episode walks ~17 s, too short for the drift to matter, so a profile is
episodes back to back until its motion seconds are filled (the last one cut):

- rest: the first episode's calibration standing, ``rest_s`` long (the robot's
  ``calibration_ticks`` are set to the bench's rest for the recording), the I3 samples;
- the scenarios in order, cycling; in round r (r = 0 first) of the scenario list the
  episode seed is ``seed + r * ROUND_SEED_STEP``, so a bench seed walks the episodes of
  that seed (the reported seeds 0-4 walk other episodes than the tuning seeds 1000-1004);
- between two episodes the bench's estimators are not reset: the next episode's own set-down
  and calibration are left out, its motion is turned about the world vertical so that it
  starts at the heading the previous one ended at (the body-frame rate and specific force
  do not change under that turn), and a standing bridge of ``bridge_s`` at a constant body
  rate closes the remaining difference of the two standing poses (about 0.1-0.2 deg of
  tilt): its true rate is that constant and its specific force ``R(t)ᵀ g`` at the tick
  midpoint. So the truth is continuous and the rates integrate to it across the joins.

A fall is an error naming the scenario and the seed: a fall's motion is not walking.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from estimation.rotations import exp_so3, heading_of, log_so3, rot_z
from training.tools.ins_stand.config import RobotWalkProfile

FloatArray = NDArray[np.float64]
ROUND_SEED_STEP = 10_000
_CACHE: dict[str, RecordedWalk] = {}
_CACHE_KEPT = 24


@dataclass(frozen=True)
class Segment:
    """True IMU signals of consecutive ticks: tick means and the orientation at each end."""

    start_rotation: FloatArray  # (3, 3) world <- torso, before the first tick
    omega_body: FloatArray  # (n, 3) tick-mean body rate (rad/s), torso frame
    specific_force: FloatArray  # (n, 3) tick-mean specific force (m/s^2), torso frame
    rotation: FloatArray  # (n, 3, 3) world <- torso at each tick's end

    @property
    def ticks(self) -> int:
        return int(self.omega_body.shape[0])

    @property
    def end_rotation(self) -> FloatArray:
        return self.rotation[-1] if self.ticks else self.start_rotation

    def turned(self, turn: FloatArray) -> Segment:
        """The same motion in a world turned by ``turn`` (about the vertical: gravity and the
        body-frame signals stay)."""
        return Segment(
            start_rotation=turn @ self.start_rotation,
            omega_body=self.omega_body,
            specific_force=self.specific_force,
            rotation=np.einsum("ij,njk->nik", turn, self.rotation),
        )

    def first(self, ticks: int) -> Segment:
        return Segment(
            self.start_rotation,
            self.omega_body[:ticks],
            self.specific_force[:ticks],
            self.rotation[:ticks],
        )


@dataclass(frozen=True)
class EpisodeRecord:
    """One recorded episode: its calibration standing (rates and forces) and its walk."""

    scenario: str
    seed: int
    rest_omega_body: FloatArray  # (r, 3)
    rest_specific_force: FloatArray  # (r, 3)
    walk: Segment
    gravity: float  # m/s^2, the model's


@dataclass(frozen=True)
class RecordedWalk:
    """A robot-walk profile's truth: the rest, then the joined motion."""

    rest_omega_body: FloatArray  # (r, 3)
    rest_specific_force: FloatArray  # (r, 3)
    motion: Segment  # starts at the end of the rest
    episodes: tuple[tuple[str, int, int], ...]  # (scenario, seed, ticks used), in order
    gravity: float


def standing_bridge(
    start: FloatArray, end: FloatArray, *, ticks: int, dt: float, gravity: float
) -> Segment:
    """``ticks`` ticks turning ``start`` into ``end`` at a constant body rate, standing still
    (no acceleration: specific force ``R(t)ᵀ (0, 0, g)`` at each tick's midpoint)."""
    if ticks < 1:
        raise ValueError(f"a bridge needs at least one tick, got ticks={ticks}")
    rate = log_so3(start.T @ end) / (ticks * dt)
    up = np.array([0.0, 0.0, gravity])
    rotation = np.array([start @ exp_so3(rate * dt * (i + 1)) for i in range(ticks)])
    middle = np.array([start @ exp_so3(rate * dt * (i + 0.5)) for i in range(ticks)])
    return Segment(
        start_rotation=start,
        omega_body=np.tile(rate, (ticks, 1)),
        specific_force=np.einsum("nji,j->ni", middle, up),
        rotation=rotation,
    )


def join(segments: list[Segment], *, bridge_ticks: int, dt: float, gravity: float) -> Segment:
    """Segments back to back (module docstring): each next one turned to the heading the
    previous one ended at, then a standing bridge into its start."""
    if not segments:
        raise ValueError("join needs at least one segment")
    parts = [segments[0]]
    for nxt in segments[1:]:
        end = parts[-1].end_rotation
        turned = nxt.turned(rot_z(heading_of(end) - heading_of(nxt.start_rotation)))
        parts.append(
            standing_bridge(end, turned.start_rotation, ticks=bridge_ticks, dt=dt, gravity=gravity)
        )
        parts.append(turned)
    return Segment(
        start_rotation=segments[0].start_rotation,
        omega_body=np.concatenate([p.omega_body for p in parts]),
        specific_force=np.concatenate([p.specific_force for p in parts]),
        rotation=np.concatenate([p.rotation for p in parts]),
    )


def record_episode(
    profile: RobotWalkProfile,
    scenario: str,
    seed: int,
    *,
    ticks: int,
    rest_ticks: int,
    dt: float,
) -> EpisodeRecord:
    """Walk one seeded episode (at most ``ticks`` ticks, ``rest_ticks`` of calibration
    standing before it) and keep its true IMU signals (module docstring)."""
    from envs.episode import RunConfig, build_controller
    from envs.resources import CONFIG_DIR
    from envs.scenarios import load_suite

    run = RunConfig.load(CONFIG_DIR)
    controller_cfg = run.robot.controller.model_copy(update={"calibration_ticks": rest_ticks})
    run = dataclasses.replace(
        run, robot=run.robot.model_copy(update={"controller": controller_cfg})
    )
    chosen = load_suite(CONFIG_DIR / profile.suite).scenario(scenario)
    controller, _, _ = build_controller(run, profile.mode, seed, chosen)
    if abs(controller.plan.dt - dt) > 1e-12:
        raise ValueError(
            f"robot_walk: the bench samples every {dt} s but the robot ticks every "
            f"{controller.plan.dt} s (sample_hz must be the robot's tick rate)"
        )
    ids, physics = controller.ids, controller.physics
    gyro, accel = slice(ids.gyro_adr, ids.gyro_adr + 3), slice(ids.accel_adr, ids.accel_adr + 3)
    rest = controller.sensing.calibration_sensordata
    start = controller.truth().torso_rot
    n = min(ticks, len(controller.plan))
    omega, force, rotation = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3, 3))
    for k in range(n):
        result = controller.tick()
        omega[k] = physics.sensor_mean[gyro]  # the tick's mean: what the gyro model is fed
        force[k] = physics.sensor_mean[accel]
        rotation[k] = result.truth.torso_rot
        if result.fell:
            raise ValueError(
                f"robot_walk: the robot fell in scenario {scenario!r}, episode seed {seed}, "
                f"at t = {result.sample.t:.2f} s ({profile.mode} mode): choose other seeds "
                "or scenarios"
            )
    return EpisodeRecord(
        scenario=scenario,
        seed=seed,
        rest_omega_body=rest[:, gyro].copy(),
        rest_specific_force=rest[:, accel].copy(),
        walk=Segment(start, omega, force, rotation),
        gravity=float(-controller.model.opt.gravity[2]),
    )


def record_walk(
    profile: RobotWalkProfile, seed: int, *, motion_s: float, rest_s: float, sample_hz: float
) -> RecordedWalk:
    """The profile's truth for bench seed ``seed``: ``rest_s`` standing, then ``motion_s`` of
    episodes back to back (module docstring). Cached per process."""
    key = json.dumps([profile.to_dict(), seed, motion_s, rest_s, sample_hz], sort_keys=True)
    cached = _CACHE.get(key)
    if cached is not None:
        return cached
    dt = 1.0 / sample_hz
    needed = round(motion_s * sample_hz)
    rest_ticks = round(rest_s * sample_hz)
    bridge_ticks = max(1, round(profile.bridge_s * sample_hz))
    cap = None if profile.episode_seconds is None else round(profile.episode_seconds * sample_hz)
    records: list[EpisodeRecord] = []
    have = 0
    while have < needed:
        i = len(records)
        scenario = profile.scenarios[i % len(profile.scenarios)]
        episode_seed = seed + (i // len(profile.scenarios)) * ROUND_SEED_STEP
        have += bridge_ticks if i > 0 else 0
        want = max(1, needed - have) if cap is None else max(1, min(cap, needed - have))
        record = record_episode(
            profile, scenario, episode_seed, ticks=want, rest_ticks=rest_ticks, dt=dt
        )
        records.append(record)
        have += record.walk.ticks
    first = records[0]
    motion = join(
        [r.walk for r in records], bridge_ticks=bridge_ticks, dt=dt, gravity=first.gravity
    ).first(needed)
    walk = RecordedWalk(
        rest_omega_body=first.rest_omega_body,
        rest_specific_force=first.rest_specific_force,
        motion=motion,
        episodes=tuple((r.scenario, r.seed, r.walk.ticks) for r in records),
        gravity=first.gravity,
    )
    if len(_CACHE) >= _CACHE_KEPT:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = walk
    return walk
