"""The ONNX export's graph module (training/rl/export.py, steps 1-3) against stable-baselines3's
own deterministic action on observations normalised by hand: the fold of VecNormalize's
frozen map, the observation clip, the actor and the action clip, on a small policy built
here (no env, no ONNX: the fast tier's check of what the slow export tests check end to
end)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from training.rl.export import _actor_module
from training.rl.policy import Normalisation

SIZE = 5


class _Spaces(gym.Env[np.ndarray, np.ndarray]):
    observation_space = spaces.Box(-np.inf, np.inf, (SIZE,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (12,), np.float32)


@pytest.fixture(scope="module")
def policy() -> object:
    """An MlpPolicy with weights large enough that some actions pass ±1 (the clip acts)."""
    import torch
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", _Spaces(), seed=0, device="cpu")
    with torch.no_grad():
        model.policy.action_net.weight.mul_(20.0)
        model.policy.action_net.bias[:3] = torch.tensor([3.0, -3.0, 0.0])
    return model


def _observations() -> np.ndarray:
    return np.random.default_rng(0).uniform(-20.0, 20.0, (64, SIZE)).astype(np.float32)


def _torch_actions(actor: object, observations: np.ndarray) -> np.ndarray:
    import torch

    with torch.no_grad():
        return actor(torch.as_tensor(observations)).numpy()  # type: ignore[operator]


def test_the_fold_is_vecnormalizes_map_then_the_actor_then_the_action_clip(policy: object) -> None:
    normalisation = Normalisation(
        mean=np.linspace(-2.0, 2.0, SIZE), var=np.linspace(0.5, 9.0, SIZE), epsilon=1e-8, clip=2.5
    )
    observations = _observations()
    # VecNormalize.normalize_obs, written out: float64, then the policy's float32
    by_hand = np.clip(
        (observations - normalisation.mean) / np.sqrt(normalisation.var + 1e-8), -2.5, 2.5
    ).astype(np.float32)
    expected, _ = policy.predict(by_hand, deterministic=True)  # type: ignore[attr-defined]
    got = _torch_actions(_actor_module(policy.policy, normalisation, SIZE), observations)  # type: ignore[attr-defined]
    np.testing.assert_allclose(got, expected, atol=1e-6)
    assert got.max() == 1.0 and got.min() == -1.0  # both ends of the action clip reached
    assert np.any(np.abs(by_hand) == 2.5)  # and the observation clip


def test_without_normalisation_the_raw_observation_reaches_the_actor(policy: object) -> None:
    observations = _observations() / 10.0
    expected, _ = policy.predict(observations, deterministic=True)  # type: ignore[attr-defined]
    got = _torch_actions(_actor_module(policy.policy, None, SIZE), observations)  # type: ignore[attr-defined]
    np.testing.assert_allclose(got, expected, atol=1e-6)


def test_a_variance_of_zero_divides_by_the_square_root_of_epsilon(policy: object) -> None:
    """VecNormalize's sqrt(var + eps), not sqrt(var) + eps: a constant observation is
    scaled by 1 / sqrt(eps), and clipped."""
    eps = 1e-4
    normalisation = Normalisation(mean=np.zeros(SIZE), var=np.zeros(SIZE), epsilon=eps, clip=50.0)
    observation = np.full((1, SIZE), 0.02, np.float32)
    by_hand = np.clip(observation / math.sqrt(eps), -50.0, 50.0).astype(np.float32)
    assert by_hand[0, 0] == pytest.approx(2.0)
    expected, _ = policy.predict(by_hand, deterministic=True)  # type: ignore[attr-defined]
    got = _torch_actions(_actor_module(policy.policy, normalisation, SIZE), observation)  # type: ignore[attr-defined]
    np.testing.assert_allclose(got, expected, atol=1e-6)


def test_only_the_flat_box_mlp_policy_without_squashing_is_exported(policy: object) -> None:
    from stable_baselines3.common.torch_layers import FlattenExtractor

    flat = FlattenExtractor(_Spaces.observation_space)
    squashed = SimpleNamespace(squash_output=True, pi_features_extractor=flat)
    with pytest.raises(
        ValueError, match=r"^--model: a policy with squashed actions \(gSDE\) is not supported$"
    ):
        _actor_module(squashed, None, SIZE)
    other = SimpleNamespace(pi_features_extractor=object())  # no squash_output at all
    with pytest.raises(ValueError, match=r"^--model: only the flat-Box MlpPolicy is supported$"):
        _actor_module(other, None, SIZE)
