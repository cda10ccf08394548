"""``compare(cfg, out)``: train the arms over seeds, evaluate them beside the analytic modes.

0. the configuration directory is copied to ``out/configs`` on the first invocation, and
   every training env and every evaluation episode reads that copy: an experiment resumed
   in a later session runs on the configs it started with, whatever changed since;
1. every arm x seed is one :func:`training.rl.ppo.train` run in ``out/runs/<arm>-<seed>`` (a
   finished run is kept, an interrupted one resumed: the experiment is resumable as a whole);
2. every trained policy (its ``best/`` model by validation, else ``final/``) and every
   analytic mode walks the evaluation suite's episodes (the suite's own seeds, from 0: no
   training or validation run saw them; ``evaluation.episodes_by_level`` walks a level on
   more), recorded in
   ``out/evaluation/episodes.jsonl`` as they end (resumable too);
3. :func:`training.experiments.compare_report.write_report` writes ``out/report.md`` and the
   figures.

A non-empty ``out`` is resumed only when it is an experiment of the same config (its
``compare.json``, :func:`check_experiment`; what shapes only the report may differ, and the
evaluation may until its first episode is recorded): a folder of other files, or an
experiment of another config, is refused with the command that starts one.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

from envs.resources import CONFIG_DIR
from envs.scenarios import load_suite
from training.common.args import analytic_mode
from training.common.atomic import write_text_atomically
from training.experiments.compare_config import ArmConfig, CompareConfig
from training.experiments.contenders import model_contender, stored_contender
from training.experiments.evaluate import episode_key, read_records, run_episodes
from training.rl.train_config import TrainConfig

RUNS = "runs"
EVALUATION = "evaluation"
CONFIGS = "configs"


def snapshot_configs(out: Path) -> Path:
    """``out/configs``: a copy of ``configs/`` made once, then used by the whole experiment."""
    target = out / CONFIGS
    if not target.is_dir():
        partial = out / (CONFIGS + ".partial")
        if partial.exists():
            shutil.rmtree(partial)
        shutil.copytree(CONFIG_DIR, partial)
        partial.rename(target)
    return target


def run_directory(out: Path, arm: str, seed: int) -> Path:
    return out / RUNS / f"{arm}-{seed}"


def train_arms(
    cfg: CompareConfig, out: Path, configs: Path, *, train_missing: bool = True
) -> dict[str, list[Path]]:
    """Every arm x seed trained (finished runs skipped, interrupted ones resumed), seed by
    seed across the arms, so an experiment stopped halfway has every arm at the same seeds.
    ``train_missing=False`` lists the finished runs only (a report of what exists)."""
    from training.rl.ppo import train
    from training.rl.run_files import recover_interrupted_saves, run_finished

    runs: dict[str, list[Path]] = {arm.name: [] for arm in cfg.arms}
    for arm, seed in training_order(cfg):
        directory = run_directory(out, arm.name, seed)
        if directory.exists():
            _check_same_config(directory, cfg.train_config(arm, configs))
            if train_missing:
                recover_interrupted_saves(directory)
        if run_finished(directory):
            runs[arm.name].append(directory)
            continue
        if not train_missing:
            continue
        train_cfg = cfg.train_config(arm, configs)
        print(f"{directory.name}: training {train_cfg.timesteps} steps")
        train(train_cfg, seed, directory, resume=directory.exists(), within=out)
        runs[arm.name].append(directory)
    return runs


def training_order(cfg: CompareConfig) -> list[tuple[ArmConfig, int]]:
    """Every (arm, seed) run, seed by seed across the arms."""
    seeds = sorted({seed for arm in cfg.arms for seed in cfg.arm_seeds(arm)})
    return [(arm, seed) for seed in seeds for arm in cfg.arms if seed in cfg.arm_seeds(arm)]


def _check_same_config(directory: Path, wanted: TrainConfig) -> None:
    """A kept or resumed run must have the experiment's config (paths aside)."""
    card_file = directory / "run_card.json"
    if not card_file.is_file():
        return
    had = json.loads(card_file.read_text())["config"]
    now = wanted.to_dict()
    try:  # a field added since the run (at any depth), at its default, is the same
        had = TrainConfig.from_mapping(had, source=str(card_file)).to_dict()
    except ValueError:  # a card this version cannot read: compared as written
        pass
    for config in (had, now):
        config.get("env", {}).pop("config_dir", None)
    if had != now:
        changed = sorted(k for k in set(had) | set(now) if had.get(k) != now.get(k))
        raise ValueError(
            f"{directory}: trained with another config (fields {changed}); use another --out "
            "or the experiment's original config"
        )


