"""BipedWalk-v0's properties: spaces, determinism, modes, reward sum, no truth in observations.

Run on a short walk (4 steps, ~3.4 s: a config directory with the shipped files and a
shorter ``gait.yaml``) so a whole episode takes a few seconds.
"""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import envs
from envs import robot
from envs.correction_stage import MODES
from envs.distribution import DisturbanceDistribution, scale_scenario
from envs.episode import RunConfig, run_episode
from envs.gait import GaitConfig
from envs.grading import sole_wrenches_world, torso_tilt
from envs.metrics import QualityMeter, double_support_tick
from envs.resources import CONFIG_DIR
from envs.rewards import TERMS, reward_terms, weighted
from envs.scenarios import Scenario, load_suite
from envs.task import TaskTick
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from estimation.rotations import tilt_between

LANDING = Scenario.from_mapping(
    {
        "name": "landing_test",
        "families": [{"family": "landing_errors", "position_m": 0.004, "tilt_deg": 1.0}],
    }
)


def _env(short_configs: Path, **fields: Any) -> BipedWalkEnv:
    return BipedWalkEnv(config_dir=str(short_configs), **fields)


def _episode(
    env: BipedWalkEnv, actions: np.ndarray, **reset: Any
) -> tuple[list[np.ndarray], list[float], list[dict[str, Any]]]:
    obs, info = env.reset(**reset)
    observations, rewards, infos = [obs], [], [info]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return observations, rewards, infos


def _episode_steps(
    env: BipedWalkEnv, actions: np.ndarray
) -> tuple[list[np.ndarray], list[float], list[dict[str, Any]]]:
    """Step an env already reset through ``actions`` until its episode ends."""
    observations, rewards, infos = [], [], []
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
        if terminated or truncated:
            break
    return observations, rewards, infos


def _actions(n: int, seed: int, size: float = 1.0, width: int = 12) -> np.ndarray:
    return (np.random.default_rng(seed).uniform(-1, 1, (n, width)) * size).astype(np.float32)


