"""``biped export --model DIR --onnx FILE``: a trained policy's deterministic action as ONNX.

The graph is what ``SavedPolicy`` (``biped evaluate --model``) computes, one op for each
step stable-baselines3 takes between a raw observation and the env:

1. ``VecNormalize``'s frozen observation map, folded in as constants and computed in
   float64 as numpy does, ``clip((obs - mean) / sqrt(var + eps), -clip_obs, clip_obs)``,
   then cast to float32 (the policy's dtype);
2. the actor: ``policy.mlp_extractor.policy_net`` then ``policy.action_net`` (the mean of
   the Gaussian, which is the deterministic action);
3. the clip to the action space, [-1, 1], which SB3 applies to a Box action before the env.

Input ``observation`` (batch, n) float32, output ``action`` (batch, 12) float32. A policy
trained with an asymmetric critic (``training/rl/asymmetric.py``) is exported as its actor alone:
n is the actor's part of the observation, the critic's truth groups are not inputs, and the
env fields recorded have no privileged groups. The file's
``metadata_props`` (``training/rl/onnx_policy.py`` reads them) record the observation groups
and their ``[start, stop)``, the mode, one action unit (metres, radians), the run's env
fields, the normalisation constants' settings, the run card's commit and the model directory
exported (``source``); ``source`` and the env's ``config_dir`` relative to the ONNX file's
directory (``training/common/paths.py``), so a file exported into a checkout runs from any copy
of it. After writing,
the export is checked against the torch policy on observations drawn from the env's
observation box; the largest difference is reported.
"""

from __future__ import annotations

import json
import logging
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from training.common.paths import stored_config_dir, stored_path
from training.rl.onnx_policy import FORMAT, INPUT, OUTPUT, PREFIX, OnnxPolicy
from training.rl.policy import Normalisation, SavedPolicy, model_directory

OPSET = 18
CHECK_OBSERVATIONS = 256


@dataclass(frozen=True)
class ExportResult:
    """What was written, and how close it is to the torch policy."""

    path: Path
    source: Path
    metadata: dict[str, str]
    max_abs_difference: float
    checked: int


def _actor_module(policy: Any, normalisation: Normalisation | None, size: int) -> Any:
    """The torch module of the exported graph (module docstring, steps 1-3)."""
    import torch
    from stable_baselines3.common.torch_layers import FlattenExtractor

    if getattr(policy, "squash_output", False):
        raise ValueError("--model: a policy with squashed actions (gSDE) is not supported")
    if hasattr(policy, "lstm_actor"):
        raise ValueError(
            "--model: a recurrent policy (policy.recurrent) is not exported: the graph would "
            "need its LSTM states as inputs and outputs; evaluate it with biped evaluate --model"
        )
    if not isinstance(policy.pi_features_extractor, FlattenExtractor):
        raise ValueError("--model: only the flat-Box MlpPolicy is supported")
    if normalisation is None:
        mean, std, clip = np.zeros(size), np.ones(size), np.inf
    else:  # the actor's entries of the statistics (the critic's truth after them is not read)
        mean = normalisation.mean[:size]
        std = np.sqrt(normalisation.var[:size] + normalisation.epsilon)  # as VecNormalize
        clip = normalisation.clip

    class DeterministicActor(torch.nn.Module):
        mean: torch.Tensor
        std: torch.Tensor

        def __init__(self) -> None:
            super().__init__()
            self.policy_net = policy.mlp_extractor.policy_net
            self.action_net = policy.action_net
            self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float64))
            self.register_buffer("std", torch.as_tensor(std, dtype=torch.float64))
            self.clip = float(clip)

        def forward(self, observation: torch.Tensor) -> torch.Tensor:
            normalised = (observation.to(torch.float64) - self.mean) / self.std
            if np.isfinite(self.clip):
                normalised = torch.clamp(normalised, -self.clip, self.clip)
            latent = self.policy_net(normalised.to(torch.float32))
            return torch.clamp(self.action_net(latent), -1.0, 1.0)

    return DeterministicActor().eval()