EXPERIMENT_FILE = "compare.json"
# What shapes only the report (rewritten from the saved episodes at every start): an
# experiment resumes with them changed, e.g. with a further baseline to pair against.
REPORT_ONLY = ("description", "also_against", "evaluation.bootstrap_reps")
# What only the evaluation reads (no training run, validation or baseline score does): it
# may change until the first evaluation episode is recorded, and not after (an evaluation
# is not extended, or cut, once its results can be seen).
EVALUATION_ONLY = ("evaluation",)


def check_experiment(out: Path, cfg: CompareConfig, config_file: str | Path | None = None) -> None:
    """``out`` is empty, new, or an experiment of ``cfg`` (its ``compare.json`` the same
    config but for :data:`REPORT_ONLY` fields, and :data:`EVALUATION_ONLY` ones while no
    evaluation episode is recorded): else a ``ValueError`` naming what it is and
    how to start an experiment there (a folder of other files is not resumed into, and an
    experiment of another config is not mixed with this one)."""
    if not out.exists() or not any(out.iterdir()):
        return
    start = (
        f"start one with: biped compare --config {config_file or '<its config file>'} "
        "--out <a new or empty folder>"
    )
    saved_file = out / EXPERIMENT_FILE
    if not saved_file.is_file():
        listed = ", ".join(sorted(p.name for p in out.iterdir())[:5])
        raise ValueError(
            f"{out} is not an experiment (no {EXPERIMENT_FILE}; it holds {listed}): "
            f"nothing to resume; {start}"
        )
    try:
        saved = CompareConfig.from_mapping(json.loads(saved_file.read_text()))
    except (ValueError, TypeError) as error:
        raise ValueError(
            f"{saved_file} is not a readable experiment config ({error}); {start}"
        ) from None
    recorded = recorded_episodes(out)
    free = REPORT_ONLY if recorded else REPORT_ONLY + EVALUATION_ONLY
    differences = [
        (path, text)
        for path, text in _leaf_differences(saved.to_dict(), cfg.to_dict())
        if not _under(path, free)
    ]
    if differences:
        began = (
            f"; {recorded} evaluation episodes are recorded, so the evaluation is fixed too"
            if recorded and any(_under(path, EVALUATION_ONLY) for path, _ in differences)
            else ""
        )
        listed = "; ".join(text for _, text in differences)
        raise ValueError(
            f"{out} is an experiment of another config ({listed}{began}): resume it with the "
            f"config it was started with (saved in {saved_file}), or {start}"
        )


def _under(path: str, fields: tuple[str, ...]) -> bool:
    """``path`` (dotted) is one of ``fields`` or inside one."""
    return any(path == field or path.startswith(field + ".") for field in fields)


def recorded_episodes(out: Path) -> int:
    """Evaluation episodes recorded in the experiment ``out`` so far."""
    return len(read_records(out / EVALUATION / "episodes.jsonl"))  # a torn line is none


def _leaf_differences(saved: Any, now: Any, path: str = "") -> list[tuple[str, str]]:
    """(dotted path, what differs) of every leaf that differs."""
    if isinstance(saved, dict) and isinstance(now, dict):
        return [
            difference
            for key in sorted(set(saved) | set(now))
            for difference in _leaf_differences(
                saved.get(key), now.get(key), f"{path}.{key}" if path else str(key)
            )
        ]
    return [] if saved == now else [(path, f"{path}: saved {saved!r}, now {now!r}")]


