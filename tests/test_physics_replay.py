"""``PhysicsReplayEnv`` (the bench's physics floor) against the episode it recorded.

Truth here is the simulator's own run: a ``BipedWalkEnv`` episode of the same scenario and
seed, whose state after every tick the replay must give bit for bit (MuJoCo is
deterministic: the same model, state, ``ctrl`` and ``xfrc_applied``, the same steps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from envs.physics_replay import PhysicsReplayEnv
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv

# a push inside the 4-step test walk and tilted tiles under it: pushes and terrain replayed
PUSHED_ON_TILES = Scenario.from_mapping(
    {
        "name": "pushed_on_tiles",
        "families": [
            {"family": "push", "force_n": 40.0, "duration_s": 0.1, "start_window_s": [1.0, 2.0]},
            {"family": "tiles", "max_tilt_deg": 0.5},
        ],
    }
)
PIN = {"options": {"scenario": PUSHED_ON_TILES, "seed": 5}}


def _recorded_states(short_configs: Path) -> list[np.ndarray]:
    env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
    env.reset(**PIN)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    states, done = [], False
    while not done:
        _, _, terminated, truncated, _ = env.step(zero)
        states.append(np.concatenate([env.controller.data.qpos, env.controller.data.qvel]))
        done = terminated or truncated
    return states


def test_replay_gives_the_recorded_motion_bit_for_bit_every_episode(short_configs: Path) -> None:
    recorded = _recorded_states(short_configs)
    replay = PhysicsReplayEnv(config_dir=str(short_configs), mode="hybrid")
    for episode in range(2):  # the second from the restored start state
        obs, info = replay.reset(**PIN)
        assert info == {} and not obs.any()
        if episode == 0:
            assert np.any(replay.pushes != 0.0), "the push acted inside the test walk"
            assert len(replay.commands) == len(recorded)
        for tick, state in enumerate(recorded):
            obs, reward, terminated, truncated, info = replay.step(replay.action_space.sample())
            data = replay.data
            np.testing.assert_array_equal(np.concatenate([data.qpos, data.qvel]), state)
            assert reward == 0.0 and not terminated and not obs.any() and info == {}
            assert truncated == (tick == len(recorded) - 1)
        with pytest.raises(RuntimeError, match="ended"):
            replay.step(replay.action_space.sample())


def test_replay_has_the_biped_envs_spaces(short_configs: Path) -> None:
    biped = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
    replay = PhysicsReplayEnv(config_dir=str(short_configs), mode="hybrid")
    assert replay.observation_space == biped.observation_space
    assert replay.action_space == biped.action_space
    with pytest.raises(RuntimeError, match="reset"):
        replay.step(np.zeros(12, dtype=np.float32))
