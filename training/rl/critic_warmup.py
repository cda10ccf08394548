"""The critic's warm-up (issue 22): the actor frozen while the critic learns the base
controller's values.

A hybrid's residual starts at exactly zero, so its first rollouts are the analytic
controller's episodes; its critic starts random. Advantages from a random critic are noise,
and PPO's first updates move the actor by that noise, away from a tuned controller (the
step pilot's plain hybrid over paper-step lost return from its first 100k steps on;
``docs/results/pilot-step/``). Residual RL on a good base trains the critic alone first
(Silver et al. 2018, arXiv 1812.06298, "burn-in"; Johannink et al. 2019, arXiv 1812.03201).
With ``critic_warmup_steps: N`` the updates of the rollouts that end at or before step N
change the critic only: the actor's parameters (its network, LSTM, action net and
exploration ``log_std``) take no gradient, so the optimizer leaves them as they are (Adam
skips a parameter without a gradient; its moments for them start at the first update
after the warm-up). Only the parameters are frozen: ``VecNormalize``'s observation
statistics keep learning, so an actor that is not at zero still sees its inputs shift (a
zero-initialised residual's mean stays exactly 0). Decided from the step count at each
rollout's end, so a resumed run continues it.
"""

from __future__ import annotations

from typing import Any

import torch

# the actor's modules and parameters of SB3's and sb3-contrib's actor-critic policies
ACTOR_PARTS = ("action_net", "log_std", "lstm_actor")


def actor_parameters(policy: Any) -> list[torch.nn.Parameter]:
    """The parameters the action's distribution depends on and the value does not: the
    actor's MLP (``mlp_extractor.policy_net``), :data:`ACTOR_PARTS`. A policy that shares
    a learned features extractor between the two is refused (its parameters are both's)."""
    if not policy.share_features_extractor and any(policy.pi_features_extractor.parameters()):
        raise ValueError("critic warm-up: the actor's features extractor has parameters")
    if any(policy.features_extractor.parameters()):
        raise ValueError("critic warm-up: a learned features extractor is the critic's too")
    found: list[torch.nn.Parameter] = list(policy.mlp_extractor.policy_net.parameters())
    for name in ACTOR_PARTS:
        part = getattr(policy, name, None)
        if isinstance(part, torch.nn.Parameter):
            found.append(part)
        elif isinstance(part, torch.nn.Module):
            found.extend(part.parameters())
    return found


def set_actor_trainable(policy: Any, *, trainable: bool) -> None:
    """Let the actor's parameters take gradients (``trainable``) or not."""
    for parameter in actor_parameters(policy):
        parameter.requires_grad_(trainable)
