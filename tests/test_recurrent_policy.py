"""The actor's recurrent memory (issue 22, item 2; ``policy.recurrent``): sb3-contrib's
RecurrentPPO with the project's guarantees. A fresh recurrent hybrid is the paper's
corrector bit for bit; its action depends on what it saw before and forgets it at an
episode's start (:class:`training.rl.policy.PolicyActor` agrees with sb3-contrib's own
``predict`` carried by hand); with privileged groups its actor never reads the truth; a run
trains, validates, resumes from its checkpoint and evaluates as a saved policy; the export
refuses it by name."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from envs.privileged import PRIVILEGED_GROUPS
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.rl.policy import PolicyActor, policy_episode
from training.rl.train_config import TrainConfig

ALL = list(PRIVILEGED_GROUPS)
LANDING = Scenario.from_mapping(
    {"name": "landing_test", "families": [{"family": "landing_errors", "position_m": 0.004}]}
)
RECURRENT = {"hidden_size": 16}


def _config(short_configs: Path, privileged: list[str], **fields: Any) -> TrainConfig:
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None,
                    "observation": {"privileged": privileged}},
            "n_envs": 1,
            "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 1},
            "policy": {"recurrent": RECURRENT},
            "validation": None,
            **fields,
        }
    )  # fmt: skip


def _model(cfg: TrainConfig) -> tuple[Any, Any]:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ppo import build_model

    venv = DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())])
    return build_model(cfg, venv, 0, None), venv


def _moving(model: Any) -> Any:
    """The model with a residual that moves (the zeroed action net drawn afresh)."""
    import torch

    with torch.no_grad():
        model.policy.action_net.weight.normal_(0.0, 0.5, generator=torch.Generator().manual_seed(1))
    return model


def _observations(short_configs: Path, ticks: int, seed: int = 2, **fields: Any) -> np.ndarray:
    env = BipedWalkEnv(config_dir=str(short_configs), disturbances=None, **fields)
    first, _ = env.reset(options={"scenario": LANDING, "seed": seed})
    zero = np.zeros(12, np.float32)
    return np.array([first, *(env.step(zero)[0] for _ in range(ticks - 1))])


def _identity(observation: np.ndarray) -> np.ndarray:
    return observation


def test_a_fresh_recurrent_hybrid_is_the_paper_corrector(short_configs: Path) -> None:
    from sb3_contrib import RecurrentPPO

    cfg = _config(short_configs, [])
    model, _ = _model(cfg)
    assert isinstance(model, RecurrentPPO)
    actor = PolicyActor(model, _identity)
    assert actor.recurrent
    hybrid = BipedWalkEnv(**cfg.env_fields())
    paper = BipedWalkEnv(**(cfg.env_fields() | {"mode": "paper"}))

    def act(observation: np.ndarray) -> np.ndarray:
        action = actor(observation)
        assert not np.any(action)
        return action

    learned = policy_episode(hybrid, act, LANDING, seed=2)
    analytic = policy_episode(paper, lambda obs: np.zeros(12, np.float32), LANDING, seed=2)
    assert {**learned, "mode": ""} == {**analytic, "mode": ""}


def test_the_recurrent_actor_remembers_and_forgets_at_an_episodes_start(
    short_configs: Path,
) -> None:
    model = _moving(_model(_config(short_configs, []))[0])
    observations = _observations(short_configs, 40)
    # sb3-contrib's own predict, its state carried by hand: the independent reference
    state, expected = None, []
    for k, observation in enumerate(observations):
        action, state = model.predict(
            observation, state=state, episode_start=np.array([k == 0]), deterministic=True
        )
        expected.append(action)
    actor = PolicyActor(model, _identity)
    got = [actor(observation) for observation in observations]
    np.testing.assert_allclose(np.array(got), np.array(expected), rtol=0, atol=1e-6)
    # the same last observation after another past: another action
    other = PolicyActor(model, _identity)
    for observation in observations[::-1][:-1]:
        other(observation)
    assert np.abs(other(observations[-1]) - got[-1]).max() > 1e-4
    # reset forgets: the first action of an episode is a fresh actor's
    other.reset()
    np.testing.assert_array_equal(
        other(observations[0]), PolicyActor(model, _identity)(observations[0])
    )
    # the critic's value leaves the memory as it was
    probe = PolicyActor(model, _identity)
    for observation in observations[:10]:
        probe.value(observation)
        probe(observation)
    np.testing.assert_allclose(probe(observations[10]), got[10], rtol=0, atol=1e-6)


def test_the_recurrent_actor_never_reads_the_critics_truth(
    short_configs: Path, tmp_path: Path
) -> None:
    import torch
    from sb3_contrib.common.recurrent.type_aliases import RNNStates

    from training.rl.recurrent import RecurrentAsymmetricPolicy
    from training.rl.run_files import load_model

    model = _moving(_model(_config(short_configs, ALL))[0])
    policy = model.policy
    assert isinstance(policy, RecurrentAsymmetricPolicy) and policy.actor_size == 20
    observations = _observations(short_configs, 30, observation={"privileged": ALL})
    assert observations.shape[1] > 20 and np.any(observations[:, 20:])
    scrambled = observations.copy()
    scrambled[:, 20:] = np.random.default_rng(0).uniform(-5, 5, scrambled[:, 20:].shape)
    runs = []
    for sequence in (observations, scrambled):
        actor = PolicyActor(model, _identity)
        values = [actor.value(o) for o in sequence[:1]]
        runs.append(([actor(o) for o in sequence], values))
    np.testing.assert_array_equal(np.array(runs[0][0]), np.array(runs[1][0]))
    assert np.abs(np.array(runs[0][0])).max() > 0.0
    assert runs[0][1] != runs[1][1]  # the critic reads the truth
    # no gradient from the truth to the action's mean over a sequence; some to the value
    tensor = torch.as_tensor(observations, dtype=torch.float32).requires_grad_(True)
    zeros = torch.zeros(1, 1, 16)
    states = RNNStates((zeros, zeros), (zeros, zeros))
    starts = torch.zeros(len(observations))
    starts[0] = 1.0
    distribution, _ = policy.get_distribution(tensor, states.pi, starts)
    distribution.distribution.mean.sum().backward()
    assert torch.all(tensor.grad[:, 20:] == 0.0) and torch.any(tensor.grad[:, :20] != 0.0)
    tensor.grad = None
    policy.predict_values(tensor, states.vf, starts).sum().backward()
    assert torch.any(tensor.grad[:, 20:] != 0.0)
    # the optimizer holds the sliced LSTM (built after the parent's optimizer), and it learns
    assert {id(p) for group in policy.optimizer.param_groups for p in group["params"]} == {
        id(p) for p in policy.parameters()
    }
    before = [p.detach().clone() for p in policy.lstm_actor.parameters()]
    model.learn(32)
    learned = policy.lstm_actor.parameters()
    assert all(not torch.equal(a, b) for a, b in zip(before, learned, strict=True))
    trained = PolicyActor(model, _identity)
    runs = [([trained(o) for o in observations], [])]
    # saved and loaded, the split holds
    model.save(tmp_path / "model.zip")
    loaded = load_model(tmp_path / "model.zip", device="cpu")
    assert isinstance(loaded.policy, RecurrentAsymmetricPolicy)
    assert loaded.policy.actor_size == 20
    again = PolicyActor(loaded, _identity)
    np.testing.assert_array_equal(np.array([again(o) for o in scrambled]), np.array(runs[0][0]))


def test_a_recurrent_run_validates_resumes_and_is_a_saved_policy(
    short_configs: Path, tmp_path: Path
) -> None:
    """Trained with validation and checkpoints, resumed from its checkpoint to a larger
    total, loaded as ``biped evaluate --model`` loads it, and refused by the export."""
    from sb3_contrib import RecurrentPPO

    from training.rl.export import export_onnx
    from training.rl.policy import SavedPolicy
    from training.rl.ppo import train
    from training.rl.run_files import CHECKPOINT, FINAL, read_validation

    fields = {
        "timesteps": 64,
        "checkpoint_every_steps": 32,
        "validation": {"only": ["val_flat"], "episodes": 1, "every_steps": 64},
    }
    out = tmp_path / "run"
    train(_config(short_configs, ["push"], **fields), 0, out)
    assert [row["timesteps"] for row in read_validation(out)] == [64.0]
    longer = _config(short_configs, ["push"], **{**fields, "timesteps": 128})
    result = train(longer, 0, out, resume=True)
    assert result.timesteps == 128
    assert [row["timesteps"] for row in read_validation(out)] == [64.0, 128.0]
    policy = SavedPolicy(out / FINAL)
    assert isinstance(policy.model, RecurrentPPO) and policy.recurrent
    assert SavedPolicy(out / CHECKPOINT).timesteps == 128
    env = BipedWalkEnv(**{**policy.env_fields, "mode": policy.mode, "disturbances": None})
    first = policy_episode(env, policy, LANDING, seed=2)
    again = policy_episode(env, policy, LANDING, seed=2)  # the memory cleared between them
    first.pop("wall_time", None)
    again.pop("wall_time", None)
    assert first == again
    with pytest.raises(ValueError, match="recurrent"):
        export_onnx(out, tmp_path / "policy.onnx")


@pytest.mark.parametrize("field", ["hidden_size", "layers"])
def test_a_bad_recurrent_setting_is_a_named_config_error(field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        TrainConfig.from_mapping({"policy": {"recurrent": {field: 0}}})
    with pytest.raises(ConfigError, match="recurrent"):
        TrainConfig.from_mapping({"policy": {"recurrent": {"size": 8}}})
