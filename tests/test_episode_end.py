"""What a training run learns from: how an episode ends, what a fall costs, what an action
is clipped to and how it enters the correction (envs/walk_env.py, envs/rewards.py,
envs/grading.py, envs/correction_stage.py).

Each test states a meaning PPO depends on, checked against an independent truth: the
Gymnasium API's contract (``terminated`` is a state that ends the MDP, ``truncated`` a time
limit that PPO bootstraps through), the reward table of ``envs/rewards.py``, SPEC D9/S2's
ΔS = ΔS_paper + scale·a, and simulator truth crafted or forced by the config.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import yaml

from envs.correction_stage import CorrectionConfig, CorrectionStage, ResidualConfig
from envs.grading import WalkGrader, relative_step
from envs.rewards import RewardWeights, reward_terms, weighted
from envs.robot import ControllerConfig
from envs.task import TaskTick
from envs.walk_env import BipedWalkEnv

WEIGHTS = RewardWeights()


def _configs_with(short_configs: Path, tmp_path: Path, **controller: float) -> Path:
    """The short walk's configs with ``controller`` fields of robot.yaml replaced."""
    directory = tmp_path / "configs"
    import shutil

    shutil.copytree(short_configs, directory)
    robot = yaml.safe_load((directory / "robot.yaml").read_text())
    robot["controller"].update(controller)
    (directory / "robot.yaml").write_text(yaml.safe_dump(robot))
    return directory


def _run(env: BipedWalkEnv, action: np.ndarray, seed: int | None = 0) -> list[tuple[Any, ...]]:
    """One episode under a constant action: every step's (obs, reward, term, trunc, info);
    ``seed=None``: the episode already reset."""
    if seed is not None:
        env.reset(seed=seed)
    steps = []
    while True:
        step = env.step(action)
        steps.append(step)
        if step[2] or step[3]:
            return steps


# ------------------------------------------------------------------ the fall detector


def _rotation_about_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _graded(height: float, tilt: float) -> bool:
    """The detector's verdict on one tick of crafted truth (feet on the ground, as planned)."""
    grader = WalkGrader(ControllerConfig(fall_height=0.45, fall_tilt=0.785), tick_dt=0.01)
    sample = SimpleNamespace(contact=(True, True), foot_pos=np.zeros((2, 3)), foot_yaw=(0, 0))
    truth = SimpleNamespace(
        torso_pos=np.array([0.3, 0.0, height]),
        torso_rot=_rotation_about_x(tilt),
        contact_wrench=np.zeros((2, 6)),
        foot_pos=np.zeros((2, 3)),
        foot_rot=np.stack([np.eye(3), np.eye(3)]),
    )
    grader.update(0, sample, truth)  # type: ignore[arg-type]
    return grader.fell


@pytest.mark.parametrize(
    ("height", "tilt", "fell"),
    [
        (0.80, 0.0, False),  # upright and high: standing
        (0.80, 0.70, False),  # leaning, within the tilt limit
        (0.44, 0.0, True),  # low but upright: a collapse (height alone)
        (0.80, 0.80, True),  # high but tilted past the limit: tipping over (tilt alone)
        (0.30, 1.20, True),  # both
    ],
)
def test_a_fall_is_low_or_tilted_each_alone(height: float, tilt: float, fell: bool) -> None:
    """ControllerConfig: torso origin below fall_height OR tilt above fall_tilt (either one)."""
    assert _graded(height, tilt) is fell


def test_a_fall_is_remembered_after_the_robot_is_back_up() -> None:
    grader = WalkGrader(ControllerConfig(), tick_dt=0.01)
    sample = SimpleNamespace(contact=(True, True), foot_pos=np.zeros((2, 3)), foot_yaw=(0, 0))

    def truth(height: float) -> SimpleNamespace:
        return SimpleNamespace(torso_pos=np.array([0, 0, height]), torso_rot=np.eye(3))

    grader.update(0, sample, truth(0.2))  # type: ignore[arg-type]
    grader.update(1, sample, truth(0.9))  # type: ignore[arg-type]
    assert grader.fell


# ------------------------------------------------------------------ episode end


