"""Training only: a pushed episode ends a few seconds after its last push (issue 22, item 3).

With γ = 0.99 a tick's value looks about a second ahead, and a fall comes 1-3 s after the
push that decides it; the rest of a 17 s walk adds nothing to that decision. Truncating the
episode ``after_s`` after its last push ends (``truncated``: PPO bootstraps the value
there) spends the budget on the moments that decide, not on walking on after them. Only
the training envs are wrapped (``TrainConfig.truncate_after_push_s``); validation and
evaluation walk whole episodes. Episodes without a push run to the plan's end.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym

from envs.walk_env import BipedWalkEnv


class PushHorizon(gym.Wrapper):
    """Truncate ``after_s`` seconds (plan time) after the episode's last push ends."""

    def __init__(self, env: gym.Env, after_s: float) -> None:
        if not (math.isfinite(after_s) and after_s > 0.0):
            raise ValueError(f"truncate_after_push_s must be finite and > 0, got {after_s!r}")
        super().__init__(env)
        self.after_s = after_s
        self._end_s = math.inf

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        observation, info = self.env.reset(**kwargs)
        events = self._biped.controller.disturbance.push_events()
        last = max((e.start_s + e.duration_s for e in events), default=None)
        self._end_s = math.inf if last is None else last + self.after_s
        return observation, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        observation, reward, terminated, truncated, info = self.env.step(action)
        if not (terminated or truncated):
            if self._biped.controller.plan_stage().t >= self._end_s:
                truncated = True
                info = {**info, "push_horizon": True}
        return observation, float(reward), terminated, truncated, info

    @property
    def _biped(self) -> BipedWalkEnv:
        biped = self.env.unwrapped
        if not isinstance(biped, BipedWalkEnv):
            raise TypeError(f"PushHorizon wraps the biped's env, not {type(biped).__name__}")
        return biped
