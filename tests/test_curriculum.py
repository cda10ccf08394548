"""The disturbance curriculum: the distribution's magnitude cap, the env's setter, the
train config's schedule, the training callback that sets it, and resuming an experiment
whose runs predate the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from envs.distribution import DisturbanceDistribution
from envs.disturbances import family_named
from envs.resources import CONFIG_DIR
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.rl.train_config import CurriculumConfig, TrainConfig

TRAINING = CONFIG_DIR / "disturbances" / "training.yaml"


def test_a_capped_draw_is_the_same_draw_with_every_magnitude_scaled() -> None:
    distribution = DisturbanceDistribution.load(TRAINING)
    for seed in range(20):
        full, factor = distribution.draw(np.random.default_rng(seed))
        capped, capped_factor = distribution.draw(np.random.default_rng(seed), magnitude=0.4)
        assert capped_factor == pytest.approx(0.4 * factor)
        for big, small in zip(full.families, capped.families, strict=True):
            assert type(big) is type(small)
            for name, value in big.to_dict().items():
                if name in family_named(big.family).magnitudes:
                    assert small.to_dict()[name] == pytest.approx(0.4 * value), name
                elif name != "kp_scale":  # its error scales: 1 + (kp - 1) x factor
                    assert small.to_dict()[name] == value, name
    with pytest.raises(ValueError, match="magnitude"):
        distribution.draw(np.random.default_rng(0), magnitude=1.5)


def test_the_env_draws_its_next_episode_at_the_set_magnitude(short_configs: Path) -> None:
    scales = []
    for magnitude in (1.0, 0.5):
        env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
        env.set_disturbance_magnitude(magnitude)
        scales.append([env.reset(seed=11 if i == 0 else None)[1]["scale"] for i in range(3)])
    assert np.allclose(np.array(scales[1]), 0.5 * np.array(scales[0]))
    with pytest.raises(ValueError, match="disturbance magnitude"):
        env.set_disturbance_magnitude(float("nan"))


def test_the_schedule_rises_linearly_from_start_to_one() -> None:
    curriculum = CurriculumConfig(start=0.2, full_at=0.5)
    assert curriculum.magnitude(0, 1000) == pytest.approx(0.2)
    assert curriculum.magnitude(250, 1000) == pytest.approx(0.6)
    assert curriculum.magnitude(500, 1000) == pytest.approx(1.0)
    assert curriculum.magnitude(900, 1000) == pytest.approx(1.0)
    with pytest.raises(ConfigError, match="full_at"):
        CurriculumConfig.from_mapping({"full_at": 0.0})
    with pytest.raises(ConfigError, match="disturbances"):
        TrainConfig.from_mapping({"env": {"disturbances": None}, "curriculum": {}})


def test_training_sets_the_magnitude_each_rollout(short_configs: Path, tmp_path: Path) -> None:
    """A tiny run with a curriculum: each rollout runs at the schedule's value at its start
    (0, 128, 256, 384 of 512 steps), and each rollout's end already sets the next one's (the
    step count does not move during the update), for the episodes built meanwhile."""
    from training.rl.ppo import train

    cfg = TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": str(TRAINING)},
            "timesteps": 512,
            "n_envs": 1,
            "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 1},
            "validation": None,
            "checkpoint_every_steps": 512,
            "curriculum": {"start": 0.2, "full_at": 1.0},
        }
    )
    seen: list[float] = []
    original = BipedWalkEnv.set_disturbance_magnitude

    def recording(self: BipedWalkEnv, magnitude: float) -> None:
        seen.append(magnitude)
        original(self, magnitude)

    BipedWalkEnv.set_disturbance_magnitude = recording  # type: ignore[method-assign]
    try:
        train(cfg, 0, tmp_path / "run")
    finally:
        BipedWalkEnv.set_disturbance_magnitude = original  # type: ignore[method-assign]

    def at(steps: int) -> float:
        return 0.2 + 0.8 * steps / 512

    starts = [at(0), at(128), at(256), at(384)]
    ends = [at(128), at(256), at(384), at(512)]
    assert seen == pytest.approx([m for pair in zip(starts, ends, strict=True) for m in pair])


def test_a_run_from_before_a_new_field_still_belongs_to_its_experiment(tmp_path: Path) -> None:
    from training.experiments.compare import _check_same_config

    cfg = TrainConfig.load(CONFIG_DIR / "train" / "hybrid.yaml")
    card = {"config": {k: v for k, v in cfg.to_dict().items() if k != "curriculum"}}
    (tmp_path / "run_card.json").write_text(json.dumps(card))
    _check_same_config(tmp_path, cfg)  # the field absent from the card is at its default
    with_curriculum = cfg.model_copy(update={"curriculum": CurriculumConfig()})
    with pytest.raises(ValueError, match="curriculum"):
        _check_same_config(tmp_path, with_curriculum)


def test_the_severe_distribution_is_training_at_its_severe_magnitudes(tmp_path: Path) -> None:
    """``training_severe.yaml`` (issue 22, item 5): training.yaml's entries, each drawn at
    0.8-1.25 x instead of 0-1.25 x; a bad include scale is an error naming it."""
    training = DisturbanceDistribution.load(TRAINING)
    severe = DisturbanceDistribution.load(TRAINING.with_name("training_severe.yaml"))
    assert [e.scenario for e in severe.entries] == [e.scenario for e in training.entries]
    assert [e.weight for e in severe.entries] == [e.weight for e in training.entries]
    assert {e.scale for e in severe.entries} == {(0.8, 1.25)}
    rng = np.random.default_rng(1)
    factors = [severe.draw(rng)[1] for _ in range(200)]
    assert min(factors) >= 0.8 and max(factors) <= 1.25
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"include: [{{file: {TRAINING}, scale: [1.0, 0.5]}}]\n")
    with pytest.raises(ConfigError, match="scale"):
        DisturbanceDistribution.load(bad)