@pytest.mark.parametrize("limit", [{"fall_height": 2.0}, {"fall_tilt": 1e-9}])
def test_a_fall_terminates_pays_the_fall_once_and_no_alive(
    short_configs: Path, tmp_path: Path, limit: dict[str, float]
) -> None:
    """A robot that falls (forced on the first tick by a limit it cannot meet: by height
    alone, or by tilt alone) ends the MDP: terminated, not truncated, the fall's −weight
    paid on that tick and no alive bonus."""
    env = BipedWalkEnv(config_dir=str(_configs_with(short_configs, tmp_path, **limit)))
    steps = _run(env, np.zeros(12, np.float32))
    assert len(steps) == 1
    _, reward, terminated, truncated, info = steps[0]
    assert terminated is True and truncated is False
    assert info["reward_fall"] == -WEIGHTS.fall
    assert info["reward_alive"] == 0.0
    assert reward <= -WEIGHTS.fall + WEIGHTS.progress * info["steps_on_plan"]
    assert info["episode_figures"]["fell"] is True


def test_the_plan_end_truncates_and_standing_pays_alive_every_tick(short_configs: Path) -> None:
    """The paper's robot walks the short plan to its end on flat ground: every step before
    the last is neither terminated nor truncated, the last is truncated (a time limit: the
    value bootstraps there), never terminated; alive pays 1 a tick and the fall nothing."""
    env = BipedWalkEnv(config_dir=str(short_configs), mode="paper")
    _, reset_info = env.reset(seed=0)
    steps = _run(env, np.zeros(12, np.float32), seed=None)
    assert len(steps) == env.max_episode_steps
    assert not any(s[2] or s[3] for s in steps[:-1])
    assert steps[-1][2] is False and steps[-1][3] is True
    infos = [s[4] for s in steps]
    assert all(i["reward_alive"] == WEIGHTS.alive for i in infos)
    assert all(i["reward_fall"] == 0.0 for i in infos)
    # one tick a step; the progress term pays each step landed on plan, when it lands
    ticks = [i["tick"] for i in infos]
    assert ticks == list(range(ticks[0], ticks[0] + len(ticks)))
    on_plan = [0] + [i["steps_on_plan"] for i in infos]
    gained = [b - a for a, b in itertools.pairwise(on_plan)]
    assert [i["reward_progress"] for i in infos] == [WEIGHTS.progress * g for g in gained]
    assert sum(gained) == on_plan[-1] > 0
    # the last step's info says what the episode was and how it graded
    final = infos[-1]
    assert final["episode_figures"]["fell"] is False
    assert final["episode_figures"]["steps_on_plan"] == final["steps_on_plan"]
    assert final["episode_figures"]["steps_taken"] == final["steps_taken"] >= on_plan[-1]
    assert {k: final[k] for k in reset_info} == reset_info
    assert "episode_figures" not in infos[-2] and "episode_seed" not in infos[-2]


# ------------------------------------------------------------------ the reward's signs


def _terms(
    *,
    fell: bool = False,
    fell_now: bool = False,
    steps_gained: int = 0,
    action: np.ndarray | None = None,
    previous_action: np.ndarray | None = None,
) -> dict[str, float]:
    """One tick's terms, on flat ground (no double support), upright."""
    zero = np.zeros(12)
    return reward_terms(
        TaskTick(
            fell=fell,
            fell_now=fell_now,
            steps_gained=steps_gained,
            torso_tilt=0.0,
            double_support=None,
            action=zero if action is None else action,
            previous_action=zero if previous_action is None else previous_action,
        ),
        body_weight=400.0,
    )


def test_alive_pays_only_while_standing_and_the_fall_costs_only_on_its_tick() -> None:
    standing = weighted(_terms(fell=False, fell_now=False), WEIGHTS)
    falling = weighted(_terms(fell=True, fell_now=True), WEIGHTS)
    fallen = weighted(_terms(fell=True, fell_now=False), WEIGHTS)
    assert standing["reward_alive"] == WEIGHTS.alive and standing["reward_fall"] == 0.0
    assert falling["reward_alive"] == 0.0 and falling["reward_fall"] == -WEIGHTS.fall
    assert fallen["reward_alive"] == 0.0 and fallen["reward_fall"] == 0.0
    assert sum(falling.values()) < sum(fallen.values()) < sum(standing.values())


def test_the_action_costs_are_the_mean_squares_of_the_table() -> None:
    """action −mean(a²), smoothness −mean((a − a_prev)²)/4 (envs/rewards.py's table)."""
    action = np.array([1.0, -0.5] + [0.0] * 10)
    previous = np.array([-1.0, 0.5] + [0.0] * 10)
    terms = _terms(steps_gained=2, action=action, previous_action=previous)
    assert terms["action"] == pytest.approx(-(1.0 + 0.25) / 12)
    assert terms["smoothness"] == pytest.approx(-(4.0 + 1.0) / 12 / 4)
    assert terms["progress"] == 2.0


