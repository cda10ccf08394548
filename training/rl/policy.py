"""A trained policy as a function ``observation -> action``, and its episodes on a suite.

:class:`SavedPolicy` loads a run's ``model.zip`` and ``vecnormalize.pkl`` (the observation
statistics, frozen) and gives the deterministic action (:class:`PolicyActor`: a recurrent
policy's memory carried from tick to tick, cleared at an episode's start); its ``env_fields`` (what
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
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from envs.scenarios import Scenario

ObservationNormaliser = Callable[[NDArray[np.float32]], NDArray[np.float32]]


@runtime_checkable
class EpisodeActor(Protocol):
    """An ``observation -> action`` with a memory that :func:`policy_episode` clears at
    each episode's start (a recurrent policy's LSTM states)."""

    def reset(self) -> None: ...

    def __call__(self, observation: NDArray[np.float32]) -> NDArray[np.float32]: ...


class PolicyActor:
    """A PPO or ``RecurrentPPO`` model's deterministic action, one tick after another.

    A plain model's action is ``model.predict``'s. A recurrent model's carries its LSTM
    states from one call to the next (the actor's and the critic's, sb3-contrib's
    ``forward``, clipped to the action space as ``predict`` clips) until :meth:`reset`,
    which an episode's start must call. :meth:`value` is the critic's value of the
    observation the next call acts on, from the critic's own memory.
    """

    def __init__(self, model: Any, normalise: ObservationNormaliser) -> None:
        self.model = model
        self.normalise = normalise
        # a plain model is used through its predict alone
        self.recurrent = hasattr(getattr(model, "policy", None), "lstm_actor")
        if self.recurrent and getattr(model.policy, "squash_output", False):
            raise ValueError("a recurrent policy with squashed actions is not supported")
        self.reset()

    def reset(self) -> None:
        self._states: Any = None  # RNNStates of the last call, None at an episode's start

    def __call__(self, observation: NDArray[np.float32]) -> NDArray[np.float32]:
        normalised = self.normalise(observation)
        if not self.recurrent:
            action, _ = self.model.predict(normalised, deterministic=True)
            return np.asarray(action, dtype=np.float32)
        actions, _, self._states = self._recurrent_pass(normalised)
        space = self.model.action_space
        return np.clip(actions[0], space.low, space.high).astype(np.float32)

    def value(self, observation: NDArray[np.float32]) -> float:
        """The critic's value of ``observation`` (normalised as the actor's), its memory
        left as it was: the next call acts on the same observation."""
        import torch

        normalised = self.normalise(observation)
        if self.recurrent:
            return float(self._recurrent_pass(normalised)[1])
        with torch.no_grad():
            tensor = torch.as_tensor(normalised[None])
            return float(self.model.policy.predict_values(tensor)[0, 0])

    def _recurrent_pass(self, normalised: NDArray[np.float32]) -> tuple[Any, float, Any]:
        """sb3-contrib's ``forward`` on one observation from the carried states: the
        deterministic action (unclipped, numpy), the value and the states after it."""
        import torch
        from sb3_contrib.common.recurrent.type_aliases import RNNStates

        policy = self.model.policy
        policy.set_training_mode(False)
        states = self._states
        if states is None:
            zeros = torch.zeros(policy.lstm_hidden_state_shape, device=policy.device)
            states = RNNStates((zeros, zeros), (zeros, zeros))
        with torch.no_grad():
            tensor, _ = policy.obs_to_tensor(normalised)
            episode_start = torch.tensor([float(self._states is None)], device=policy.device)
            actions, values, _, states = policy(tensor, states, episode_start, deterministic=True)
        return actions.cpu().numpy(), float(values[0, 0]), states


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

        from training.rl.run_files import load_model

        # one torch thread: the env ticks in this process between two calls, and a small
        # MLP on one observation gains nothing from more; on a busy 2-core machine two
        # threads made a call ~13x slower (5.4 ms against 0.4 ms of CPU, measured)
        torch.set_num_threads(1)
        self.directory = Path(directory)
        model_file = self.directory / "model.zip"
        if not model_file.is_file():
            raise FileNotFoundError(f"no model.zip in {self.directory}")
        self.model = load_model(model_file, device="cpu")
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
        self.actor = PolicyActor(self.model, self.normalise)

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

    @property
    def recurrent(self) -> bool:
        """Whether the policy has a memory (an LSTM, ``training/rl/recurrent.py``)."""
        return self.actor.recurrent

    def reset(self) -> None:
        """Clear a recurrent policy's memory: call it at each episode's start."""
        self.actor.reset()

    def __call__(self, observation: NDArray[np.float32]) -> NDArray[np.float32]:
        """The deterministic action (12,) for one observation (:class:`PolicyActor`)."""
        return self.actor(observation)

    def value(self, observation: NDArray[np.float32]) -> float:
        """The critic's value of ``observation``, before the call that acts on it."""
        return self.actor.value(observation)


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
    """One pinned episode of ``act`` in ``env``; its graded record (``run_episode``'s). An
    :class:`EpisodeActor`'s memory is cleared first."""
    if isinstance(act, EpisodeActor):
        act.reset()
    obs, _ = env.reset(options={"scenario": scenario, "seed": int(seed)})
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        if terminated or truncated:
            record: dict[str, Any] = info["episode_figures"]
            return record
