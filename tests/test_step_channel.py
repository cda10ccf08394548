"""The step and CoM channels in the loop and the env (issue 21): groups, identities, authority.

- at a = 0 a hybrid with every group is its base, bit for bit (``paper``, and the stepping
  mode ``paper-step`` on an episode where the stepper steps);
- a step action moves where the simulated foot lands (simulator truth), a CoM action
  where the torso is aimed;
- the env's contracts hold with each group set (Gymnasium's and SB3's checkers), and a bad
  group or bound is a named error.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv

PUSH = Scenario(
    name="push_right",
    level="severe",
    families=[
        {
            "family": "push",
            "force_n": 150.0,
            "duration_s": 0.1,
            "azimuth_deg": 270.0,
            "start_s": 1.25,
        }
    ],
)
ALL_GROUPS = ("foot", "step", "com")


def _env(configs: Path, **fields) -> BipedWalkEnv:
    return BipedWalkEnv(config_dir=str(configs), disturbances=None, **fields)


def _episode(env: BipedWalkEnv, seed: int, scenario: Scenario | None, ticks: int | None = None):
    """Observations, rewards and step infos of a zero-action episode (pinned seed/scenario)."""
    obs, _ = env.reset(
        seed=0, options={"seed": seed, "scenario": scenario} if scenario else {"seed": seed}
    )
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    out = [obs]
    rewards, infos = [], []
    for _ in range(ticks or env.max_episode_steps):
        obs, reward, terminated, truncated, info = env.step(zero)
        out.append(obs)
        rewards.append(reward)
        infos.append(
            {k: v for k, v in info.items() if k not in ("episode_figures", "action_groups")}
        )
        if terminated or truncated:
            break
    return np.array(out), np.array(rewards), infos


@pytest.mark.parametrize("base", ["paper", "paper-step"])
def test_a_zero_action_hybrid_with_every_group_is_its_base(short_configs: Path, base: str) -> None:
    base_env = _env(short_configs, mode=base, observation={"groups": ["attitude", "loading"]})
    hybrid = _env(
        short_configs,
        mode="hybrid",
        hybrid_base=base,
        action={"groups": list(ALL_GROUPS)},
        observation={"groups": ["attitude", "loading"]},
    )
    assert hybrid.action_space.shape == (17,)
    obs_a, rew_a, info_a = _episode(base_env, 3, PUSH)
    obs_b, rew_b, info_b = _episode(hybrid, 3, PUSH)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)
    assert info_a == info_b
    adjusted = info_b[-1]["steps_adjusted"]
    # the stepping base steps on this push (else the identity would be paper's again)
    assert (adjusted > 0) == (base == "paper-step")


def test_a_step_action_moves_where_the_foot_lands(short_configs: Path) -> None:
    """Sideways by the full unit (8 cm, away from the other foot) on one swing: the plan's
    foothold moves by it, and the simulated sole lands within 1.5 cm of the moved one."""
    env = _env(short_configs, mode="hybrid", action={"groups": ["step"]})
    env.reset(seed=0, options={"seed": 1})
    controller = env.controller
    plan = controller.plan
    step = 1
    side = 0 if plan.footsteps[step].side == "left" else 1
    outward = 1.0 if side == 0 else -1.0
    reference = plan.footsteps[step].position.copy()
    land = round(plan.footsteps[step].t_land / plan.dt)
    liftoff = round(plan.liftoff_times[step] / plan.dt)
    action = np.zeros(3, dtype=np.float32)
    info = {}
    for tick in range(land + 20):
        action[1] = outward if liftoff <= tick < land else 0.0
        _, _, terminated, _, info = env.step(action)
        assert not terminated
        if tick == land + 15:
            true_sole = controller.truth().foot_pos[side]
    moved = controller.plan.footsteps[step].position
    np.testing.assert_allclose(moved[1] - reference[1], outward * 0.08, atol=1e-12)
    assert abs(true_sole[1] - moved[1]) < 0.015
    assert abs(true_sole[1] - reference[1]) > 0.06
    assert info["steps_adjusted"] == 1


def test_a_com_action_aims_the_torso(short_configs: Path) -> None:
    """One tick with the CoM reference offset a full unit forward puts the torso target
    about that much forward of the same tick's target without it (most of the mass moves
    with the torso)."""
    targets = []
    for unit in (0.0, 1.0):
        env = _env(short_configs, mode="hybrid", action={"groups": ["foot", "com"]})
        env.reset(seed=0, options={"seed": 2})
        for _ in range(40):
            env.step(np.zeros(14, dtype=np.float32))
        action = np.zeros(14, dtype=np.float32)
        action[12] = unit
        env.step(action)
        targets.append(env.controller._torso_guess.copy())
    shift = targets[1] - targets[0]
    assert 0.03 < shift[0] < 0.06  # 3 cm of CoM: the torso carries ~60 % of the mass
    assert abs(shift[1]) < 0.003


@pytest.mark.parametrize(
    ("mode", "groups"),
    [
        ("hybrid", ("step",)),
        ("hybrid", ALL_GROUPS),
        pytest.param("learned", ("step", "com"), marks=pytest.mark.slow),
        pytest.param("paper-step", ("foot",), marks=pytest.mark.slow),
    ],
)
def test_checkers_pass_with_each_group_set(short_configs: Path, mode: str, groups) -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = _env(short_configs, mode=mode, action={"groups": list(groups)})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


def test_the_action_structure_names_each_group(short_configs: Path) -> None:
    env = _env(short_configs, mode="hybrid", action={"groups": ["com", "foot", "step"]})
    assert env.action_structure == {"com": slice(0, 2), "foot": slice(2, 14), "step": slice(14, 17)}
    assert set(env.action_units) == {"com", "foot", "step"}
    # the step group may delay every touchdown by max_timing: the limit has room for it
    assert env.max_episode_steps == len(env.program.plan) + 10 * 4
    _, info = env.reset(seed=0)
    assert info["action_groups"] == ["com", "foot", "step"]


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        ({"action": {"groups": ["foot", "stepp"]}}, "stepp"),
        ({"action": {"groups": []}}, "groups"),
        ({"step": {"max_shift_y": -0.08}}, "max_shift_y"),
        ({"hybrid_base": "kajita"}, "hybrid_base"),
    ],
)
def test_a_bad_group_or_bound_is_a_named_config_error(short_configs: Path, fields, named) -> None:
    with pytest.raises(ValueError, match=named):
        _env(short_configs, mode="hybrid", **fields)


def test_analytic_modes_refuse_a_policy_step() -> None:
    from envs.correction_stage import CorrectionConfig, CorrectionStage

    stage = CorrectionStage("paper-step", CorrectionConfig())
    with pytest.raises(ValueError, match="step action"):
        stage.step_residual(np.zeros(3))
    hybrid = CorrectionStage("hybrid", CorrectionConfig())
    with pytest.raises(ValueError, match="step action"):
        hybrid.step_residual(np.array([0.0, np.nan, 0.0]))
    np.testing.assert_allclose(hybrid.step_residual(np.array([2.0, -0.5, 1.0])), [0.08, -0.04, 0.1])


def test_a_run_card_and_a_saved_policy_carry_the_groups_and_bounds() -> None:
    """What a policy was trained on, from the run card alone: its action groups, the step
    channel's bounds and the hybrid's base, so the env it is evaluated in is its own."""
    from training.rl.policy import _env_fields
    from training.rl.run_card import resolved_env
    from training.rl.train_config import TrainConfig

    cfg = TrainConfig(
        env={
            "action": {"groups": ["foot", "step"]},
            "hybrid_base": "paper-step",
            "step": {"max_shift_y": 0.05},
        },
    )
    resolved = resolved_env(cfg)
    assert resolved["action"] == {"groups": ["foot", "step"]}
    assert resolved["hybrid_base"] == "paper-step"
    assert resolved["step"]["max_shift_y"] == 0.05 and resolved["step"]["max_timing"] == 0.1
    fields = _env_fields({"config": {"env": {}}, "env_resolved": resolved})
    env = BipedWalkEnv(**fields, disturbances=None)
    assert env.action_structure == {"foot": slice(0, 12), "step": slice(12, 15)}
    assert env.run.correction.step.max_shift_y == 0.05
    assert env.run.correction.hybrid_base == "paper-step"
    # a card from before the step channel resolves to the shipped defaults
    plain = _env_fields({"config": {"env": {}}, "env_resolved": {"residual": resolved["residual"]}})
    assert "action" not in plain and "step" not in plain


@pytest.mark.parametrize("groups", [("foot",), ("step", "foot", "com")])
def test_each_group_of_the_action_reaches_the_controller(short_configs: Path, groups) -> None:
    """env.step splits the action by its structure: the foot slice reaches the correction as
    (2, 6) [left, right], the step and CoM slices as theirs (absent groups as none)."""
    env = _env(short_configs, mode="hybrid", action={"groups": list(groups)})
    env.reset(seed=0, options={"seed": 1})
    given = {}
    tick = env.controller.tick

    def spy(*args, **kwargs):
        given.update(kwargs)
        return tick(*args, **kwargs)

    env.controller.tick = spy  # type: ignore[method-assign]
    action = np.linspace(-0.9, 0.9, env.action_space.shape[0]).astype(np.float32)
    env.step(action)
    where = env.action_structure
    np.testing.assert_array_equal(given["action"], action[where["foot"]].reshape(2, 6))
    for name, key in (("step", "step_action"), ("com", "com_action")):
        if name in where:
            np.testing.assert_array_equal(given[key], action[where[name]])
        else:
            assert given[key] is None


def test_the_last_action_group_holds_the_whole_action(short_configs: Path) -> None:
    """With the step group the action has 15 values, and the last-action observation holds
    all of them (clipped as applied), not the foot group's 12."""
    env = _env(
        short_configs,
        mode="hybrid",
        action={"groups": ["foot", "step"]},
        observation={"groups": ["attitude", "last_action"]},
    )
    where = env.observation_structure["last_action"]
    assert where.stop - where.start == 15
    env.reset(seed=0, options={"seed": 1})
    action = np.linspace(-1.5, 1.5, 15).astype(np.float32)
    obs, *_ = env.step(action)
    np.testing.assert_allclose(obs[where], np.clip(action, -1.0, 1.0), rtol=0, atol=1e-7)


