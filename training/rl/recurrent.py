"""The actor's recurrent memory (issue 22, item 2): sb3-contrib's ``RecurrentPPO`` with one
LSTM for the actor and one for the critic, and, when the env appends the critic's privileged
truth (``envs/privileged.py``), an actor LSTM that reads the actor's slice only.

With no privileged groups a recurrent run uses sb3-contrib's own ``MlpLstmPolicy``
(``shared_lstm=False``, ``enable_critic_lstm=True``). With them it uses
:class:`RecurrentAsymmetricPolicy`: the same policy whose actor LSTM takes
``observation[..., :actor_size]``, as :mod:`training.rl.asymmetric` does for the MLP. The
critic's LSTM and value net read the whole observation; the action never depends on the
truth (``tests/test_recurrent_policy.py``). ``actor_size`` is a policy keyword, saved with
the model; ``RecurrentPPO.load`` rebuilds the split.

sb3-contrib's ``_process_sequence`` reshapes the features by ``lstm.input_size``, so the
actor's LSTM is wrapped in :class:`ActorSliceLSTM`, whose ``input_size`` is the whole
observation's and whose forward pass slices before the LSTM (its ``hidden_size`` and
``num_layers`` are the LSTM's: RecurrentPPO sizes its rollout buffer's states by them).
"""

from __future__ import annotations

from typing import Any

import torch
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy


class ActorSliceLSTM(torch.nn.Module):
    """``torch.nn.LSTM`` on ``x[..., :actor_size]`` of an ``input_size``-wide input."""

    def __init__(
        self, input_size: int, actor_size: int, hidden_size: int, num_layers: int, **kwargs: Any
    ) -> None:
        if not 0 < actor_size <= input_size:
            raise ValueError(f"actor_size must be in 1..{input_size}, got {actor_size}")
        super().__init__()
        self.input_size = input_size
        self.actor_size = actor_size
        self.hidden_size, self.num_layers = hidden_size, num_layers  # RecurrentPPO reads them
        self.lstm = torch.nn.LSTM(actor_size, hidden_size, num_layers=num_layers, **kwargs)

    def forward(
        self, x: torch.Tensor, state: tuple[torch.Tensor, torch.Tensor]
    ) -> tuple[torch.Tensor, tuple[torch.Tensor, torch.Tensor]]:
        output, new_state = self.lstm(x[..., : self.actor_size], state)
        return output, new_state


class RecurrentAsymmetricPolicy(RecurrentActorCriticPolicy):
    """``RecurrentActorCriticPolicy`` whose actor LSTM reads the first ``actor_size``
    observation entries; the critic's LSTM reads them all."""

    def __init__(self, *args: Any, actor_size: int, **kwargs: Any) -> None:
        kwargs.update(shared_lstm=False, enable_critic_lstm=True)
        super().__init__(*args, **kwargs)
        self.actor_size = actor_size
        plain = self.lstm_actor
        self.lstm_actor = ActorSliceLSTM(  # type: ignore[assignment]
            plain.input_size, actor_size, plain.hidden_size, plain.num_layers, **self.lstm_kwargs
        )
        # the parent built its optimizer over the plain LSTM's parameters
        learning_rate = self.optimizer.param_groups[0]["lr"]
        self.optimizer = self.optimizer_class(  # type: ignore[call-arg]
            self.parameters(), lr=learning_rate, **self.optimizer_kwargs
        )

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "actor_size": self.actor_size}
