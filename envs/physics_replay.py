"""``PhysicsReplayEnv``: the biped's physics and nothing else, behind the env's interface.

The floor under any env of this robot: what PPO's training loop would run at if the
controller (sensors, estimators, corrector, CoM mapping and IK, servo feed-forward), the
reward and the grading cost nothing. ``biped bench train`` runs it in the same layout as
``BipedWalkEnv`` and reports the biped's rate as a share of it ("near the physics limit")
and the ratio to Walker2d-v5 that the physics alone allows.

At its first reset the env records one ``BipedWalkEnv`` episode (the same configuration;
zero actions, so ``hybrid`` is the paper's corrector with a zero residual, where a
zero-initialised policy starts): the state after the episode's reset, and the servo
commands (``MjData.ctrl``) and the pushes (``MjData.xfrc_applied``) of every tick. Every
episode then replays them from that state on that episode's model (terrain, mass and drive
errors compiled in): a step sets ``ctrl`` and ``xfrc_applied`` and runs the tick's
``control_substeps`` ``mj_step`` in one call, which is the recorded motion, bit for bit
(MuJoCo is deterministic; ``tests/test_physics_replay.py``) at the physics' own cost,
sensors included. A reset restores the recorded state. Observations are zeros of
``BipedWalkEnv``'s observation shape (the learner's work per step is the biped's), the
reward is 0, an episode is truncated where the recorded one ended; actions are ignored.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray

from envs.walk_env import ACTION_SIZE, BipedWalkEnv

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class PhysicsReplayEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The servo commands of one recorded ``BipedWalkEnv`` episode replayed (module doc).

    ``fields`` are ``BipedWalkEnv``'s (``mode``, ``disturbances``, ...).
    """

    def __init__(self, **fields: Any) -> None:
        self._source = BipedWalkEnv(**fields)
        self.observation_space = self._source.observation_space
        self.action_space = self._source.action_space
        self.substeps = 0
        self._model: mujoco.MjModel | None = None
        self._data: mujoco.MjData | None = None
        self._start = np.empty(0)
        self.commands = np.empty((0, 0))  # (ticks, nu): the recorded episode's ctrl
        self.pushes = np.empty((0, 0, 6))  # (ticks, nbody, 6): its xfrc_applied
        self._tick = 0
        self._zeros = np.zeros_like(self._source.observations.low, dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        if self._model is None:
            self._record(seed, options)
        self._restore()
        return self._zeros.copy(), {}

    def step(
        self, action: NDArray[np.float32]
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if self._data is None:
            raise RuntimeError("PhysicsReplayEnv.reset() must be called before step()")
        if self._tick >= len(self.commands):
            raise RuntimeError("the recorded episode has ended: call reset() before step()")
        self._data.ctrl[:] = self.commands[self._tick]
        self._data.xfrc_applied[:] = self.pushes[self._tick]
        mujoco.mj_step(self._model, self._data, nstep=self.substeps)
        self._tick += 1
        return self._zeros.copy(), 0.0, False, self._tick >= len(self.commands), {}

    @property
    def data(self) -> mujoco.MjData:
        """The replaying robot's state (tests)."""
        if self._data is None:
            raise RuntimeError("PhysicsReplayEnv.reset() must be called first")
        return self._data

    def _record(self, seed: int | None, options: dict[str, Any] | None) -> None:
        source = self._source
        source.reset(seed=seed, options=options)
        controller = source.controller
        model, data = controller.model, controller.data
        self.substeps = controller.cfg.control_substeps
        self._start = np.empty(mujoco.mj_stateSize(model, _STATE))
        mujoco.mj_getState(model, data, self._start, _STATE)
        zero = np.zeros(ACTION_SIZE, dtype=np.float32)
        commands, pushes = [], []
        done = False
        while not done:
            _, _, terminated, truncated, _ = source.step(zero)
            commands.append(data.ctrl.copy())
            pushes.append(data.xfrc_applied.copy())
            done = terminated or truncated
        self.commands, self.pushes = np.array(commands), np.array(pushes)
        self._model, self._data = model, mujoco.MjData(model)
        source.close()

    def _restore(self) -> None:
        mujoco.mj_setState(self._model, self._data, self._start, _STATE)
        mujoco.mj_forward(self._model, self._data)
        self._tick = 0
