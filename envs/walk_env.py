"""``BipedWalk-v0``: the paper's biped as a Gymnasium environment for residual learning.

## Description
A 1.21 m, 40 kg MuJoCo biped walks a programmed motion (24 steps of 0.15 m; footstep plan,
ZMP-preview CoM, IK, position servos) on disturbed ground, with the foot force-torque
sensors, the inertial attitude system and the lmn double-support corrector of Kovalchuk et
al. (Bauman MSTU, 2012). One env step is one 100 Hz control tick (10 physics substeps). The
policy fills, or refines, the paper's foot correction ΔS (SPEC D9, S2); everything else is
the analytic controller (``envs/controller.py``), the same loop ``biped walk`` and
``biped evaluate`` run.

## Action space
``Box(-1, 1, (n,), float32)`` in every mode, its groups chosen by ``action.groups``
(``envs/actions.py``; ``env.action_structure`` maps each to its slice, ``action_units`` to
its units):

- ``foot`` (12, the default alone): ΔS for the left foot then the right foot, (Δx, Δy, Δz,
  Δα, Δβ, Δγ), world frame (translations, and a rotation vector about the sole centre). One
  unit is ``residual.max_translation`` m (default 3 mm) and ``residual.max_rotation`` rad
  (default 0.015 rad ≈ 0.86°);
- ``step`` (3): the next touchdown's (Δx, Δy) in the plan frame and its time Δt, one unit
  ``step.max_shift_x``/``_y`` (8 cm) and ``step.max_timing`` (0.1 s): the plan ahead is
  rebuilt from the next tick (``envs/stepping.py``, ``envs/online_plan.py``);
- ``com`` (2): an offset of this tick's CoM reference, one unit ``step.max_com_shift``
  (3 cm).

Values outside [-1, 1] are clipped; a NaN or inf is a ``ValueError`` naming ``action``.

- ``hybrid``: each group added to its base, ``hybrid_base``: ``paper`` (ΔS_paper + scale ·
  a; the step group alone moves a touchdown) or ``paper-step`` (the step group refines the
  capture-point stepper's shift too). At a = 0 a hybrid is its base, bit for bit;
- ``learned``: scale · a alone (the policy replaces the corrector and any stepper);
- ``paper``, ``paper-step``, ``kajita``, ``open-loop``: analytic modes; the action is
  ignored (so every mode runs through this one env).

## Observation space
A float32 Box with finite bounds; groups chosen by ``observation.groups``, by default the
card's ``attitude`` (R_n, 6), ``foot_wrenches`` (12) and ``loading`` (k_н, 2); optional
``phase``, ``support``, ``body_rate``, ``analytic_correction``, ``last_action``,
``sensor_health``, ``step_state``. Units, frames and bounds: ``envs/observations.py``;
``env.observation_structure`` maps each group to its slice. Built only from the paper's
processed sensor outputs and the plan: never simulator truth.

## Rewards
``reward = Σ weight_t · term_t`` over ``alive``, ``progress`` (steps on plan), ``upright``,
``mutual_force``, ``twist``, ``moment_n`` (the paper's double-support objective),
``rocking``, ``slip``, ``action``, ``smoothness``, ``fall`` (``envs/rewards.py``); every
weighted term is in ``info`` as ``reward_<term>``; the costs saturate at configured scales
(``reward_scales``). The reward reads simulator truth (it grades).

## Starting state
``reset`` draws a scenario and a magnitude factor from the disturbance distribution
(``disturbances``, ``envs/distribution.py``), builds that episode's robot (terrain, mass and
drive errors compiled in), stands it in the plan's first pose with seeded joint and
velocity noise, settles it and calibrates the sensors (I3, I6, F1 zero codes). Episode
``i`` after ``reset(seed=s)`` depends only on ``(s, i)``: its seed is drawn from
``SeedSequence([base, i])``, ``base`` from the env's ``np_random``. ``reset(options=
{"scenario": Scenario, "seed": int})`` pins both (evaluation): the episode is then exactly
``envs.episode.run_episode``'s for that mode, seed and scenario. Reset's ``info`` says what
was drawn (``scenario``, ``scale``, ``episode_seed``, ``description``).

## Episode end
``terminated`` when the robot falls (torso below ``fall_height`` or tilted beyond
``fall_tilt``); ``truncated`` at the end of the plan (a time limit: PPO bootstraps there),
the plan as rebuilt by the step channel. ``max_episode_steps`` is the plan's length, plus
``max_timing`` per step when the step group can delay touchdowns. Every step's ``info``
has ``steps_adjusted`` (the steps whose touchdown the channel moved) and ``replanned``.
At the end ``info["episode_figures"]`` holds the
episode's graded figures (``envs.grading.EpisodeReport.to_dict()``), equal to
``run_episode``'s, and ``info["physics_diverged"]`` (a bool; absent on the steps before the
end) says whether the simulation diverged.

A diverging simulation is an episode end, not an exception. Every tick reads MuJoCo's
divergence warnings (``envs/physics.py``: ``mjWARN_BADQPOS``, ``mjWARN_BADQVEL``,
``mjWARN_BADQACC``, a NaN, an inf or a magnitude above 1e10 in ``qpos``, ``qvel`` or
``qacc``; MuJoCo then resets the state, and only the counters, which survive the reset,
tell). The tick that raises one ends the episode ``truncated``, not ``terminated``: the
robot did not fall, and a physics failure is not the policy's doing, so the value
bootstraps there rather than learning a fall's zero future. That step's ``info`` has
``physics_diverged=True``, MuJoCo's counts (``physics_warnings``), the reset's info and the
figures of the ticks before it (the diverged tick is not graded); its reward is 0 (every
``reward_<term>`` too) and its observation the last sound one (the previous step's: the
diverged state is not the robot's, and is not sensed).

## Arguments
``BipedWalkEnv(config=None, render_mode=None, **fields)``: ``config`` an
:class:`envs.env_config.EnvConfig`, a mapping or a YAML path (default ``configs/env.yaml``);
``fields`` override it: ``mode``, ``config_dir``, ``ideal_sensors``, ``disturbances``,
``observation``, ``reward``, ``reward_scales``, ``residual``, ``action``, ``step``,
``hybrid_base``, ``episode_figures``, ``render_width``, ``render_height``.
``render_mode="rgb_array"``: frames from the tracking camera (headless:
``MUJOCO_GL=egl``, which importing ``envs`` sets when it is unset and there is no display;
``envs/headless.py``).
"""