def compare(cfg: CompareConfig, out: Path, *, config_file: str | Path | None = None) -> Path:
    """The whole experiment (module docstring) in ``out`` (new, empty, or an experiment of
    ``cfg`` to resume: :func:`check_experiment`); returns the report's path."""
    from training.experiments.compare_report import write_report

    check_experiment(out, cfg, config_file)
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomically(out / EXPERIMENT_FILE, json.dumps(cfg.to_dict(), indent=2))
    start = time.perf_counter()
    configs = snapshot_configs(out)
    runs = train_arms(cfg, out, configs)
    baselines = validation_baselines(cfg, out, configs)
    signals = run_signals(cfg, runs, configs)
    contenders = list(cfg.analytic)
    arm_of: dict[str, str] = {}  # by the contender as the records store it
    evaluation = out / EVALUATION
    for arm, directories in runs.items():
        for directory in directories:
            contender = model_contender(directory)
            contenders.append(contender)
            arm_of[stored_contender(contender, evaluation)] = arm
    suite = load_suite(configs / cfg.evaluation.suite)
    jobs = cfg.evaluation.episodes_to_walk(suite, contenders)
    evaluation.mkdir(exist_ok=True)
    records = run_episodes(
        jobs, evaluation / "episodes.jsonl", config_dir=configs, workers=cfg.jobs
    )
    wanted = {(stored_contender(c, evaluation), s.name, seed) for c, s, seed in jobs}
    # an earlier invocation's other scenarios or contenders are not reported; a record is
    # known by the key the evaluation resumed by (a model path stored absolute is the same)
    keyed = [(key, r) for r in records if (key := episode_key(r, evaluation)) in wanted]
    missing = len(wanted - {key for key, _ in keyed})
    if missing:
        print(f"{missing} of {len(wanted)} evaluation episodes not recorded: the report says "
              "so, and --resume walks them")  # fmt: skip
    records = []
    for (contender, _, _), record in keyed:
        records.append({**record, "arm": arm_of.get(contender, contender)})
    wall = time.perf_counter() - start
    levels = {scenario.name: scenario.level for scenario in suite.scenarios}
    return write_report(
        cfg, out, records, runs, wall_s=wall, baselines=baselines, levels=levels,
        signals=signals, validation_levels=validation_levels(cfg, configs),
        unrecorded=(missing, len(wanted)),
    )  # fmt: skip


def validation_levels(cfg: CompareConfig, configs: Path) -> set[str]:
    """The levels of the scenarios the arms validate on (the selection check's)."""
    from training.rl.callbacks import validation_episodes

    return {
        scenario.level
        for arm in cfg.arms
        for scenario, _ in validation_episodes(cfg.train_config(arm, configs))
    }


def run_signals(
    cfg: CompareConfig, runs: dict[str, list[Path]], configs: Path
) -> dict[str, dict[str, float | int | bool | None]]:
    """Each run's early signals (``training/experiments/value_signal.py``), by its directory
    name; the fall signal on the push episodes of the run's own validation set."""
    from training.experiments.value_signal import early_signals
    from training.rl.callbacks import validation_episodes

    signals = {}
    for arm in cfg.arms:
        episodes = validation_episodes(cfg.train_config(arm, configs))
        for directory in runs.get(arm.name, []):
            signals[directory.name] = early_signals(directory, episodes, config_dir=configs)
    return signals


def validation_baselines(cfg: CompareConfig, out: Path, configs: Path) -> dict[str, float]:
    """The analytic modes' validation score on the first arm's validation episodes (the
    learning curves' reference lines); saved in ``out/validation_baselines.json``."""
    from envs.episode import RunConfig, run_episode
    from training.rl.callbacks import validation_episodes, validation_score

    path = out / "validation_baselines.json"
    if path.is_file():
        saved: dict[str, float] = json.loads(path.read_text())
        return saved
    episodes = validation_episodes(cfg.train_config(cfg.arms[0], configs))
    run = RunConfig.load(configs)
    scores = {
        mode: validation_score(
            [
                run_episode(run, analytic_mode(mode), seed, scenario).to_dict()
                for scenario, seed in episodes
            ]
        )
        for mode in cfg.analytic
    } if episodes else {}  # fmt: skip
    write_text_atomically(path, json.dumps(scores, indent=2))
    return scores


def arm_records(records: list[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Records grouped by arm (an analytic mode is its own arm)."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault(record["arm"], []).append(record)
    return groups


# --------------------------------------------------------------------------- the command
