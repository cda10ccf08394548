"""No machine path in what the repository ships: every path a saved file holds is relative to
that file's directory (``training/common/paths.py``), and a shipped model loads and runs from a copy
of the repository at another path."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# the roots a checkout, a temporary dir or a home lives under; built from pieces so that
# this file itself holds no such path and needs no exclusion
MACHINE_ROOTS = ("work", "tmp", "root", "home")
MACHINE_PATH = re.compile(("(?<![\\w.~-])/(" + "|".join(MACHINE_ROOTS) + ")/").encode())
NEEDLES = tuple(f"/{root}/".encode() for root in MACHINE_ROOTS)  # a fast first sieve


def _machine_paths(blob: bytes) -> list[str]:
    if not any(needle in blob for needle in NEEDLES):
        return []
    return [match.group().decode() for match in MACHINE_PATH.finditer(blob)]


def _tracked_files() -> list[Path]:
    listed = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.decode()
    return [ROOT / name for name in listed.split("\0") if name]


@pytest.mark.checkout
def test_no_tracked_file_holds_a_machine_path() -> None:
    """Every tracked file, text or binary, and every member of a tracked zip (a model's
    ``model.zip`` is deflated, so its bytes alone would hide a path)."""
    offenders = []
    for path in _tracked_files():
        if not path.is_file():  # deleted in the work tree, not yet committed
            continue
        blobs = [path.read_bytes()]
        if path.suffix == ".zip":
            with zipfile.ZipFile(path) as archive:
                blobs += [archive.read(member) for member in archive.namelist()]
        hits = [hit for blob in blobs for hit in _machine_paths(blob)]
        if hits:
            offenders.append(f"{path.relative_to(ROOT)} ({len(hits)}x {hits[0]!r}...)")
    assert not offenders, "absolute machine paths in tracked files: " + "; ".join(offenders)


def test_the_check_finds_a_machine_path() -> None:
    """The pattern above matches what the committed records used to hold, and not the
    relative form nor a URL's path."""
    assert _machine_paths(b'"config_dir": "/' + b"work/main/docs/results/x/configs" + b'"')
    assert _machine_paths(b"model:/" + b"home/user/runs/hybrid-0/best")
    assert _machine_paths(b"'/" + b"tmp/pytest-1/run'") and _machine_paths(b" /" + b"root/x")
    assert not _machine_paths(b'"config_dir": "../../docs/results/x/configs"')
    assert not _machine_paths(b"https://example.org/" + b"home/page")


# the model a committed record names that the repository does not hold: the reward pilot's
# own run (docs/results/reward_pilot/ keeps its card, metrics and validation episodes, not
# its model)
NOT_COMMITTED = {"docs/results/reward_pilot/best"}


@pytest.mark.checkout
def test_every_committed_record_names_what_the_repository_holds() -> None:
    """The committed run cards' config dirs and the evaluations' model contenders, read
    against their files' directories, are directories of this checkout (a model's holds
    its model.zip): relative paths that resolve, not strings that merely look relative."""
    unresolved = []
    for path in _tracked_files():
        if path.name == "run_card.json":
            text = path.read_text()
            for stored in set(re.findall(r'"config_dir": "([^"]+)"', text)):
                if not (path.parent / stored).is_dir():
                    unresolved.append(f"{path.relative_to(ROOT)}: config_dir {stored}")
        elif path.suffix == ".jsonl":
            text = path.read_text()
            for stored in set(re.findall(r'"contender": "model:([^"]+)"', text)):
                model = (path.parent / stored).resolve()
                name = model.relative_to(ROOT).as_posix() if model.is_relative_to(ROOT) else ""
                if not (model / "model.zip").is_file() and name not in NOT_COMMITTED:
                    unresolved.append(f"{path.relative_to(ROOT)}: model {stored}")
    assert not unresolved, unresolved


def test_an_evaluation_stores_its_contenders_relative_to_itself(tmp_path: Path) -> None:
    """A model contender is saved relative to the evaluation's directory; a record written
    before (an absolute path) is the same episode, so ``--resume`` does not run it again."""
    from training.experiments.contenders import loaded_contender, stored_contender
    from training.experiments.evaluate import episode_key

    evaluation = tmp_path / "compare" / "evaluation"
    model = tmp_path / "compare" / "runs" / "hybrid-0" / "best"
    stored = stored_contender(f"model:{model}", evaluation)
    assert stored == "model:../runs/hybrid-0/best"
    assert loaded_contender(stored, evaluation) == f"model:{model}"
    assert stored_contender("paper", evaluation) == "paper"
    old_record = {
        "contender": f"model:{model}",
        "mode": "hybrid:hybrid-0",
        "scenario": "flat",
        "seed": 3,
    }
    new_record = {**old_record, "contender": stored}
    assert (
        episode_key(old_record, evaluation)
        == episode_key(new_record, evaluation)
        == (stored, "flat", 3)
    )


