"""Training's push horizon (issue 22, item 3): a pushed episode is truncated a set time after
its last push ends, an unpushed one runs whole, and only the training envs are wrapped."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from training.rl.push_horizon import PushHorizon
from training.rl.train_config import TrainConfig

PUSH = Scenario.from_mapping(
    {
        "name": "push",
        "families": [{"family": "push", "force_n": 30.0, "duration_s": 0.1, "start_s": 1.0}],
    }
)
FLAT = Scenario.from_mapping({"name": "flat"})


def _steps_to_end(env, scenario: Scenario) -> tuple[int, float, bool, dict]:
    env.reset(options={"scenario": scenario, "seed": 2})
    zero = np.zeros(12, np.float32)
    for k in range(1, 10_000):
        _, _, terminated, truncated, info = env.step(zero)
        if terminated or truncated:
            return k, env.unwrapped.controller.plan_stage().t, terminated, info
    raise AssertionError("the episode never ended")


def test_a_pushed_episode_ends_after_its_push_and_an_unpushed_one_runs_whole(
    short_configs: Path,
) -> None:
    plain = BipedWalkEnv(config_dir=str(short_configs), disturbances=None)
    whole = _steps_to_end(plain, PUSH)[0]
    wrapped = PushHorizon(BipedWalkEnv(config_dir=str(short_configs), disturbances=None), 0.5)
    steps, t, terminated, info = _steps_to_end(wrapped, PUSH)
    assert not terminated and info["push_horizon"] is True
    assert 1.6 - 1e-9 <= t < 1.6 + 0.01 + 1e-9  # push 1.0-1.1 s, then 0.5 s
    assert steps < whole
    assert _steps_to_end(wrapped, FLAT)[0] == _steps_to_end(plain, FLAT)[0]
    with pytest.raises(ValueError, match="truncate_after_push_s"):
        PushHorizon(plain, 0.0)


def test_only_the_training_envs_are_wrapped(short_configs: Path) -> None:
    from training.rl.ppo import EnvFactory, make_vec_env

    cfg = TrainConfig.from_mapping(
        {"mode": "hybrid", "env": {"config_dir": str(short_configs)}, "n_envs": 1,
         "workers": 0, "truncate_after_push_s": 2.0}
    )  # fmt: skip
    venv = make_vec_env(cfg, 0)
    assert venv.venv.envs[0].env.__class__ is PushHorizon  # Monitor(PushHorizon(biped))
    venv.close()
    # validation and evaluation build the env from the env fields, which do not carry it
    assert not any("push" in key for key in cfg.env_fields())
    assert EnvFactory(cfg.env_fields(), 1)().env.__class__ is BipedWalkEnv