def _same_infos(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        x = {k: v for k, v in x.items() if k != "episode_figures"}
        y = {k: v for k, v in y.items() if k != "episode_figures"}
        assert x == y


@pytest.mark.parametrize(
    "mode", [m if m == "hybrid" else pytest.param(m, marks=pytest.mark.slow) for m in MODES]
)
def test_gymnasium_and_sb3_checkers_pass(short_configs: Path, mode: str) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = _env(short_configs, mode=mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


def test_registered_limit_is_the_shipped_plan_length() -> None:
    env = gym.make(envs.ENV_ID, disturbances=None)
    assert env.spec is not None
    assert env.spec.max_episode_steps == len(env.unwrapped.program.plan)  # type: ignore[attr-defined]
    assert env.spec.max_episode_steps == GaitConfig.from_yaml(CONFIG_DIR / "gait.yaml").n_ticks
    env.close()


STEP_STATE_GROUPS = ["attitude", "foot_wrenches", "loading", "step_state"]


@pytest.mark.parametrize(
    "fields",
    [{}, {"hybrid_base": "paper-step", "action": {"groups": ["step", "foot", "com"]}}],
    ids=["foot", "step-foot-com-on-paper-step"],
)
def test_same_seed_same_episode_bit_for_bit(short_configs: Path, fields: dict[str, Any]) -> None:
    """A whole (disturbed) episode twice from one seed; a second reset(seed) repeats it
    (with the step channel too: the rebuilt plans are the same plans)."""
    actions = _actions(400, seed=7, size=0.5, width=17 if fields else 12)
    env = _env(short_configs, **fields)
    first = _episode(env, actions, seed=11)
    second = _episode(env, actions, seed=11)
    other = _episode(_env(short_configs, **fields), actions, seed=11)
    for run in (second, other):
        # random steps of up to 4 cm a tick topple the short walk sooner
        assert len(run[0]) == len(first[0]) > (100 if fields else 300)
        for a, b in zip(first[0], run[0], strict=True):
            np.testing.assert_array_equal(a, b)
        assert run[1] == first[1]
        _same_infos(first[2], run[2])
    assert first[2][-1]["episode_figures"] == second[2][-1]["episode_figures"]


def test_hybrid_at_zero_is_paper_and_learned_at_zero_is_open_loop(short_configs: Path) -> None:
    zeros = np.zeros((400, 12), dtype=np.float32)
    pin = {"seed": 3, "options": {"scenario": LANDING, "seed": 3}}
    for policy_mode, analytic_mode in (("hybrid", "paper"), ("learned", "open-loop")):
        learned = _episode(_env(short_configs, mode=policy_mode), zeros, **pin)
        analytic = _episode(_env(short_configs, mode=analytic_mode), zeros, **pin)
        assert len(learned[0]) == len(analytic[0])
        for a, b in zip(learned[0], analytic[0], strict=True):
            np.testing.assert_array_equal(a, b)
        assert learned[1] == analytic[1]
        figures = (learned[2][-1]["episode_figures"], analytic[2][-1]["episode_figures"])
        assert {**figures[0], "mode": ""} == {**figures[1], "mode": ""}


def test_analytic_modes_ignore_the_action(short_configs: Path) -> None:
    env = _env(short_configs, mode="paper")
    pin = {"options": {"scenario": LANDING, "seed": 4}}
    one = _episode(env, _actions(400, seed=1), **pin)
    two = _episode(env, _actions(400, seed=2), **pin)
    for a, b in zip(one[0], two[0], strict=True):
        np.testing.assert_array_equal(a, b)
    assert one[1] == two[1]


def test_reward_is_the_sum_of_its_terms(short_configs: Path) -> None:
    env = _env(short_configs, mode="hybrid")
    _, rewards, infos = _episode(env, _actions(150, seed=5, size=0.3), seed=2)
    seen = set()
    for reward, info in zip(rewards, infos[1:], strict=True):
        parts = [info[f"reward_{term}"] for term in TERMS]
        assert reward == pytest.approx(sum(parts), rel=1e-12, abs=1e-12)
        seen |= {term for term in TERMS if info[f"reward_{term}"] != 0.0}
    # the paper's double-support objective and the action costs really act
    assert {"alive", "mutual_force", "twist", "moment_n", "action", "smoothness"} <= seen


def test_episode_figures_equal_run_episode(short_configs: Path) -> None:
    run = RunConfig.load(short_configs)
    expected = run_episode(run, "paper", 6, LANDING).to_dict()
    env = _env(short_configs, mode="paper")
    *_, infos = _episode(
        env, np.zeros((500, 12), np.float32), options={"scenario": LANDING, "seed": 6}
    )
    got = infos[-1]["episode_figures"]
    for figures in (expected, got):
        figures.pop("wall_time")
    assert got == expected


@pytest.mark.parametrize(
    "fields",
    [
        {},
        {"observation": {"groups": STEP_STATE_GROUPS}},
        {
            "hybrid_base": "paper-step",
            "action": {"groups": ["foot", "step", "com"]},
            "observation": {"groups": STEP_STATE_GROUPS},
        },
    ],
    ids=["foot", "foot-step-state", "step-com-on-paper-step-step-state"],
)
def test_observations_come_from_the_codes_and_the_plan_only(
    short_configs: Path, fields: dict[str, Any]
) -> None:
    """Feed a second env the first one's raw codes while its sensing reads garbage truth:
    the observation streams are identical, so nothing but the codes (and the plan and the
    controller's own commands) reaches them. With the step and CoM groups on the stepping
    base, the plan itself is rebuilt by the commands and the stepper, from the codes too;
    the step_state group (the DCM estimate, made by an observer without a stepper) too."""
    pin = {"options": {"scenario": LANDING, "seed": 8}}
    size = 12 + (5 if "action" in fields else 0)
    actions = _actions(120, seed=9, size=0.3, width=size)
    recorded: list[Any] = []
    source = _env(short_configs, mode="hybrid", **fields)
    source.reset(**pin)
    sensing = source.controller.sensing
    original = sensing.sample_codes

    def recording(sensordata: np.ndarray) -> Any:
        recorded.append(original(sensordata))
        return recorded[-1]

    sensing.sample_codes = recording  # type: ignore[method-assign]
    first = [source._observe()]
    for action in actions:
        first.append(source.step(action)[0])

    replay = _env(short_configs, mode="hybrid", **fields)
    replay.reset(**pin)
    codes = iter(recorded)
    garbage = np.random.default_rng(0)

    def replaying(sensordata: np.ndarray) -> Any:
        sensordata[:] = garbage.normal(size=sensordata.shape) * 1e3  # truth scrambled
        return next(codes)

    replay.controller.sensing.sample_codes = replaying  # type: ignore[method-assign]
    second = [replay._observe()]
    for action in actions:
        second.append(replay.step(action)[0])
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)
    if "action" in fields:  # the commands did rebuild the plan
        assert source.controller.online.rebuilds > 0


def test_episode_draws_depend_only_on_seed_and_index(short_configs: Path) -> None:
    env = _env(short_configs)
    draws = []
    for first_length in (5, 60):
        env.reset(seed=21)
        for _ in range(first_length):
            env.step(np.zeros(12, np.float32))
        _, info = env.reset()
        draws.append((info["scenario"], info["scale"], info["episode_seed"]))
    assert draws[0] == draws[1]
    _, info = env.reset(seed=22)
    assert info["episode_seed"] != draws[0][2]


def test_observation_structure_and_bounds(short_configs: Path) -> None:
    groups = ["attitude", "foot_wrenches", "loading", "phase", "support", "body_rate",
              "analytic_correction", "last_action", "sensor_health", "step_state"]  # fmt: skip
    env = _env(short_configs, observation={"groups": groups})
    obs, _ = env.reset(seed=0)
    structure = env.observation_structure
    assert list(structure) == groups
    assert sum(s.stop - s.start for s in structure.values()) == obs.shape[0]
    for _ in range(50):
        obs = env.step(env.action_space.sample())[0]
        assert env.observation_space.contains(obs)
    # the attitude group is two unit columns of R_n; loading sums to one on the ground
    columns = obs[structure["attitude"]].reshape(2, 3)
    np.testing.assert_allclose(np.linalg.norm(columns, axis=1), 1.0, atol=1e-5)
    assert obs[structure["loading"]].sum() == pytest.approx(1.0, abs=1e-6)


def test_bad_input_is_named(short_configs: Path) -> None:
    env = _env(short_configs)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.full(12, np.nan, np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(11, np.float32))
    with pytest.raises(ConfigError, match="groups"):
        _env(short_configs, observation={"groups": ["attitude", "torso_truth"]})
    with pytest.raises(ConfigError, match="mode"):
        _env(short_configs, mode="magic")
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"senario": LANDING})


