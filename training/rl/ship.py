"""``biped ship RUN... --to DIR``: a trained run's chosen policy as a self-contained model dir.

What ``models/`` holds and ``biped evaluate --model`` loads on a fresh clone: ``model.zip``,
``vecnormalize.pkl`` and ``state.json`` of the run's ``best/`` (the best validation, seeds
5000+: chosen without the evaluation suite), and its run card with

- ``trained_in``: the run directory, the checkpoint shipped, its validation score and step
  (``best/state.json``), and the scores of the runs it was chosen among;
- ``robot``: the robot it was trained on (``training/rl/run_card.py``), taken from the run's
  config dir when the card predates the field, so that an evaluation on a robot configured
  otherwise says so;

and ``configs/``, the top-level files of the run's config dir (robot, gait, sensors,
estimator, corrector, env) and the env's disturbance file, when that dir is here: ``biped
evaluate --config-dir <model>/configs`` walks every contender on the robot the policy was
trained on, and the card's env reads that copy (``config_dir: configs``), so the model
needs nothing outside its directory. Every path in the card is relative to the model
directory (``training/common/paths.py``): ``trained_in.run`` and ``chosen_among`` name the runs
from there, ``provenance.config_dir`` the config dir the run read.

Given several runs of one arm (the seeds of an experiment), ships the one whose best
validation score is highest (ties: the first given): model selection on validation only.
Every run given must be finished (its card says so): a run still training has only a
best-so-far.
With ``by_arm`` the runs are of several arms (``<arm>-<seed>``, as ``biped compare`` names
them): the arm whose runs' best validation scores have the highest mean is chosen first
(``trained_in.arm_means``), then its best run, so one lucky seed does not pick the arm.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

from training.common.paths import stored_config_dir, stored_path
from training.rl.run_files import BEST, MODEL_FILE, NORMALISATION_FILE, RUN_CARD, STATE_FILE

CARD = RUN_CARD
CONFIGS = "configs"


def best_validation(run: Path) -> tuple[float, int]:
    """(score, step) of the validation a run's ``best/`` was saved at (its ``state.json``)."""
    state_file = run / BEST / STATE_FILE
    state = json.loads(state_file.read_text()) if state_file.is_file() else {}
    if "score" not in state:
        raise ValueError(f"{state_file}: no validation score, so no best model to ship")
    return float(state["score"]), int(state["timesteps"])


def _robot_of(card: dict[str, Any], run: Path) -> dict[str, Any]:
    from training.rl.run_card import robot_config

    if card.get("robot"):
        robot: dict[str, Any] = card["robot"]
        return robot
    config_dir = card.get("config", {}).get("env", {}).get("config_dir")
    if not config_dir or not Path(config_dir).is_dir():
        raise ValueError(
            f"{run / CARD}: no 'robot' recorded and its config_dir {config_dir!r} is not a "
            "directory here: the robot the policy was trained on is unknown"
        )
    return robot_config(Path(config_dir))


def _status(run: Path) -> Any:
    return json.loads((run / CARD).read_text()).get("status")


def arm_of(run: Path) -> str:
    """The arm of a run directory named ``<arm>-<seed>``."""
    arm, _, seed = run.name.rpartition("-")
    if not arm or not seed.isdigit():
        raise ValueError(f"{run}: not named <arm>-<seed>, so its arm is unknown (by_arm)")
    return arm


def ship(runs: list[Path], to: Path, *, by_arm: bool = False) -> Path:
    """Copy the best-validated of ``runs`` into ``to``; with ``by_arm``, the best of the arm
    validating best on average (module docstring)."""
    if not runs:
        raise ValueError("ship: give at least one run directory")
    for run in runs:
        missing = [f for f in (MODEL_FILE, NORMALISATION_FILE) if not (run / BEST / f).is_file()]
        if missing or not (run / CARD).is_file():
            raise FileNotFoundError(f"{run}: not a finished run (missing best/{missing} or {CARD})")
    # a run still training has a best-so-far: choosing among such is not the experiment's choice
    unfinished = {run: status for run in runs if (status := _status(run)) != "finished"}
    if unfinished:
        listed = ", ".join(f"{run} ({status!r})" for run, status in unfinished.items())
        raise ValueError(f"ship: not finished, by their run cards: {listed}")
    scored = [(best_validation(run), run) for run in runs]
    candidates, arm_means = scored, None
    if by_arm:
        by_name: dict[str, list[float]] = {}
        for (run_score, _), run in scored:
            by_name.setdefault(arm_of(run), []).append(run_score)
        arm_means = {arm: sum(values) / len(values) for arm, values in by_name.items()}
        best_arm = max(arm_means, key=lambda arm: arm_means[arm])  # ties: the first given
        candidates = [item for item in scored if arm_of(item[1]) == best_arm]
    (score, step), chosen = max(candidates, key=lambda item: item[0][0])
    from training.rl.run_card import read_run_card

    card = read_run_card(chosen / CARD)  # its paths resolved, absolute
    card["robot"] = _robot_of(card, chosen)
    card["trained_in"] = {
        "run": stored_path(chosen, to),
        "checkpoint": BEST,
        "validation_score": score,
        "validation_step": step,
        "chosen_among": {stored_path(run, to): s for (s, _), run in scored},
    }
    if arm_means is not None:
        card["trained_in"]["arm_means"] = arm_means
    partial = to.with_name(to.name + ".partial")
    if partial.exists():
        shutil.rmtree(partial)
    partial.mkdir(parents=True)
    for name in (MODEL_FILE, NORMALISATION_FILE, STATE_FILE):
        if (chosen / BEST / name).is_file():
            shutil.copy2(chosen / BEST / name, partial / name)
    env = card["config"].get("env", {})
    config_dir = env.get("config_dir")
    copied = bool(config_dir) and Path(config_dir).is_dir()
    if copied:  # the disturbances the env resolved (a config that left them default names none)
        disturbances = card.get("env_resolved", env).get("disturbances", env.get("disturbances"))
        copy_robot_files(Path(config_dir), disturbances, partial / CONFIGS)
    card["config"]["env"] = stored_config_dir(env, to)
    for key in ("env_resolved", "provenance"):
        if key in card:
            card[key] = stored_config_dir(card[key], to)
    if copied:  # the env reads the copy beside the card (provenance: the dir the run read)
        for fields in (card["config"]["env"], card.get("env_resolved", {})):
            fields["config_dir"] = CONFIGS
    (partial / CARD).write_text(json.dumps(card, indent=2, default=str))
    if to.exists():
        shutil.rmtree(to)
    os.replace(partial, to)
    return to


def copy_robot_files(config_dir: Path, disturbances: str | None, target: Path) -> None:
    """The config dir's top-level files and, when the env's disturbance file is one of the
    dir's own, every distribution file beside it (the files it may include) at the same
    relative paths, into ``target``."""
    target.mkdir()
    for file in sorted(config_dir.glob("*.yaml")):
        shutil.copy2(file, target / file.name)
    if disturbances and not Path(disturbances).is_absolute():
        source = config_dir / disturbances
        if source.is_file():
            folder = Path(disturbances).parent
            (target / folder).mkdir(parents=True, exist_ok=True)
            for file in sorted(source.parent.glob("*.yaml")):
                shutil.copy2(file, target / folder / file.name)