# ------------------------------------------------------------------ the action


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_an_action_beyond_the_box_acts_as_the_box_edge(short_configs: Path, sign: float) -> None:
    """±5 is clipped to ±1 on each side: the same episode, reward and next observations
    (the last-action group included) as ±1, and the action cost is that of |a| = 1."""
    fields = {"config_dir": str(short_configs), "mode": "hybrid"}
    fields["observation"] = {"groups": ["attitude", "foot_wrenches", "loading", "last_action"]}
    edge = BipedWalkEnv(**fields)
    beyond = BipedWalkEnv(**fields)
    edge.reset(seed=3)
    beyond.reset(seed=3)
    for _ in range(30):
        obs_edge, reward_edge, *_ = edge.step(np.full(12, sign, np.float32))
        obs_beyond, reward_beyond, *_, info_beyond = beyond.step(np.full(12, 5 * sign, np.float32))
        np.testing.assert_array_equal(obs_beyond, obs_edge)
        assert reward_beyond == reward_edge
    assert info_beyond["reward_action"] == pytest.approx(-WEIGHTS.action * 1.0)
    last = beyond.observation_structure["last_action"]
    np.testing.assert_array_equal(obs_beyond[last], np.full(12, sign, np.float32))


def test_the_analytic_modes_charge_no_action_cost(short_configs: Path) -> None:
    env = BipedWalkEnv(config_dir=str(short_configs), mode="paper")
    env.reset(seed=0)
    info = env.step(np.ones(12, np.float32))[4]
    assert info["reward_action"] == 0.0 and info["reward_smoothness"] == 0.0


def test_hybrid_adds_the_scaled_action_to_the_paper_and_learned_replaces_it() -> None:
    """SPEC D9/S2: ΔS = ΔS_paper + scale·a (hybrid), scale·a (learned); per unit
    max_translation m for Δx, Δy, Δz and max_rotation rad for Δα, Δβ, Δγ; clipped to ±1."""
    cfg = CorrectionConfig(residual=ResidualConfig(max_translation=0.002, max_rotation=0.01))
    analytic = np.arange(12.0).reshape(2, 6) * 1e-3
    action = np.array([[0.5, -1.0, 0.25, 1.0, -0.5, 3.0], [-2.0, 0.0, 1.0, 0.1, 0.2, -0.3]])
    unit = np.array([0.002] * 3 + [0.01] * 3)
    residual = np.clip(action, -1, 1) * unit
    np.testing.assert_allclose(
        CorrectionStage("hybrid", cfg).combine(analytic, action), analytic + residual
    )
    np.testing.assert_allclose(CorrectionStage("learned", cfg).combine(analytic, action), residual)
    np.testing.assert_array_equal(CorrectionStage("paper", cfg).combine(analytic, None), analytic)
    with pytest.raises(ValueError, match="takes no policy action"):
        CorrectionStage("paper", cfg).combine(analytic, action)
    with pytest.raises(ValueError, match="needs a policy action"):
        CorrectionStage("hybrid", cfg).combine(analytic, None)


# ------------------------------------------------------------------ steps on plan


@pytest.mark.parametrize(
    ("yaw_deg", "expected"),
    [(0.0, (0.15, 0.2)), (90.0, (0.2, -0.15)), (30.0, None)],
)
def test_a_step_is_measured_in_the_other_foots_yaw_axes(
    yaw_deg: float, expected: tuple[float, float] | None
) -> None:
    """The left foot 0.15 m ahead and 0.2 m left of the right: in a right foot's frame
    turned by 90° the step is 0.2 m along its x and 0.15 m to its right; at any yaw the
    step's length is kept (a rotation)."""
    feet = np.array([[1.15, 0.7, 0.0], [1.0, 0.5, 0.0]])
    step = relative_step(feet, math.radians(yaw_deg), 0)
    if expected is not None:
        np.testing.assert_allclose(step, expected, atol=1e-12)
    assert np.linalg.norm(step) == pytest.approx(0.25)
    np.testing.assert_allclose(relative_step(feet, math.radians(yaw_deg), 1), -step, atol=1e-12)


