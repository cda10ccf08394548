"""Where the shipped configuration (``configs/``) and policies (``models/``) are.

The one definition of both, for every command and module. In a checkout (an editable install,
or the sources on the path) they are the checkout's own folders, so a user's edits to
``configs/`` take effect at once; in an installed wheel they are its package data, the
packages ``biped_configs`` and ``biped_models`` that ``pyproject.toml`` maps those folders to.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

__all__ = ["CONFIG_DIR", "MODELS_DIR", "shipped_dir"]

_CHECKOUT = Path(__file__).resolve().parents[1]


def shipped_dir(folder: str, package: str) -> Path:
    """``folder`` of the checkout these sources sit in, else the installed ``package``'s."""
    if (_CHECKOUT / "pyproject.toml").is_file() and (_CHECKOUT / folder).is_dir():
        return _CHECKOUT / folder
    spec = importlib.util.find_spec(package)
    locations = list(spec.submodule_search_locations or ()) if spec is not None else []
    for location in locations:
        if Path(location).is_dir():
            return Path(location)
    raise FileNotFoundError(
        f"the shipped {folder}/ is neither beside the sources ({_CHECKOUT}) nor installed as "
        f"the package {package!r}: reinstall biped-fts-ins (pip install biped-fts-ins or "
        "pip install -e . in a checkout)"
    )


CONFIG_DIR = shipped_dir("configs", "biped_configs")
"""The default configuration directory (robot, gait, sensors, estimation, corrector...)."""
MODELS_DIR = shipped_dir("models", "biped_models")
"""The shipped trained policies (``models/hybrid``, ``models/learned``)."""
