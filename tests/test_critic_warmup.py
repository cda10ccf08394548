"""The critic's warm-up (issue 22; ``critic_warmup_steps``): the actor's parameters are
exactly those the action depends on and the value does not (autograd's word, for the plain,
the asymmetric and the recurrent policy), and a run's updates up to the warm-up's end leave
the actor bit for bit as it was built while the critic learns; after it, the actor learns."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.rl.critic_warmup import actor_parameters
from training.rl.train_config import TrainConfig


def _config(short_configs: Path, **fields: Any) -> TrainConfig:
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None},
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 64, "n_epochs": 2},
            "policy": {"zero_init_action": False},
            "validation": None,
            **fields,
        }
    )


def _model(cfg: TrainConfig) -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ppo import build_model

    return build_model(cfg, DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())]), 0, None)


def _touched(loss: torch.Tensor, policy: Any) -> set[str]:
    policy.zero_grad()
    loss.backward()
    return {n for n, p in policy.named_parameters() if p.grad is not None and p.grad.any()}


@pytest.mark.parametrize(
    "learner",
    [
        {},
        {"env": {"observation": {"privileged": ["push", "com_error"]}}},
        {"policy": {"zero_init_action": False, "recurrent": {"hidden_size": 8}}},
    ],
    ids=["plain", "privileged critic", "recurrent"],
)
def test_the_actors_parameters_are_what_the_action_reads(
    short_configs: Path, learner: dict[str, Any]
) -> None:
    base = _config(short_configs)
    env = {**base.env, **learner.get("env", {})}
    cfg = TrainConfig.from_mapping({**base.to_dict(), **learner, "env": env})
    policy = _model(cfg).policy
    names = {id(p): n for n, p in policy.named_parameters()}
    actor = {names[id(p)] for p in actor_parameters(policy)}
    size = policy.observation_space.shape[0]
    observations = torch.as_tensor(
        np.random.default_rng(0).normal(size=(6, size)), dtype=torch.float32
    )
    if cfg.policy.recurrent is None:
        distribution = policy.get_distribution(observations).distribution
        values = policy.predict_values(observations)
    else:
        zeros = torch.zeros(1, 1, 8)
        starts = torch.zeros(6)
        distribution = policy.get_distribution(observations, (zeros, zeros), starts)[0]
        distribution = distribution.distribution
        values = policy.predict_values(observations, (zeros, zeros), starts)
    action_reads = _touched(distribution.mean.sum() + distribution.stddev.sum(), policy)
    value_reads = _touched(values.sum(), policy)
    assert action_reads == actor  # every actor parameter moves the action, nothing else
    assert not value_reads & actor and value_reads


def test_the_warm_up_trains_the_critic_alone_then_the_actor(
    short_configs: Path, tmp_path: Path
) -> None:
    from training.rl.ppo import limit_threads, train
    from training.rl.run_files import load_model

    cfg = _config(
        short_configs,
        timesteps=384,
        critic_warmup_steps=128,
        checkpoint_every_steps=64,
    )
    # built as train builds it: one torch thread (the orthogonal init's QR differs in its
    # last bits between thread counts)
    limit_threads(cfg.torch_threads)
    built = _model(cfg).policy
    actor = {n for n, p in built.named_parameters() if any(p is q for q in actor_parameters(built))}
    start = {n: p.detach().clone() for n, p in built.named_parameters()}
    out = tmp_path / "run"
    states = []

    def keep_checkpoint(*_: Any) -> None:
        model = load_model(out / "checkpoint" / "model.zip", device="cpu")
        states.append((model.num_timesteps, dict(model.policy.named_parameters())))

    # the checkpoints (rollouts of 64 steps) at 128, after the second update, the last of the
    # critic alone, and at 192, after the first of the actor's; read as each is written
    from training.rl import callbacks

    original = callbacks.RunCallbacks._checkpoint

    def checkpoint(self: Any, name: str, score: float | None = None) -> None:
        original(self, name, score)
        if name == "checkpoint":
            keep_checkpoint()

    callbacks.RunCallbacks._checkpoint = checkpoint  # type: ignore[method-assign]
    try:
        train(cfg, 0, out)
    finally:
        callbacks.RunCallbacks._checkpoint = original  # type: ignore[method-assign]
    by_step = dict(states)
    warm, learned = by_step[128], by_step[192]
    for name, value in start.items():
        moved = not torch.equal(warm[name].detach(), value)
        assert moved == (name not in actor), name  # the critic moved, the actor did not
    assert all(not torch.equal(learned[n].detach(), start[n]) for n in actor)


def test_a_warm_up_as_long_as_the_run_is_a_named_config_error() -> None:
    with pytest.raises(ConfigError, match="critic_warmup_steps"):
        TrainConfig.from_mapping({"timesteps": 1000, "critic_warmup_steps": 1000})
    with pytest.raises(ConfigError, match="critic_warmup_steps"):
        TrainConfig.from_mapping({"critic_warmup_steps": -1})