def test_an_action_that_is_not_finite_or_not_twelve_values_is_named(short_configs: Path) -> None:
    env = BipedWalkEnv(config_dir=str(short_configs))
    env.reset(seed=0)
    bad = np.zeros(12, np.float32)
    bad[4] = np.nan
    with pytest.raises(ValueError, match=r"^action contains NaN"):
        env.step(bad)
    with pytest.raises(ValueError, match=r"^action must have shape \(12\), got \(11,\)$"):
        env.step(np.zeros(11, np.float32))


def test_each_reset_draws_the_next_episode_and_names_flat_ground(short_configs: Path) -> None:
    """Three plain resets after one seeded reset: three different episode seeds (the stream
    moves on each time); with no distribution the scenario is "flat"; a pinned scenario that
    is not a Scenario is named."""
    env = BipedWalkEnv(config_dir=str(short_configs), disturbances=None, mode="paper")
    infos = [env.reset(seed=5)[1]] + [env.reset()[1] for _ in range(2)]
    assert len({info["episode_seed"] for info in infos}) == 3
    assert {info["scenario"] for info in infos} == {"flat"}
    with pytest.raises(ValueError, match=r"scenario must be an envs\.scenarios\.Scenario, got 'x'"):
        env.reset(options={"scenario": "x"})


def test_a_configured_action_unit_reaches_the_correction(short_configs: Path) -> None:
    """``residual`` overrides the corrector file's unit: one action unit is then 6 mm and
    0.03 rad in the hybrid's ΔS and in the analytic correction's observation scale."""
    unit = {"max_translation": 0.006, "max_rotation": 0.03}
    env = BipedWalkEnv(config_dir=str(short_configs), residual=unit)
    assert env.run.correction.residual.max_translation == 0.006
    assert env.run.correction.residual.max_rotation == 0.03
    env.reset(seed=0)
    stage = env.controller.correction
    analytic = np.zeros((2, 6))
    np.testing.assert_allclose(
        stage.combine(analytic, np.ones((2, 6))), np.tile([0.006] * 3 + [0.03] * 3, (2, 1))
    )


@pytest.mark.parametrize(("load", "counted"), [(15.0, 0), (20.0, 0), (60.0, 1)])
def test_a_touchdown_counts_as_a_step_only_when_it_carries_the_load(load, counted) -> None:
    """A planned touchdown is a step taken when, touchdown_check_s later, the robot stands
    and the landed foot carries more than touchdown_min_force (20 N): the load alone
    decides here, the robot standing upright."""
    cfg = ControllerConfig()
    grader = WalkGrader(cfg, tick_dt=0.01)
    feet = np.array([[0.0, 0.09, 0.0], [0.15, -0.09, 0.0]])
    wrench = np.zeros((2, 6))
    wrench[1, 2] = load
    truth = SimpleNamespace(
        torso_pos=np.array([0.0, 0.0, 0.9]),
        torso_rot=np.eye(3),
        contact_wrench=wrench,
        foot_rot=np.stack([np.eye(3)] * 2),
        foot_pos=feet,
    )
    swing = SimpleNamespace(contact=(True, False), foot_pos=feet, foot_yaw=(0.0, 0.0))
    landed = SimpleNamespace(contact=(True, True), foot_pos=feet, foot_yaw=(0.0, 0.0))
    grader.update(0, swing, truth)
    for tick in range(1, 2 + grader.check_ticks):
        grader.update(tick, landed, truth)
    assert not grader.fell
    assert (grader.steps_taken, grader.steps_on_plan) == (counted, counted)


@pytest.mark.parametrize(
    ("fell", "plan_done", "expected"),
    [(False, False, (False, False)), (True, False, (True, False)),
     (False, True, (False, True)), (True, True, (True, False))],
)  # fmt: skip
def test_a_fall_terminates_and_the_plan_end_truncates(
    fell: bool, plan_done: bool, expected: tuple[bool, bool]
) -> None:
    """The task's episode end (``envs/task.py``): a fall is terminal (no value after it),
    the plan's end a truncation (the value bootstraps), a fall on the last tick terminal."""
    from envs.task import TaskTick, episode_end

    zero = np.zeros(12)
    tick = TaskTick(
        fell=fell, fell_now=fell, steps_gained=0, torso_tilt=0.0, double_support=None,
        action=zero, previous_action=zero, plan_done=plan_done,
    )  # fmt: skip
    assert episode_end(tick) == expected