def test_stored_paths_are_relative_and_resolve_back(tmp_path: Path) -> None:
    from training.common.paths import loaded_path, stored_path

    base = tmp_path / "models" / "hybrid"
    target = tmp_path / "docs" / "results" / "configs"
    assert stored_path(target, base) == "../../docs/results/configs"
    assert stored_path(base / "configs", base) == "configs"
    assert loaded_path("../../docs/results/configs", base) == target.resolve()
    absolute = tmp_path / "elsewhere"
    assert loaded_path(absolute, base) == absolute  # a file from before the rule


def test_a_shipped_model_names_its_env_inside_its_own_directory(tmp_path: Path) -> None:
    """Copied anywhere, ``models/hybrid``'s env fields name its own ``configs/`` copy, which
    holds every file the env reads (robot files, the disturbance distribution)."""
    from training.rl.policy import trained_env_fields

    copy = tmp_path / "elsewhere" / "hybrid"
    shutil.copytree(ROOT / "models" / "hybrid", copy)
    fields = trained_env_fields(copy)  # SavedPolicy.env_fields, without loading torch
    config_dir = Path(fields["config_dir"])
    assert config_dir == (copy / "configs").resolve()
    for name in ("robot.yaml", "gait.yaml", "sensors.yaml", "estimation.yaml", "env.yaml"):
        assert (config_dir / name).is_file(), name
    assert (config_dir / fields["disturbances"]).is_file()
    card = json.loads((copy / "run_card.json").read_text())
    assert card["config"]["env"]["config_dir"] == "configs"  # as stored: relative


def _copy_repository(target: Path) -> Path:
    """The parts a user of the shipped models needs: configs, models, the packages, the
    project file (no docs/, no tests/, no .git)."""
    target.mkdir(parents=True)
    for folder in ("configs", "models", "envs", "estimation", "correction", "training"):
        shutil.copytree(
            ROOT / folder, target / folder, ignore=shutil.ignore_patterns("__pycache__")
        )
    shutil.copy2(ROOT / "pyproject.toml", target / "pyproject.toml")
    return target


RUN_IN_COPY = """
import json, sys
from pathlib import Path
import gymnasium as gym
import numpy as np
import envs  # registers BipedWalk-v0
from training.rl.policy import SavedPolicy

here = Path.cwd().resolve()
assert Path(envs.__file__).resolve().is_relative_to(here), envs.__file__
policy = SavedPolicy("models/hybrid")
env = gym.make("BipedWalk-v0", **policy.env_fields)
assert Path(env.unwrapped.cfg.configs).resolve().is_relative_to(here)
obs, _ = env.reset(seed=0)
for _ in range(5):
    obs, reward, terminated, truncated, _ = env.step(policy(obs))
    assert np.all(np.isfinite(obs)) and np.isfinite(reward) and not terminated
result = {"config_dir": policy.env_fields["config_dir"]}
if Path("models/hybrid/hybrid.onnx").is_file():
    from training.rl.onnx_policy import OnnxPolicy

    onnx_policy = OnnxPolicy("models/hybrid/hybrid.onnx")
    onnx_env = gym.make("BipedWalk-v0", **onnx_policy.env_fields)
    onnx_policy.check_structure(onnx_env.unwrapped.observation_structure)
    obs, _ = onnx_env.reset(seed=0)
    for _ in range(5):
        obs, reward, terminated, truncated, _ = onnx_env.step(onnx_policy(obs))
        assert np.all(np.isfinite(obs)) and not terminated
    result["onnx_config_dir"] = onnx_policy.env_fields["config_dir"]
print(json.dumps(result))
"""


@pytest.mark.slow
def test_a_shipped_model_and_its_onnx_export_run_from_a_moved_copy(tmp_path: Path) -> None:
    """``models/hybrid`` exported to ONNX inside one copy of the repository, the copy then
    moved to another path: from there the policy and the ONNX file load, ``gym.make`` takes
    their env fields, and both walk; nothing reads the original checkout."""
    first = _copy_repository(tmp_path / "first")
    subprocess.run(
        [sys.executable, "-m", "training.cli", "export", "--model", "models/hybrid",
         "--onnx", "models/hybrid/hybrid.onnx"],
        cwd=first, check=True, capture_output=True,
    )  # fmt: skip
    moved = tmp_path / "second" / "checkout"
    moved.parent.mkdir()
    shutil.move(first, moved)
    done = subprocess.run(
        [sys.executable, "-c", RUN_IN_COPY], cwd=moved, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert Path(result["config_dir"]) == (moved / "models" / "hybrid" / "configs").resolve()
    assert Path(result["onnx_config_dir"]) == Path(result["config_dir"])
