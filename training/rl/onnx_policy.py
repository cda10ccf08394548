"""An exported policy (``biped export``) run with onnxruntime alone: numpy in, numpy out.

This module imports numpy, json and onnxruntime only (never torch or stable-baselines3), so
a deployment, or an env loop, can run a trained policy without the training stack:

    policy = OnnxPolicy("hybrid.onnx")
    action = policy(observation)        # (12,) float32 in [-1, 1]

The graph (``training/rl/export.py``) takes a batch of raw observations, shape ``(batch, n)``
float32, normalises them with the run's frozen ``VecNormalize`` statistics (folded in as
constants, in float64 as stable-baselines3 does), runs the actor MLP and clips its mean to
[-1, 1]: the deterministic action ``SavedPolicy`` gives. The file's metadata says which
env it belongs to: the observation groups and their ``[start, stop)`` (``observation_
structure``), the mode, one action unit in metres and radians, the env fields of the run and
the commit of the run's configuration. The file stores the env's ``config_dir`` relative to
its own directory (``training/common/paths.py``); :attr:`OnnxPolicy.env_fields` has it resolved, so
``gym.make("BipedWalk-v0", **policy.env_fields)`` works from any copy of the checkout.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from training.common.paths import loaded_config_dir

INPUT = "observation"
OUTPUT = "action"
ACTION_SIZE = 12
FORMAT = "1"
PREFIX = "biped."
# metadata_props keys (strings; the JSON-valued ones are parsed by read_metadata)
KEYS = (
    "format",
    "observation_structure",  # JSON {group: [start, stop]}
    "observation_size",
    "action_size",
    "mode",  # hybrid | learned
    "residual",  # JSON {"max_translation": m, "max_rotation": rad} per action unit
    "env_fields",  # JSON: the run's BipedWalkEnv fields, mode included
    "normalisation",  # JSON {"obs": bool, "clip_obs": float, "epsilon": float}
    "commit",  # the run card's provenance commit
    "source",  # the model directory exported, relative to the file's directory
)
# written since the action groups (issue 21); a file without it has the foot group alone
OPTIONAL_KEYS = {"action_structure": '{"foot": [0, 12]}'}  # JSON {group: [start, stop]}
JSON_KEYS = frozenset(
    {"observation_structure", "action_structure", "residual", "env_fields", "normalisation"}
)


def read_metadata(props: dict[str, str]) -> dict[str, Any]:
    """The ``biped.*`` metadata of an exported file, JSON values parsed; a file without them
    (not made by ``biped export``) is a ``ValueError`` naming the missing keys."""
    missing = [key for key in KEYS if PREFIX + key not in props]
    if missing:
        raise ValueError(f"not a biped export: metadata lacks {[PREFIX + k for k in missing]}")
    meta: dict[str, Any] = {}
    for key in KEYS:
        text = props[PREFIX + key]
        meta[key] = json.loads(text) if key in JSON_KEYS else text
    for key, default in OPTIONAL_KEYS.items():
        meta[key] = json.loads(props.get(PREFIX + key, default))
    if meta["format"] != FORMAT:
        raise ValueError(f"export format {meta['format']!r}; this runner reads {FORMAT!r}")
    return meta


class OnnxPolicy:
    """A ``biped export`` file as a function ``observation -> action`` (module docstring)."""

    def __init__(self, path: str | Path, *, threads: int = 1) -> None:
        import onnxruntime as ort

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"no ONNX file {self.path}")
        options = ort.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        self.session = ort.InferenceSession(
            str(self.path), options, providers=["CPUExecutionProvider"]
        )
        self.metadata = read_metadata(dict(self.session.get_modelmeta().custom_metadata_map))
        self.mode: str = self.metadata["mode"]
        self.observation_size = int(self.metadata["observation_size"])
        self.observation_structure: dict[str, slice] = {
            group: slice(int(start), int(stop))
            for group, (start, stop) in self.metadata["observation_structure"].items()
        }
        self.residual: dict[str, float] = self.metadata["residual"]
        self.env_fields: dict[str, Any] = loaded_config_dir(
            self.metadata["env_fields"], self.path.parent
        )

    def check_structure(self, structure: dict[str, slice]) -> None:
        """A ``ValueError`` unless an env's ``observation_structure`` is the policy's."""
        if dict(structure) != self.observation_structure:
            raise ValueError(
                f"the env's observation groups {_spans(structure)} are not the policy's "
                f"{_spans(self.observation_structure)}: make the env with policy.env_fields"
            )

    def __call__(self, observation: NDArray[np.floating[Any]]) -> NDArray[np.float32]:
        """The deterministic action: ``(12,)`` for one observation ``(n,)``, ``(batch, 12)``
        for ``(batch, n)``; float32 in [-1, 1]."""
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        if batch.ndim != 2 or batch.shape[1] != self.observation_size:
            raise ValueError(
                f"observation must have shape ({self.observation_size},) or "
                f"(batch, {self.observation_size}), got {obs.shape}"
            )
        (action,) = self.session.run([OUTPUT], {INPUT: np.ascontiguousarray(batch)})
        result = np.asarray(action, dtype=np.float32)
        return result[0] if single else result


def _spans(structure: dict[str, slice]) -> dict[str, list[int]]:
    return {name: [s.start, s.stop] for name, s in structure.items()}
