"""The exploration's initial std per action group (issue 22, item 4;
``policy.log_std_init_by_group``): each entry of a built model's ``log_std`` is its group's
value (SB3's diagonal Gaussian and gSDE's matrix alike), the other groups keep
``log_std_init``, and a group the env does not have or a value out of range is a named
config error."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.rl.train_config import TrainConfig

GROUPS = {"hybrid_base": "paper-step", "action": {"groups": ["foot", "step", "com"]}}


def _config(short_configs: Path, **ppo: Any) -> TrainConfig:
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None, **GROUPS},
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 64, **ppo},
            "policy": {"log_std_init": -2.0, "log_std_init_by_group": {"com": -4.0, "step": -3.0}},
            "validation": None,
        }
    )


@pytest.mark.parametrize(
    "ppo", [{}, {"use_sde": True, "sde_sample_freq": 8}], ids=["white", "gSDE"]
)
def test_each_groups_initial_std_is_its_own(short_configs: Path, ppo: dict[str, Any]) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ppo import build_model

    cfg = _config(short_configs, **ppo)
    env = BipedWalkEnv(**cfg.env_fields())
    structure = env.action_structure
    assert (structure["step"], structure["com"]) == (slice(12, 15), slice(15, 17))
    model = build_model(cfg, DummyVecEnv([lambda: env]), 0, None)
    log_std = model.policy.log_std.detach().numpy()
    columns = log_std if log_std.ndim == 1 else log_std.T  # gSDE: (latent, action)
    expected = np.array([-2.0] * 12 + [-3.0] * 3 + [-4.0] * 2)
    assert columns.shape[0] == 17
    for entry, value in enumerate(expected):
        np.testing.assert_array_equal(columns[entry], value)


def test_an_unknown_group_or_a_bad_value_is_a_named_config_error(
    short_configs: Path, tmp_path: Path
) -> None:
    data = _config(short_configs).to_dict()
    data["env"] = {"config_dir": str(short_configs)}  # the default groups: foot alone
    file = tmp_path / "train.yaml"
    file.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"log_std_init_by_group.*\['com', 'step'\]"):
        TrainConfig.load(file)
    with pytest.raises(ConfigError, match="log_std_init_by_group"):
        TrainConfig.from_mapping({"policy": {"log_std_init_by_group": {"foot": 5.0}}})