def test_render_rgb_array(short_configs: Path) -> None:
    env = _env(short_configs, render_mode="rgb_array", render_width=64, render_height=48)
    env.reset(seed=0)
    frame = env.render()
    assert frame is not None and frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 0.0  # not a blank image
    env.close()


def test_distribution_scales_magnitudes_and_validates(tmp_path: Path) -> None:
    suite = load_suite(CONFIG_DIR / "scenarios" / "drive_errors.yaml")
    drive = suite.scenarios[-1]
    half = scale_scenario(drive, 0.5).families[0]
    original = drive.families[0]
    assert half.servo_lag_s == pytest.approx(0.5 * original.servo_lag_s)  # type: ignore[union-attr]
    assert half.kp_scale - 1.0 == pytest.approx(0.5 * (original.kp_scale - 1.0))  # type: ignore[union-attr]
    training = DisturbanceDistribution.load(CONFIG_DIR / "disturbances" / "training.yaml")
    rng = np.random.default_rng(0)
    names = {training.draw(rng)[0].name.split("_x")[0] for _ in range(200)}
    assert names == {entry.scenario.name for entry in training.entries}
    bad = tmp_path / "bad.yaml"
    bad.write_text("entries:\n  - weight: -1\n    scenario: {name: flat}\n")
    with pytest.raises(ConfigError, match="weight"):
        DisturbanceDistribution.load(bad)