from __future__ import annotations

import collections
import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from envs.actions import ActionLayout
from envs.controller import Controller, TickResult
from envs.distribution import DisturbanceDistribution
from envs.env_config import EnvConfig
from envs.episode import RunConfig, build_controller, episode_grader, walk_program
from envs.grading import EpisodeGrader, double_support_figures, torso_tilt
from envs.observations import ObservationInputs, Observations
from envs.privileged import (
    PrivilegedObservations,
    TrueCom,
    TruthInputs,
    dcm_error_m,
)
from envs.render import TrackingRenderer
from envs.rewards import TERMS, reward_terms, weighted
from envs.robot import sensor_offsets
from envs.scenarios import Scenario
from envs.task import TaskTick, episode_end
from estimation.checks import finite_array

FloatArray = NDArray[np.float64]
ACTION_SIZE = 12  # the default action: the foot group alone


@dataclasses.dataclass(frozen=True)
class _PreparedEpisode:
    """An episode built ahead (:meth:`BipedWalkEnv.prepare_next_episode`), for the reset
    whose (episode seed, disturbance magnitude, mode) is ``key``."""

    key: tuple[int, float, str]
    scenario: Scenario | None
    scale: float
    controller: Controller


class BipedWalkEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The biped walking a programmed motion; the policy fills or refines ΔS (module doc)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}  # noqa: RUF012

    def __init__(
        self,
        config: EnvConfig | Mapping[str, Any] | str | Path | None = None,
        render_mode: str | None = None,
        **fields: Any,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.cfg = EnvConfig.resolve(config, fields)
        self.render_mode = render_mode
        run = RunConfig.load(self.cfg.configs, ideal_sensors=self.cfg.ideal_sensors)
        overrides = {
            field: value
            for field, value in (
                ("residual", self.cfg.residual),
                ("step", self.cfg.step),
                ("hybrid_base", self.cfg.hybrid_base),
            )
            if value is not None
        }
        if overrides:
            correction = run.correction.model_copy(update=overrides)
            run = dataclasses.replace(run, correction=correction)
        self.run = run
        self.mode = self.cfg.mode
        self.program = walk_program(run)
        file = self.cfg.disturbance_file
        self.distribution = DisturbanceDistribution.load(file) if file is not None else None
        plan = self.program.plan
        self.body_weight = self.program.mapping.mass * 9.81
        self.actions = ActionLayout(self.cfg.action.groups)
        self.action_size = self.actions.size
        self.observations = Observations(
            self.cfg.observation.groups,
            plan=plan,
            body_weight=self.body_weight,
            residual_scale=run.correction.residual.scale,
            action_size=self.action_size,
            step_scale=run.correction.step.step_scale,
        )
        self._observes_steps = "step_state" in self.observations.groups
        # the critic's truth groups after the actor's (envs/privileged.py); none by default
        self.privileged = PrivilegedObservations(
            self.cfg.observation.privileged, body_weight=self.body_weight
        )
        # a memory: the actor's groups over the last ``history`` ticks, oldest first; the
        # groups' slices name this tick's frame, ``history`` the earlier ones
        self.history = self.cfg.observation.history
        frame = self.observations.size
        self.actor_size = self.history * frame
        newest = self.actor_size - frame
        self.observation_structure: dict[str, slice] = {
            name: slice(where.start + newest, where.stop + newest)
            for name, where in self.observations.structure.items()
        }
        if self.history > 1:
            self.observation_structure = {"history": slice(0, newest), **self.observation_structure}
        self._true_com = TrueCom()
        self._frames: collections.deque[NDArray[np.float32]] = collections.deque(
            maxlen=self.history
        )
        start = self.actor_size
        for name, size in self.privileged.sizes.items():
            self.observation_structure[name] = slice(start, start + size)
            start += size
        self.observation_units: dict[str, str] = {
            **self.observations.units,
            **self.privileged.units,
        }
        bound = self.privileged.bound.astype(np.float32)
        self.observation_space = spaces.Box(
            np.concatenate([np.tile(self.observations.low, self.history), -bound]),
            np.concatenate([np.tile(self.observations.high, self.history), bound]),
            dtype=np.float32,
        )
        self.action_structure: dict[str, slice] = dict(self.actions.structure)
        self.action_units: dict[str, str] = self.actions.units
        self.action_space = spaces.Box(-1.0, 1.0, (self.action_size,), dtype=np.float32)
        step_cfg = run.correction.step
        delay_ticks = round(step_cfg.max_timing / plan.dt) if "step" in self.action_structure else 0
        self.max_episode_steps = len(plan) + delay_ticks * run.gait.n_steps
        self._base_seed: int | None = None
        self._episode = 0
        self._controller: Controller | None = None
        self._grader: EpisodeGrader | None = None
        self._sensor_offset = np.zeros((2, 3))
        self._previous_foot_pos: FloatArray | None = None
        self._last_action = np.zeros(self.action_size)
        self._episode_info: dict[str, Any] = {}
        self._last_observation: NDArray[np.float32] | None = None
        self._prepared: _PreparedEpisode | None = None
        self.prepared_resets = 0  # resets that found their episode built ahead
        self._fall_time = math.nan
        self._renderer = TrackingRenderer(self.cfg.render_width, self.cfg.render_height)
        self.disturbance_magnitude = 1.0

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        if seed is not None or self._base_seed is None:
            self._base_seed = int(self.np_random.integers(2**63 - 1))
            self._episode = 0
        options = dict(options or {})
        unknown = sorted(set(options) - {"scenario", "seed"})
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {unknown}; known: scenario, seed")
        episode_seed = options.get("seed")
        if episode_seed is None:
            episode_seed = self._drawn_seed(self._episode)
        elif not isinstance(episode_seed, int | np.integer) or episode_seed < 0:
            raise ValueError(
                f"reset options: seed must be a non-negative int, got {episode_seed!r}"
            )
        prepared, self._prepared = self._prepared, None
        key = self._key(int(episode_seed))
        if prepared is not None and "scenario" not in options and prepared.key == key:
            scenario, scale, controller = prepared.scenario, prepared.scale, prepared.controller
            self.prepared_resets += 1
        else:
            scenario, scale, controller = self._build_episode(
                int(episode_seed), options.get("scenario")
            )
        self._episode += 1
        self._controller = controller
        self.privileged.reset()
        self._true_com.reset()
        self._frames.clear()
        self._sensor_offset = sensor_offsets(controller.model, controller.ids)
        self._grader = episode_grader(controller) if self.cfg.episode_figures else None
        self._last_action = np.zeros(self.action_size)
        self._previous_foot_pos = None
        self._fall_time = math.nan
        self._episode_info = {
            "scenario": scenario.name if scenario is not None else "flat",
            "scale": scale,
            "episode_seed": int(episode_seed),
            "description": controller.disturbance.describe(),
            "action_groups": list(self.actions.groups),
        }
        observation = self._last_observation = self._observe()
        return observation, dict(self._episode_info)

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        controller = self._require_episode()
        # validated (a policy's output), then clipped to [-1, 1] as np.clip does (max, min),
        # in place on the env's own float64 copy
        given = finite_array(np.array(action, dtype=np.float64), "action", (self.action_size,))
        np.minimum(np.maximum(given, -1.0, out=given), 1.0, out=given)
        # analytic modes ignore the action: its costs and the last-action group see zeros
        needs_action = controller.correction.needs_action
        applied = given if needs_action else np.zeros(self.action_size)
        steps_before = controller.steps_on_plan
        was_fallen = controller.fell
        if needs_action:
            groups = self.actions.split(applied)
            foot = groups.foot if groups.foot is not None else np.zeros((2, 6))
            result = controller.tick(action=foot, step_action=groups.step, com_action=groups.com)
        else:
            result = controller.tick()
        if result.physics_diverged:
            return self._diverged(result)
        truth = result.truth
        # the tick's double-support figures, once: the grader's quality meter records them
        # and the reward reads them
        if self._grader is not None:
            double_support = self._grader.add(result.sample, result.estimates, truth)
        else:
            double_support = double_support_figures(
                result.sample,
                truth,
                sensor_offset=self._sensor_offset,
                ground_normal=controller.disturbance.ground_normal,
                previous_sole_positions=self._previous_foot_pos,
            )
        self._previous_foot_pos = truth.foot_pos
        capture = 0.0
        if self.cfg.reward.capture:  # the true DCM against the plan's (envs/privileged.py)
            com, velocity = self._true_com.update(truth, result.sample, controller.plan.dt)
            capture = dcm_error_m(com, velocity, result.sample)
        tick = TaskTick(
            fell=result.fell,
            fell_now=result.fell and not was_fallen,
            plan_done=result.done,
            steps_gained=result.steps_on_plan - steps_before,
            torso_tilt=torso_tilt(truth.torso_rot),
            double_support=double_support,
            action=applied,
            previous_action=self._last_action,
            dcm_error_m=capture,
        )
        terms = reward_terms(tick, body_weight=self.body_weight, scales=self.cfg.reward_scales)
        parts = weighted(terms, self.cfg.reward)
        reward = float(sum(parts.values()))
        self._last_action = applied
        terminated, truncated = episode_end(tick)
        if result.fell and math.isnan(self._fall_time):
            self._fall_time = result.sample.t
        info: dict[str, Any] = {**parts, **_tick_info(result)}
        if terminated or truncated:
            info.update(self._episode_info)
            info["physics_diverged"] = False
            if self._grader is not None:
                info["episode_figures"] = self._report(physics_diverged=False).to_dict()
        observation = self._last_observation = self._observe()
        return observation, reward, terminated, truncated, info

    def _diverged(
        self, result: TickResult
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """The step in which MuJoCo found the simulation diverged (module doc, "Episode
        end"): truncated, not terminated, for the robot did not fall and the failure is the
        simulator's, not the policy's doing, so the value bootstraps there (from the last
        sound observation: the diverged state is not the robot's, and is not sensed). The
        tick pays nothing and is not graded."""
        controller = self._require_episode()
        info: dict[str, Any] = {
            **{f"reward_{term}": 0.0 for term in TERMS},
            **_tick_info(result),
            **self._episode_info,
            "physics_diverged": True,
            "physics_warnings": controller.physics.divergence_warnings(),
        }
        if self._grader is not None:
            info["episode_figures"] = self._report(physics_diverged=True).to_dict()
        if self._last_observation is None:  # pragma: no cover - reset sets it
            raise RuntimeError("BipedWalkEnv: no observation before the divergence")
        return self._last_observation.copy(), 0.0, False, True, info

    def prepare_next_episode(self) -> bool:
        """Build now the episode the next plain ``reset()`` will start; False if it is built
        already (or no episode has been drawn yet: the first reset sets the seed stream).

        Building is the reset's whole cost (the robot compiled with its disturbance, the
        settle, the sensor calibration); a worker calls this while it waits for the learner
        (``training.rl.vec_env``), so that its episode ends do not wait for it. The episode is
        the one ``reset()`` would build then: same seed, scenario and magnitude, bit for bit;
        a ``reset`` with a new seed stream, a pinned scenario or another pinned seed, or after
        a change of ``disturbance_magnitude`` or ``mode``, builds its own and drops this one.
        """
        if self._base_seed is None or self.next_episode_prepared:
            return False
        seed = self._drawn_seed(self._episode)
        scenario, scale, controller = self._build_episode(seed, None)
        self._prepared = _PreparedEpisode(self._key(seed), scenario, scale, controller)
        return True

    @property
    def next_episode_prepared(self) -> bool:
        """Whether the next plain ``reset()`` finds its episode built
        (:meth:`prepare_next_episode`)."""
        if self._prepared is None or self._base_seed is None:
            return False
        return self._prepared.key == self._key(self._drawn_seed(self._episode))

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode != "rgb_array":
            return None
        controller = self._require_episode()
        return self._renderer.render(controller.model, controller.data)

    def close(self) -> None:
        self._renderer.close()
        self._controller = None
        self._prepared = None

    # ------------------------------------------------------------------ internals

    @property
    def controller(self) -> Controller:
        """The running episode's controller (read-only use: tests, video, analysis)."""
        return self._require_episode()

    def _require_episode(self) -> Controller:
        if self._controller is None:
            raise RuntimeError("BipedWalkEnv.reset() must be called before step() or render()")
        return self._controller

    def set_disturbance_magnitude(self, magnitude: float) -> None:
        """Scale the distribution's magnitudes from the next drawn episode on (a curriculum,
        ``training/rl/train_config.py`` ``curriculum``); 1 = as written, pinned scenarios are
        never scaled."""
        value = float(magnitude)
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise ValueError(f"disturbance magnitude must be in [0, 1], got {magnitude!r}")
        self.disturbance_magnitude = value

    def _key(self, seed: int) -> tuple[int, float, str]:
        """What an unpinned episode is built from, besides the env's fixed configuration."""
        return seed, self.disturbance_magnitude, self.mode

    def _drawn_seed(self, episode: int) -> int:
        """Episode ``episode``'s seed in the stream of the last seeded reset (module doc)."""
        if self._base_seed is None:  # pragma: no cover - every caller checks
            raise RuntimeError("no seed stream before the first reset")
        sequence = np.random.SeedSequence([self._base_seed, episode])
        return int(sequence.generate_state(1, dtype=np.uint64)[0] >> 1)

    def _build_episode(
        self, seed: int, pinned: Scenario | str | None
    ) -> tuple[Scenario | None, float, Controller]:
        scenario, scale = self._scenario(pinned, seed)
        controller, _, _ = build_controller(self.run, self.mode, seed, scenario)
        return scenario, scale, controller

    def _scenario(self, pinned: Scenario | str | None, seed: int) -> tuple[Scenario | None, float]:
        """The episode's scenario: pinned, or drawn from the distribution with ``seed``."""
        if isinstance(pinned, Scenario):
            return pinned, 1.0
        if pinned is not None:
            raise ValueError(
                f"reset options: scenario must be an envs.scenarios.Scenario, got {pinned!r}"
            )
        if self.distribution is None:
            return None, 0.0
        # a stream of its own: the episode's own draws (build_controller) stay run_episode's
        scenario, scale = self.distribution.draw(
            np.random.default_rng([seed, 1]), magnitude=self.disturbance_magnitude
        )
        return scenario, scale

    def _observe(self) -> NDArray[np.float32]:
        controller = self._require_episode()
        sample, estimates, analytic = controller.observe()
        step_state = controller.step_state() if self._observes_steps else None
        actor = self.observations.build(
            ObservationInputs(sample, estimates, analytic, self._last_action, step_state)
        )
        if self.history > 1:  # an episode's first frame stands for the ticks before it
            if not self._frames:
                self._frames.extend([actor] * (self.history - 1))
            self._frames.append(actor)
            actor = np.concatenate(self._frames)
        if not self.privileged.size:
            return actor
        physics = controller.physics
        truth = TruthInputs(
            truth=physics.truth(),
            sample=sample,
            dt=controller.plan.dt,
            push_force=physics.data.xfrc_applied[physics.ids.torso_body, :3],
        )
        return np.concatenate([actor, self.privileged.build(truth)])

    def _report(self, *, physics_diverged: bool) -> Any:
        controller = self._require_episode()
        if self._grader is None:  # pragma: no cover - checked by the caller
            raise RuntimeError("episode_figures is off")
        return self._grader.report(
            mode=self.mode,
            scenario=self._episode_info["scenario"],
            seed=self._episode_info["episode_seed"],
            walk=controller.walk_grader,
            steps_planned=controller.gait_cfg.n_steps,
            fall_time=self._fall_time,
            wall_time=0.0,
            description=self._episode_info["description"],
            physics_diverged=physics_diverged,
            plan=controller.plan,
            steps_adjusted=controller.online.steps_adjusted,
        )


def _tick_info(result: TickResult) -> dict[str, Any]:
    """The step counts and the tick every step's ``info`` carries."""
    return {
        "steps_taken": result.steps_taken,
        "steps_on_plan": result.steps_on_plan,
        "tick": result.index,
        "ik_clipped": result.ik_clipped,
        "steps_adjusted": result.steps_adjusted,
        "replanned": result.replanned,
    }
