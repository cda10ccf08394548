"""A training run's directory: its checkpoints and its records, and how each is written.

``out/checkpoint``, ``out/best`` and ``out/final`` each hold a model (with its optimizer), the
normalisation statistics and a ``state.json`` (the step count), written beside the directory
first and renamed into place (:func:`save_atomically`): a half-written checkpoint is never
taken for a good one. ``metrics.csv`` has a row per rollout, ``validation.csv`` a row per
validation.
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

CHECKPOINT = "checkpoint"
BEST = "best"
FINAL = "final"
MODEL_FILE = "model.zip"
NORMALISATION_FILE = "vecnormalize.pkl"
STATE_FILE = "state.json"


def save_atomically(
    model: BaseAlgorithm, venv: VecNormalize, directory: Path, state: dict[str, Any]
) -> None:
    """Model (with optimizer), normalisation statistics and ``state`` into ``directory``,
    written beside it first and renamed into place."""
    partial = directory.with_name(directory.name + ".partial")
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    model.save(partial / MODEL_FILE)
    venv.save(str(partial / NORMALISATION_FILE))
    (partial / STATE_FILE).write_text(json.dumps(state, indent=2))
    previous = directory.with_name(directory.name + ".previous")
    if directory.exists():
        if previous.exists():
            shutil.rmtree(previous)
        directory.rename(previous)
    partial.rename(directory)
    if previous.exists():
        shutil.rmtree(previous)


def complete_checkpoint(directory: Path) -> bool:
    """A checkpoint directory holds all three files (a renamed, finished save)."""
    return all(
        (directory / name).is_file() for name in (MODEL_FILE, NORMALISATION_FILE, STATE_FILE)
    )


def read_metrics(out: Path) -> list[dict[str, float]]:
    """``metrics.csv`` of a run as rows of floats."""
    return _read_rows(out / "metrics.csv")


def read_validation(out: Path) -> list[dict[str, float]]:
    """``validation.csv`` of a run (every validation, across resumes) as rows of floats."""
    return _read_rows(out / "validation.csv")


def _read_rows(path: Path) -> list[dict[str, float]]:
    if not path.is_file():
        return []
    with path.open() as handle:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]


# classes a saved model names by a module path that has moved since (issue 23: training/ by
# job): the pickled path -> the class's import path today
MOVED_CLASSES = {
    ("training.asymmetric", "AsymmetricActorCriticPolicy"): (
        "training.rl.asymmetric",
        "AsymmetricActorCriticPolicy",
    ),
}


def moved_classes(model_file: Path) -> dict[str, Any]:
    """``custom_objects`` for ``PPO.load`` of ``model_file``: its policy class where the model
    names it by a module path of before the move (:data:`MOVED_CLASSES`), else none."""
    import base64
    import importlib
    import pickletools
    import zipfile

    with zipfile.ZipFile(model_file) as archive:
        data = json.loads(archive.read("data"))
    serialized = (data.get("policy_class") or {}).get(":serialized:")
    if serialized is None:
        return {}
    strings = [
        arg
        for op, arg, _ in pickletools.genops(base64.b64decode(serialized))
        if isinstance(arg, str)
    ]
    for (module, name), (new_module, new_name) in MOVED_CLASSES.items():
        if strings[:2] == [module, name]:
            return {"policy_class": getattr(importlib.import_module(new_module), new_name)}
    return {}