def test_rewards_and_figures_are_the_readable_forms_of_the_recorded_truth(
    short_configs: Path,
) -> None:
    """The env computes each tick's double-support figures once, by the graders' float forms,
    for its reward and its quality meter, and its error and tilt series in one pass at the
    end. Recompute all of it tick by tick from the recorded truth with the readable forms
    (``double_support_tick`` on ``sole_wrenches_world``, ``reward_terms``, a
    ``QualityMeter`` fed by ``update``, ``tilt_between``, ``np.mean``): the same floats."""
    tiles = load_suite(CONFIG_DIR / "scenarios" / "tilted_tiles.yaml").scenarios[1]
    env = _env(short_configs, mode="hybrid")
    env.reset(options={"scenario": tiles, "seed": 12})
    controller = env.controller
    start, ticks = controller.truth(), []
    original_tick = controller.tick

    def recording(*args: Any, **kwargs: Any) -> Any:
        result = original_tick(*args, **kwargs)
        assert result.truth.contact_wrench.shape == (2, 6)  # solved in its tick, kept
        ticks.append(result)
        return result

    controller.tick = recording  # type: ignore[method-assign]
    actions = _actions(400, seed=13, size=0.3)
    _, rewards, infos = _episode_steps(env, actions)
    assert len(ticks) == len(rewards) > 300 and "episode_figures" in infos[-1]

    offsets = robot.sensor_offsets(controller.model, controller.ids)
    ground = controller.disturbance.ground_normal
    meter, previous_pos, previous_truth = QualityMeter(), None, start
    tilts, attitude, force, moment = [], [], [], []
    steps, fell, last_action, double_ticks = 0, False, np.zeros(12), 0
    for result, action, reward, info in zip(ticks, actions, rewards, infos, strict=False):
        truth, sample = result.truth, result.sample
        normals = np.array([ground(*truth.foot_pos[j, :2]) for j in range(2)])
        wrenches = sole_wrenches_world(truth, offsets)
        figures = meter.update(
            sample.old_foot, sample.step_index, np.asarray(sample.normal_force_pred),
            wrenches, truth.foot_pos, truth.foot_rot, normals,
        )  # fmt: skip
        expected_figures = (
            None
            if sample.old_foot is None
            else double_support_tick(
                sample.old_foot, np.asarray(sample.normal_force_pred), wrenches,
                truth.foot_pos, truth.foot_rot, normals, previous_pos,
            )
        )  # fmt: skip
        assert repr(figures) == repr(expected_figures)
        double_ticks += figures is not None
        applied = np.clip(action.astype(np.float64), -1.0, 1.0)
        terms = reward_terms(
            TaskTick(
                fell=result.fell,
                fell_now=result.fell and not fell,
                steps_gained=result.steps_on_plan - steps,
                torso_tilt=torso_tilt(truth.torso_rot),
                double_support=expected_figures,
                action=applied,
                previous_action=last_action,
            ),
            body_weight=env.body_weight,
        )
        parts = weighted(terms, env.cfg.reward)
        assert repr(reward) == repr(float(sum(parts.values())))
        assert repr({k: info[k] for k in parts}) == repr(parts)
        est = result.estimates
        attitude.append(tilt_between(est.attitude.rotation, previous_truth.torso_rot))
        errors = [est.feet[j].wrench - previous_truth.fts_wrench[j] for j in range(2)]
        force.append(float(np.mean([e[:3] @ e[:3] for e in errors])))
        moment.append(float(np.mean([e[3:] @ e[3:] for e in errors])))
        tilts.append(tilt_between(truth.torso_rot, np.eye(3)))
        previous_pos, previous_truth, last_action = truth.foot_pos, truth, applied
        steps, fell = result.steps_on_plan, result.fell
    assert double_ticks > 50

    figures = infos[-1]["episode_figures"]
    assert repr(figures["quality"]) == repr(meter.summary())
    assert repr(figures["phases"]) == repr([dataclasses.asdict(p) for p in meter.phases])
    degrees = np.degrees(np.asarray(tilts)), np.degrees(np.asarray(attitude))
    assert figures["tilt_rms_deg"] == float(np.sqrt(np.mean(degrees[0] ** 2)))
    assert figures["tilt_max_deg"] == float(degrees[0].max())
    assert figures["attitude_error_rms_deg"] == float(np.sqrt(np.mean(degrees[1] ** 2)))
    assert figures["attitude_error_max_deg"] == float(degrees[1].max())
    assert figures["foot_force_error_rms_pct"] == float(
        100.0 * np.sqrt(np.mean(force)) / env.body_weight
    )
    assert figures["foot_moment_error_rms"] == float(np.sqrt(np.mean(moment)))
    # without the grader the env computes the same figures itself: the same rewards
    ungraded = _env(short_configs, mode="hybrid", episode_figures=False)
    ungraded.reset(options={"scenario": tiles, "seed": 12})
    assert repr(_episode_steps(ungraded, actions)[1]) == repr(rewards)


