"""The contenders of an evaluation: an analytic mode by its name, a trained policy as
``model:<model dir>``.

A model contender is stored in records relative to the directory that holds them
(``training/common/paths.py``), so an evaluation resumes, and its records name the same
models, from a copy of it at another path; in tables it is ``<mode>:<run>@<steps>``.
"""

from __future__ import annotations

from pathlib import Path

from training.common.paths import loaded_path, stored_path
from training.rl.policy import model_directory

MODEL_PREFIX = "model:"


def model_contender(directory: Path) -> str:
    """The ``--model`` contender of a run or model directory: ``model:<model dir>``
    (:func:`model_directory`, absolute; :func:`stored_contender` is its saved form)."""
    return MODEL_PREFIX + str(model_directory(directory))


def stored_contender(contender: str, base: Path) -> str:
    """A contender as records in the directory ``base`` hold it: a model's path relative to
    ``base`` (an analytic mode as it is)."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    return MODEL_PREFIX + stored_path(contender.removeprefix(MODEL_PREFIX), base)


def loaded_contender(contender: str, base: Path) -> str:
    """A stored contender of the directory ``base`` with its model path absolute."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    return MODEL_PREFIX + str(loaded_path(contender.removeprefix(MODEL_PREFIX), base))


def contender_label(
    contender: str, policy_mode: str | None = None, timesteps: int | None = None
) -> str:
    """A contender's name in the tables: the mode, or ``<mode>:<run>@<steps>`` for a model
    (the step count its checkpoint was trained to, when its ``state.json`` says)."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    path = Path(contender.removeprefix(MODEL_PREFIX))
    run = path.parent.name if path.name in ("best", "final", "checkpoint") else path.name
    steps = "" if timesteps is None else f"@{timesteps:,}"
    return f"{policy_mode or 'policy'}:{run}{steps}"
