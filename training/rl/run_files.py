"""A training run's directory: its checkpoints and its records, and how each is written.

``out/checkpoint``, ``out/best`` and ``out/final`` each hold a model (with its optimizer), the
normalisation statistics and a ``state.json`` (the step count), written beside the directory
first and renamed into place (:func:`save_atomically`): a half-written checkpoint is never
taken for a good one, and a save killed between its two renames is put back by
:func:`recover_interrupted_saves`. ``metrics.csv`` has a row per rollout, ``validation.csv``
a row per validation. A run is finished (:func:`run_finished`) when ``final/`` is saved and
its run card says so.
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Any

from training.common.atomic import write_text_atomically

if TYPE_CHECKING:
    from stable_baselines3.common.base_class import BaseAlgorithm
    from stable_baselines3.common.vec_env import VecNormalize

CHECKPOINT = "checkpoint"
BEST = "best"
FINAL = "final"
MODEL_FILE = "model.zip"
NORMALISATION_FILE = "vecnormalize.pkl"
STATE_FILE = "state.json"
RUN_CARD = "run_card.json"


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
    # last, whole or not at all: its presence says the save is complete
    write_text_atomically(partial / STATE_FILE, json.dumps(state, indent=2))
    previous = directory.with_name(directory.name + ".previous")
    if directory.exists():
        if previous.exists():
            shutil.rmtree(previous)
        directory.rename(previous)
    partial.rename(directory)
    if previous.exists():
        shutil.rmtree(previous)


def recover_interrupted_saves(out: Path) -> list[str]:
    """Put back a save of ``out``'s checkpoint, best or final model that was killed between
    :func:`save_atomically`'s two renames (no ``<name>/``, a complete ``<name>.partial``,
    the newer, or ``<name>.previous``); the names put back."""
    recovered = []
    for name in (CHECKPOINT, BEST, FINAL):
        directory = out / name
        if directory.exists():
            continue
        for suffix in (".partial", ".previous"):
            candidate = directory.with_name(name + suffix)
            if complete_checkpoint(candidate):
                candidate.rename(directory)
                recovered.append(name)
                break
    return recovered


def run_finished(out: Path) -> bool:
    """``final/`` saved and the run card ``finished`` (a run killed between the two is
    finished by a resume, which has nothing left to learn)."""
    card = out / RUN_CARD
    if not complete_checkpoint(out / FINAL) or not card.is_file():
        return False
    return bool(json.loads(card.read_text()).get("status") == "finished")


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


def load_model(model_file: Path, **kwargs: Any) -> Any:
    """``PPO.load`` of ``model_file``, or ``RecurrentPPO.load`` when its policy is recurrent
    (``training/rl/recurrent.py``), with :func:`moved_classes`; ``kwargs`` go to ``load``."""
    from stable_baselines3 import PPO

    custom_objects = moved_classes(model_file)
    policy_class = custom_objects.get("policy_class") or _saved_class(model_file)
    algorithm: Any = PPO
    if policy_class is not None:
        from sb3_contrib import RecurrentPPO
        from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

        if isinstance(policy_class, type) and issubclass(policy_class, RecurrentActorCriticPolicy):
            algorithm = RecurrentPPO
    return algorithm.load(model_file, custom_objects=custom_objects, **kwargs)


def _saved_class(model_file: Path) -> type | None:
    """The policy class ``model_file`` names, imported, or ``None`` when it cannot be."""
    import importlib

    names = _policy_class_names(model_file)
    if len(names) < 2:
        return None
    try:
        found = getattr(importlib.import_module(names[0]), names[1])
    except (ImportError, AttributeError):
        return None  # a moved class (moved_classes) or a broken archive: PPO.load says
    return found if isinstance(found, type) else None


def _policy_class_names(model_file: Path) -> list[str]:
    """The strings of the pickled policy class in ``model_file``'s data (module, name first)."""
    import base64
    import pickletools
    import zipfile

    with zipfile.ZipFile(model_file) as archive:
        data = json.loads(archive.read("data"))
    serialized = (data.get("policy_class") or {}).get(":serialized:")
    if serialized is None:
        return []
    return [
        arg
        for op, arg, _ in pickletools.genops(base64.b64decode(serialized))
        if isinstance(arg, str)
    ]


def moved_classes(model_file: Path) -> dict[str, Any]:
    """``custom_objects`` for ``PPO.load`` of ``model_file``: its policy class where the model
    names it by a module path of before the move (:data:`MOVED_CLASSES`), else none."""
    import importlib

    strings = _policy_class_names(model_file)
    for (module, name), (new_module, new_name) in MOVED_CLASSES.items():
        if strings[:2] == [module, name]:
            return {"policy_class": getattr(importlib.import_module(new_module), new_name)}
    return {}
