"""A trained policy as a function ``observation -> action``, and its episodes on a suite.

:class:`SavedPolicy` loads a run's ``model.zip`` and ``vecnormalize.pkl`` (the observation
statistics, frozen) and gives the deterministic action; its ``env_fields`` (what
``gym.make("BipedWalk-v0", **policy.env_fields)`` takes) have the card's ``config_dir``
resolved against the card's directory (``training/common/paths.py``), so a model loads from any
copy of the repository. :func:`policy_episode` runs one
pinned (scenario, seed) episode of it in :class:`envs.walk_env.BipedWalkEnv` and returns the
same record ``biped evaluate`` writes for the analytic modes (``run_episode``'s figures), so
policies and analytic modes are compared on the same footing.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from envs.scenarios import Scenario

ObservationNormaliser = Callable[[NDArray[np.float32]], NDArray[np.float32]]


def model_directory(directory: Path) -> Path:
    """The model directory ``--model`` means: a run directory's ``best/`` if it has one, else
    its ``final/``, else ``directory`` itself when it holds a ``model.zip``."""
    for candidate in (directory / "best", directory / "final", directory):
        if (candidate / "model.zip").is_file():
            return candidate.resolve()
    raise FileNotFoundError(f"--model: no model.zip in {directory} (nor best/, final/)")


@dataclass(frozen=True)
class Normalisation:
    """``VecNormalize``'s observation map: ``clip((obs - mean) / sqrt(var + epsilon), ±clip)``."""

    mean: NDArray[np.float64]
    var: NDArray[np.float64]
    epsilon: float
    clip: float


class SavedPolicy:
    """A saved run directory (``final/``, ``best/``, ``checkpoint/`` or a model dir)."""

    def __init__(self, directory: str | Path) -> None:
        import torch
        from stable_baselines3 import PPO

        from training.rl.run_files import moved_classes

        # one torch thread: the env ticks in this process between two calls, and a small
        # MLP on one observation gains nothing from more; on a busy 2-core machine two
        # threads made a call ~13x slower (5.4 ms against 0.4 ms of CPU, measured)
        torch.set_num_threads(1)
        self.directory = Path(directory)
        model_file = self.directory / "model.zip"
        if not model_file.is_file():
            raise FileNotFoundError(f"no model.zip in {self.directory}")
        self.model = PPO.load(model_file, device="cpu", custom_objects=moved_classes(model_file))
        self.card = _run_card(self.directory)
        if not self.card:
            raise FileNotFoundError(
                f"no run_card.json in {self.directory} or its parent: the policy's mode and "
                "observation groups are unknown"
            )
        self.mode: str = self.card["config"]["mode"]
        self.env_fields: dict[str, Any] = _env_fields(self.card)
        # the robot it was trained on (cards written before it was recorded have none)
        self.robot: dict[str, Any] | None = self.card.get("robot")
        self.timesteps: int | None = checkpoint_steps(self.directory)
        stats = self.directory / "vecnormalize.pkl"
        self._normaliser = None
        if stats.is_file():
            with stats.open("rb") as handle:
                self._normaliser = pickle.load(handle)
            self._normaliser.training = False

    def robot_differences(self, config_dir: str | Path) -> list[str]:
        """What the robot of ``config_dir`` configures otherwise than the one the policy was
        trained on (``training/rl/run_card.py``); empty when it is the same or not recorded."""
        return _differences(self.robot, config_dir)

    @property
    def normalisation(self) -> Normalisation | None:
        """The frozen observation statistics, or ``None`` when observations are not
        normalised (``biped export`` folds them into its graph)."""
        if self._normaliser is None or not self._normaliser.norm_obs:
            return None
        stats = self._normaliser.obs_rms
        return Normalisation(
            mean=np.asarray(stats.mean, dtype=np.float64),
            var=np.asarray(stats.var, dtype=np.float64),
            epsilon=float(self._normaliser.epsilon),
            clip=float(self._normaliser.clip_obs),
        )

    def normalise(self, observation: NDArray[np.float32]) -> NDArray[np.float32]:
        if self._normaliser is None or not self._normaliser.norm_obs:
            return observation
        return np.asarray(self._normaliser.normalize_obs(observation), dtype=np.float32)

    def __call__(self, observation: NDArray[np.float32]) -> NDArray[np.float32]:
        """The deterministic action (12,) for one observation."""
        action, _ = self.model.predict(self.normalise(observation), deterministic=True)
        return np.asarray(action, dtype=np.float32)


def checkpoint_steps(directory: str | Path) -> int | None:
    """The step count a saved model was trained to (its ``state.json``), or ``None``."""
    state = Path(directory) / "state.json"
    if not state.is_file():
        return None
    timesteps = json.loads(state.read_text()).get("timesteps")
    return None if timesteps is None else int(timesteps)


def _env_fields(card: dict[str, Any]) -> dict[str, Any]:
    """What the policy was trained on: the resolved env (observation groups, action groups
    and units, the step channel's bounds, the hybrid's base) where the card has it, else the
    training config's env overrides."""
    resolved = card.get("env_resolved") or {}
    kept = ("observation", "residual", "action", "step", "hybrid_base")
    return {
        **card["config"].get("env", {}),
        **{k: resolved[k] for k in kept if resolved.get(k) is not None},
    }


def trained_env_fields(directory: str | Path) -> dict[str, Any]:
    """:attr:`SavedPolicy.env_fields` from the model directory's run card alone (no torch)."""
    card = _run_card(Path(directory))
    if not card:
        raise FileNotFoundError(f"no run_card.json in {directory} or its parent")
    return _env_fields(card)


def trained_robot_differences(directory: str | Path, config_dir: str | Path) -> list[str]:
    """:meth:`SavedPolicy.robot_differences` from the model directory's run card alone,
    without loading the policy (``biped evaluate --model`` checks before its workers load)."""
    return _differences(_run_card(Path(directory)).get("robot"), config_dir)


def _differences(trained: dict[str, Any] | None, config_dir: str | Path) -> list[str]:
    from training.rl.run_card import robot_config, robot_differences

    if trained is None:
        return []
    return robot_differences(trained, robot_config(Path(config_dir)))


def _run_card(directory: Path) -> dict[str, Any]:
    """The run card of a model directory (or of the run it is the ``best/`` of), its paths
    resolved (``training/common/paths.py``)."""
    from training.rl.run_card import read_run_card

    for candidate in (directory / "run_card.json", directory.parent / "run_card.json"):
        if candidate.is_file():
            return read_run_card(candidate)
    return {}


def policy_episode(
    env: Any,
    act: Callable[[NDArray[np.float32]], NDArray[np.float32]],
    scenario: Scenario,
    seed: int,
) -> dict[str, Any]:
    """One pinned episode of ``act`` in ``env``; its graded record (``run_episode``'s)."""
    obs, _ = env.reset(options={"scenario": scenario, "seed": int(seed)})
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            record: dict[str, Any] = info["episode_figures"]
            return record
