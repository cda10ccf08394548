"""The reward's saturating costs and their scales (envs/rewards.py), against the formula
sat(u) = -(1 - exp(-u^2)) written out here, and the env's use of configured scales."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from envs.env_config import EnvConfig
from envs.metrics import DoubleSupportTick
from envs.rewards import RewardScales, reward_terms
from envs.task import TaskTick
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError

BODY_WEIGHT = 450.0
TICK = DoubleSupportTick(
    mutual_force_l=30.0, twist_l=-2.5, moment_n=1.5, rocking=(0.01, 0.03), slip=(4e-4, 2e-4)
)


def _terms(scales: RewardScales) -> dict[str, float]:
    zero = np.zeros(12)
    return reward_terms(
        TaskTick(
            fell=False,
            fell_now=False,
            steps_gained=0,
            torso_tilt=0.03,
            double_support=TICK,
            action=zero,
            previous_action=zero,
        ),
        body_weight=BODY_WEIGHT,
        scales=scales,
    )


def _sat(u: float) -> float:
    return -(1.0 - math.exp(-u * u))


@pytest.mark.parametrize(
    "scales",
    [RewardScales(), RewardScales(tilt_rad=0.1, mutual_force_share=0.25, twist_nm=5.0,
                                  moment_n_nm=4.0, rocking_deg=2.0, slip_m=2e-3)],
)  # fmt: skip
def test_each_cost_is_the_saturated_ratio_to_its_scale(scales: RewardScales) -> None:
    terms = _terms(scales)
    assert terms["upright"] == pytest.approx(_sat(0.03 / scales.tilt_rad))
    force_scale = scales.mutual_force_share * BODY_WEIGHT
    assert terms["mutual_force"] == pytest.approx(_sat(30.0 / force_scale))
    assert terms["twist"] == pytest.approx(_sat(2.5 / scales.twist_nm))  # sign does not matter
    assert terms["moment_n"] == pytest.approx(_sat(1.5 / scales.moment_n_nm))
    assert terms["rocking"] == pytest.approx(_sat(0.02 / math.radians(scales.rocking_deg)))
    assert terms["slip"] == pytest.approx(-(1.0 - math.exp(-6e-4 / scales.slip_m)))


def test_the_defaults_are_the_documented_scales() -> None:
    """0.05 rad, 0.1 m g, 4 N·m, 4 N·m, 1 deg, 1 mm (the module docstring)."""
    terms = _terms(RewardScales())
    assert terms["twist"] == pytest.approx(_sat(2.5 / 4.0))
    assert terms["mutual_force"] == pytest.approx(_sat(30.0 / 45.0))
    assert terms["rocking"] == pytest.approx(_sat(0.02 / (math.pi / 180.0)))


def test_a_scale_must_be_positive_and_is_named() -> None:
    with pytest.raises(ConfigError, match="twist_nm"):
        EnvConfig.from_mapping({"reward_scales": {"twist_nm": 0.0}})
    with pytest.raises(ConfigError, match="reward_scales"):
        EnvConfig.from_mapping({"reward_scales": {"twist": 1.0}})


def test_the_env_uses_its_configured_scales(short_configs: Path) -> None:
    """The same pinned episode under larger scales: every double-support cost is smaller
    in size at every tick where it acts (sat is monotone in |u|), the other terms equal."""
    rng = np.random.default_rng(4)
    actions = (rng.uniform(-1, 1, (200, 12)) * 0.3).astype(np.float32)
    wide = {"twist_nm": 8.0, "moment_n_nm": 8.0, "mutual_force_share": 0.4}
    runs = []
    for scales in ({}, wide):
        env = BipedWalkEnv(
            config_dir=str(short_configs), mode="hybrid", disturbances=None, reward_scales=scales
        )
        env.reset(seed=3)
        infos = [env.step(a)[4] for a in actions]
        runs.append(infos)
    acted = 0
    for narrow_info, wide_info in zip(*runs, strict=True):
        for term in ("mutual_force", "twist", "moment_n"):
            key = f"reward_{term}"
            if narrow_info[key] != 0.0:
                acted += 1
                assert abs(wide_info[key]) < abs(narrow_info[key])
        for term in ("alive", "upright", "action", "slip", "rocking"):
            assert wide_info[f"reward_{term}"] == narrow_info[f"reward_{term}"]
    assert acted > 30


def test_a_tick_standing_is_worth_more_than_any_costs() -> None:
    """The documented invariant of the default weights: bounded costs in [-1, 0] whose
    weights sum below ``alive``, so every standing tick's reward is positive."""
    from envs.rewards import RewardWeights

    weights = RewardWeights()
    costs = ("upright", "mutual_force", "twist", "moment_n", "rocking", "slip", "action",
             "smoothness")  # fmt: skip
    assert sum(getattr(weights, c) for c in costs) < weights.alive
    worst = reward_terms(
        TaskTick(
            fell=False,
            fell_now=False,
            steps_gained=0,
            torso_tilt=1.0,
            double_support=DoubleSupportTick(1e4, 1e3, 1e3, (1.0, 1.0), (1.0, 1.0)),
            action=np.ones(12),
            previous_action=-np.ones(12),
        ),
        body_weight=BODY_WEIGHT,
    )
    assert all(-1.0 <= worst[c] <= 0.0 for c in costs)
    assert sum(getattr(weights, t) * v for t, v in worst.items()) > 0.0
