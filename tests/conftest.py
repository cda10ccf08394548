"""Test session set-up: headless rendering chosen before mujoco is first imported, and the
short walk (4 steps, ~3.4 s) that the env and training tests run on."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
import yaml

os.environ.setdefault("MUJOCO_GL", "egl")

SHORT_GAIT = {"n_steps": 4, "settle_time": 0.5, "stop_time": 0.6}


def write_short_configs(directory: Path) -> Path:
    """The shipped configs (files, disturbances, scenarios) with a 4-step walk, in
    ``directory``."""
    from envs.resources import CONFIG_DIR

    directory.mkdir(parents=True, exist_ok=True)
    for file in CONFIG_DIR.glob("*.yaml"):
        shutil.copy(file, directory / file.name)
    for sub in ("disturbances", "scenarios"):
        shutil.copytree(CONFIG_DIR / sub, directory / sub)
    gait = yaml.safe_load((CONFIG_DIR / "gait.yaml").read_text())
    (directory / "gait.yaml").write_text(yaml.safe_dump({**gait, **SHORT_GAIT}))
    return directory


@pytest.fixture(scope="session")
def short_configs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A config directory of the shipped configs with a 4-step walk."""
    return write_short_configs(tmp_path_factory.mktemp("configs"))
