"""Paths inside saved files: stored relative to the directory of the file that holds them.

The one rule for every path a saved record holds, so that a run, a model or an experiment
loads the same from a clone at another path, or after being moved (``runs/compare-full``
to ``docs/results/compare-full``) together with what it names:

- a run card (``run_card.json`` of a run or of a shipped model): ``config.env.config_dir``,
  ``env_resolved.config_dir`` and ``provenance.config_dir`` relative to the card's
  directory (a shipped model's env reads its own ``configs/`` copy: ``"configs"``);
  ``trained_in.run`` and the keys of ``trained_in.chosen_among`` too;
- an evaluation (``episodes.jsonl``, ``config.json``): a model contender
  ``model:<model dir>`` and the record's ``model`` relative to the directory of
  ``episodes.jsonl``;
- an ONNX export's metadata: ``source`` and ``env_fields.config_dir`` relative to the ONNX
  file's directory.

:func:`stored_path` writes that form, :func:`loaded_path` resolves it against the same
directory when the file is read. An absolute path (a file written before this rule) is
read as it is.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

__all__ = ["loaded_config_dir", "loaded_path", "stored_config_dir", "stored_path"]


def stored_path(path: str | Path, base: str | Path) -> str:
    """``path`` relative to the directory ``base`` (POSIX separators), as saved files hold it."""
    relative = os.path.relpath(Path(path).resolve(), Path(base).resolve())
    return Path(relative).as_posix()


def loaded_path(stored: str | Path, base: str | Path) -> Path:
    """The absolute path a saved ``stored`` path names, read against the directory ``base``
    (an absolute ``stored`` as it is)."""
    path = Path(stored)
    if path.is_absolute():
        return path
    return Path(os.path.normpath(Path(base).resolve() / path))


def stored_config_dir(fields: dict[str, Any], base: str | Path) -> dict[str, Any]:
    """``fields`` (env fields or a provenance record) with ``config_dir`` in stored form."""
    if fields.get("config_dir") is None:
        return dict(fields)
    return {**fields, "config_dir": stored_path(fields["config_dir"], base)}


def loaded_config_dir(fields: dict[str, Any], base: str | Path) -> dict[str, Any]:
    """``fields`` with a stored ``config_dir`` resolved against ``base`` (absolute)."""
    if fields.get("config_dir") is None:
        return dict(fields)
    return {**fields, "config_dir": str(loaded_path(fields["config_dir"], base))}