def test_a_prepared_episode_is_the_episode_reset_would_build(short_configs: Path) -> None:
    """``prepare_next_episode`` only moves the reset's work earlier: the next plain reset
    starts the same episode (info, observations, rewards, figures) as an env that never
    prepared; a seeded reset, a pinned scenario or a new magnitude build their own."""
    actions = _actions(400, seed=5, size=0.5)
    plain, ahead = _env(short_configs), _env(short_configs)
    assert ahead.prepare_next_episode() is False  # no seed stream before the first reset
    for env in (plain, ahead):
        env.reset(seed=31)
        env.step(actions[0])
    assert ahead.prepare_next_episode() is True
    assert ahead.prepare_next_episode() is False  # built once
    for _ in range(2):  # the prepared episode, then one built at reset as usual
        runs = [_episode(env, actions) for env in (plain, ahead)]
        (obs_a, rewards_a, infos_a), (obs_b, rewards_b, infos_b) = runs
        assert infos_a[0] == infos_b[0]
        assert len(obs_a) > 1
        for a, b in zip(obs_a, obs_b, strict=True):
            np.testing.assert_array_equal(a, b)
        assert rewards_a == rewards_b
        assert infos_a[-1]["episode_figures"] == infos_b[-1]["episode_figures"]
        _same_infos(infos_a, infos_b)
    assert (plain.prepared_resets, ahead.prepared_resets) == (0, 1)
    assert ahead.prepare_next_episode() is True
    for env in (plain, ahead):  # the curriculum moved on: the built episode is stale
        env.set_disturbance_magnitude(0.5)
    (obs_a, info_a), (obs_b, info_b) = (env.reset() for env in (plain, ahead))
    assert info_a == info_b
    np.testing.assert_array_equal(obs_a, obs_b)
    assert ahead.prepare_next_episode() is True
    pinned = {"scenario": LANDING, "seed": 8}
    first, second = (_episode(env, actions[:30], options=pinned) for env in (plain, ahead))
    assert first[2][0] == second[2][0] == {**first[2][0], "scenario": "landing_test"}
    np.testing.assert_array_equal(first[0][-1], second[0][-1])
    assert ahead.prepared_resets == 1  # neither the stale nor the pinned one was taken


def test_a_pinned_scenario_is_not_served_the_prepared_episode_of_its_seed(
    short_configs: Path,
) -> None:
    """A reset that pins a scenario with the very seed of the episode built ahead gets its
    pinned scenario, not the drawn one the prepared episode holds."""
    env = _env(short_configs)
    env.reset(seed=31)
    assert env.prepare_next_episode()
    seed = env._drawn_seed(env._episode)  # the prepared episode's own seed
    _, info = env.reset(options={"scenario": LANDING, "seed": seed})
    assert info["scenario"] == "landing_test" and info["episode_seed"] == seed
    assert env.prepared_resets == 0