def _metadata(
    saved: SavedPolicy,
    structure: dict[str, slice],
    actions: dict[str, slice],
    residual: Any,
    size: int,
    base: Path,
) -> dict[str, str]:
    """The ``biped.*`` metadata of an export into the directory ``base``."""
    normalisation = saved.normalisation
    fields = {
        "format": FORMAT,
        "observation_structure": json.dumps({k: [s.start, s.stop] for k, s in structure.items()}),
        "observation_size": str(size),
        "action_size": str(max(s.stop for s in actions.values())),
        "action_structure": json.dumps({k: [s.start, s.stop] for k, s in actions.items()}),
        "mode": saved.mode,
        "residual": json.dumps(
            {"max_translation": residual.max_translation, "max_rotation": residual.max_rotation}
        ),
        "env_fields": json.dumps(stored_config_dir(_actor_env_fields(saved), base)),
        "normalisation": json.dumps(
            {"obs": False}
            if normalisation is None
            else {"obs": True, "clip_obs": normalisation.clip, "epsilon": normalisation.epsilon}
        ),
        "commit": str(saved.card.get("provenance", {}).get("commit", "unknown")),
        "source": stored_path(saved.directory, base),
    }
    return {PREFIX + key: value for key, value in fields.items()}


def _actor_env_fields(saved: SavedPolicy) -> dict[str, Any]:
    """The run's env fields for the actor alone: no privileged groups (their truth is the
    critic's, and the exported actor takes the actor's observation only)."""
    fields = {**saved.env_fields, "mode": saved.mode}
    observation = dict(fields.get("observation") or {})
    if observation.pop("privileged", None):
        fields["observation"] = observation
    return fields


def export_onnx(model: str | Path, onnx_file: str | Path, *, check_seed: int = 0) -> ExportResult:
    """Write ``onnx_file`` from a run or model directory (module docstring); the file is
    written beside its path and renamed, so a half-written export is never left behind."""
    import onnx
    import torch
    from gymnasium import spaces

    from envs.walk_env import BipedWalkEnv

    source = model_directory(Path(model))
    saved = SavedPolicy(source)
    if saved.mode not in ("hybrid", "learned"):
        raise ValueError(f"--model: mode {saved.mode!r} has no policy to export")
    env = BipedWalkEnv(**{**saved.env_fields, "mode": saved.mode, "disturbances": None})
    box = env.observation_space
    if not isinstance(box, spaces.Box) or len(box.shape) != 1:
        raise ValueError(f"--model: the env's observation space {box} is not a flat Box")
    size = int(box.shape[0])
    model_size = saved.model.observation_space.shape
    if model_size != (size,):
        raise ValueError(
            f"--model: the policy takes observations of shape {model_size}, its env gives "
            f"({size},) (observation groups {list(env.observation_structure)})"
        )
    # the actor alone: its groups (an asymmetric critic's truth groups after them dropped)
    actor_size = env.actor_size
    structure = {k: v for k, v in env.observation_structure.items() if v.stop <= actor_size}
    actions = dict(env.action_structure)
    residual = env.run.correction.residual
    low, high = box.low, box.high
    env.close()

    actor = _actor_module(saved.model.policy, saved.normalisation, actor_size)
    example = torch.zeros((2, actor_size), dtype=torch.float32)
    batch = torch.export.Dim("batch", min=1)
    # the exporter logs the torchvision ops it skips and torch.export's own deprecations:
    # noise about torch's internals, not about this policy
    logging.getLogger("torch.onnx").setLevel(logging.ERROR)
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        warnings.simplefilter("ignore", DeprecationWarning)
        program = torch.onnx.export(
            actor,
            (example,),
            dynamo=True,
            opset_version=OPSET,
            input_names=[INPUT],
            output_names=[OUTPUT],
            dynamic_shapes=({0: batch},),
            verbose=False,
        )
    if program is None:
        raise RuntimeError("torch.onnx.export returned no program")
    proto = program.model_proto
    target = Path(onnx_file)
    props = _metadata(saved, structure, actions, residual, actor_size, target.parent)
    onnx.helper.set_model_props(proto, props)
    proto.doc_string = "biped-fts-ins policy: raw observation -> deterministic action in [-1, 1]"
    onnx.checker.check_model(proto)

    target.parent.mkdir(parents=True, exist_ok=True)
    partial = target.with_name(target.name + ".partial")
    onnx.save_model(proto, str(partial))
    os.replace(partial, target)

    rng = np.random.default_rng(check_seed)
    observations = rng.uniform(low, high, size=(CHECK_OBSERVATIONS, size)).astype(np.float32)
    expected = np.stack([saved(o) for o in observations])
    got = OnnxPolicy(target)(observations[:, :actor_size])
    difference = float(np.max(np.abs(got - expected)))
    return ExportResult(target, source, props, difference, CHECK_OBSERVATIONS)


# --------------------------------------------------------------------------- the command
