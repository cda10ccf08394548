"""What a fresh install holds: the lock's versions exactly, every package of the tree, the
shipped configs and models found without a checkout (``envs/resources.py``)."""

from __future__ import annotations

import importlib.metadata
import json
import os
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from envs.resources import CONFIG_DIR, MODELS_DIR, shipped_dir

ROOT = Path(__file__).resolve().parents[1]
CODE_PACKAGES = ("envs", "estimation", "correction", "training")
DATA_PACKAGES = {"biped_configs": "configs", "biped_models": "models"}
PROJECT = "biped-fts-ins"


def normalise(name: str) -> str:
    """PEP 503's normal form of a distribution name."""
    return re.sub(r"[-_.]+", "-", name).lower()


def locked(file: Path) -> dict[str, str]:
    """name -> version of every pin in a compiled lock."""
    pins = re.findall(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+)", file.read_text(), flags=re.M)
    return {normalise(name): version for name, version in pins}


def setuptools_table() -> dict[str, object]:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def test_every_package_of_the_tree_is_in_the_distribution() -> None:
    tree = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for top in CODE_PACKAGES
        for init in (ROOT / top).rglob("__init__.py")
    }
    listed = set(setuptools_table()["packages"])  # type: ignore[arg-type]
    assert tree - listed == set(), "packages missing from pyproject's [tool.setuptools] list"
    assert listed - tree == set(DATA_PACKAGES)
    assert setuptools_table()["package-dir"] == DATA_PACKAGES


def test_the_shipped_folders_are_the_checkouts_own() -> None:
    assert CONFIG_DIR == ROOT / "configs"
    assert MODELS_DIR == ROOT / "models"


def test_outside_a_checkout_the_installed_package_is_found(tmp_path: Path) -> None:
    # a folder the checkout does not have: the package of that import name is taken
    assert shipped_dir("no_such_folder", "json") == Path(__import__("json").__file__).parent
    with pytest.raises(FileNotFoundError, match=r"no_such_folder/.*'no_such_package'"):
        shipped_dir("no_such_folder", "no_such_package")


@pytest.mark.skipif(
    bool(os.environ.get("BIPED_UNLOCKED")), reason="make test-latest: the newest, not the lock"
)
def test_the_environment_is_exactly_a_lock() -> None:
    """``pip freeze`` equals the lock: what is installed is what was tested (dev.lock, or
    sweep.lock once the slow tier has added Ray)."""
    installed = {
        normalise(dist.metadata["Name"]): dist.version
        for dist in importlib.metadata.distributions()
    }
    installed.pop(PROJECT)
    locks = {file.name: locked(file) for file in (ROOT / "requirements").glob("*.lock")}
    assert {"dev.lock", "sweep.lock"} <= set(locks)
    differences = {}
    for name, pins in locks.items():
        differences[name] = {
            package: (pins.get(package), installed.get(package))
            for package in pins.keys() | installed.keys()
            if pins.get(package) != installed.get(package)
        }
    assert min(len(d) for d in differences.values()) == 0, (
        f"(locked, installed) where this venv differs from each lock: {differences}; "
        "make clean && make install"
    )


def test_the_sweep_lock_adds_to_the_dev_lock_and_changes_nothing() -> None:
    dev, sweep = (locked(ROOT / "requirements" / f) for f in ("dev.lock", "sweep.lock"))
    assert {name: sweep[name] for name in dev} == dev
    assert "ray" in sweep and "ray" not in dev
    assert dev["torch"].endswith("+cpu")


@pytest.mark.slow
def test_the_wheel_works_outside_the_checkout(tmp_path: Path) -> None:
    """The wheel, installed with the lock's versions into a venv of its own, runs its commands
    from a folder that is not the checkout, on its own copies of the configs."""
    dist = tmp_path / "dist"
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
         "-w", str(dist), str(ROOT)],
        check=True, cwd=tmp_path,
    )  # fmt: skip
    (wheel,) = dist.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    tracked = subprocess.run(
        ["git", "-C", str(ROOT), "ls-files", *DATA_PACKAGES.values(), *CODE_PACKAGES],
        check=True, capture_output=True, text=True,
    ).stdout.split()  # fmt: skip
    mapped = {folder: package for package, folder in DATA_PACKAGES.items()}
    expected = {
        "/".join([mapped.get(file.split("/")[0], file.split("/")[0]), *file.split("/")[1:]])
        for file in tracked
        if file.split("/")[0] in mapped or file.endswith((".py", ".xml"))
    }
    assert expected - names == set(), "tracked files the wheel leaves out"

    venv = tmp_path / "venv"
    subprocess.run(
        ["make", "-C", str(ROOT), "install", f"VENV={venv}", f"PROJECT={wheel}"],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}

    def biped(*args: str) -> str:
        done = subprocess.run(
            [str(venv / "bin" / "biped"), *args],
            cwd=elsewhere, env=env, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        assert done.returncode == 0, f"biped {' '.join(args)}: {done.stderr[-2000:]}"
        return done.stdout

    assert "0.1.0" in biped("--version")
    walk = biped("walk", "--seconds", "2", "--json")
    site = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import envs, biped_configs; print(envs.__file__)"],
        cwd=elsewhere, env=env, check=True, capture_output=True, text=True,
    ).stdout  # fmt: skip
    assert str(venv) in site and str(ROOT) not in site, "the venv imported the checkout"
    assert json.loads(walk)["provenance"]["config_dir"].startswith(str(venv))
    assert str(ROOT) not in walk
    bench = json.loads(biped("ins-bench", "--seconds", "2", "--profile", "slow_sweeps", "--json"))
    assert bench["provenance"]["config_dir"].startswith(str(venv))
