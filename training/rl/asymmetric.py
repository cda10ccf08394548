"""An asymmetric actor-critic for SB3's PPO: the critic reads the whole observation, the
actor its first ``actor_size`` entries only (issue 22; Pinto et al. 2017, arXiv 1710.06542).

The env appends the critic's privileged truth groups after the actor's
(``envs/privileged.py``), so one flat ``Box`` (and one ``VecNormalize``) serves both; the
policy's MLP extractor feeds the actor's network the actor's slice of the (normalised)
observation, the value network all of it. SB3 has no built-in split (DLR-RM/
stable-baselines3#1182); this keeps SB3's PPO, its saving and loading (``actor_size`` is a
policy keyword, saved with the model) and its ``predict``. With no privileged groups the
plain ``MlpPolicy`` is used, bit for bit today's runs.
"""

from __future__ import annotations

from typing import Any

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import MlpExtractor


class ActorSliceExtractor(MlpExtractor):
    """SB3's MLP extractor with the actor's network on ``features[..., :actor_size]``."""

    def __init__(
        self,
        feature_dim: int,
        net_arch: dict[str, list[int]],
        activation_fn: type[torch.nn.Module],
        actor_size: int,
        device: torch.device | str = "auto",
    ) -> None:
        if not 0 < actor_size <= feature_dim:
            raise ValueError(f"actor_size must be in 1..{feature_dim}, got {actor_size}")
        super().__init__(feature_dim, net_arch, activation_fn, device)
        actor = MlpExtractor(actor_size, {"pi": list(net_arch.get("pi", [])), "vf": []},
                             activation_fn, device)  # fmt: skip
        self.policy_net = actor.policy_net
        self.actor_size = actor_size

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.policy_net(features[..., : self.actor_size])


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` whose actor reads the first ``actor_size`` observation entries."""

    def __init__(self, *args: Any, actor_size: int, **kwargs: Any) -> None:
        self.actor_size = actor_size
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        arch = self.net_arch if isinstance(self.net_arch, dict) else {
            "pi": list(self.net_arch), "vf": list(self.net_arch)
        }  # fmt: skip
        self.mlp_extractor = ActorSliceExtractor(
            self.features_dim, arch, self.activation_fn, self.actor_size, self.device
        )