def test_the_step_and_com_actions_are_clipped_on_both_sides_and_named() -> None:
    from envs.correction_stage import CorrectionConfig, CorrectionStage

    hybrid = CorrectionStage("hybrid", CorrectionConfig())
    np.testing.assert_allclose(
        hybrid.step_residual(np.array([-1.5, 3.0, -2.0])), [-0.08, 0.08, -0.1]
    )
    np.testing.assert_allclose(hybrid.com_residual(np.array([2.0, -2.0])), [0.03, -0.03])
    np.testing.assert_allclose(hybrid.com_residual(np.array([0.5, -0.25])), [0.015, -0.0075])
    assert hybrid.com_residual(None) is None
    with pytest.raises(ValueError, match=r"^com action\b"):
        hybrid.com_residual(np.array([np.inf, 0.0]))
    with pytest.raises(ValueError, match="takes no policy CoM action"):
        CorrectionStage("paper", CorrectionConfig()).com_residual(np.zeros(2))


def test_kajitas_correction_runs_in_the_loop() -> None:
    """The Kajita stabiliser's stage on the robot: a walk's first ticks in kajita mode give
    a foot correction that is not zero (its damping acts on the sensed wrenches)."""
    from envs.episode import RunConfig, build_controller

    controller, _, _ = build_controller(RunConfig.load(), "kajita", 0)
    corrections = [controller.tick().analytic_correction for _ in range(150)]
    assert np.all(np.isfinite(corrections)) and np.any(np.abs(corrections) > 1e-6)
