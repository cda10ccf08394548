"""``biped sweep``: modes x seeds x configurations of training-config values, as Ray Tune
trials, reported as ``biped compare`` reports, with the swept values against the validation
score.

    biped sweep --config configs/sweep/<name>.yaml [--address ADDR] [--out DIR] [--resume]

1. the trials (``training/experiments/sweep_config.py``: every (mode, configuration, seed),
   drawn once from the config) are Ray Tune trials of :func:`run_trial`, each reserving the config's
   ``resources`` (2 CPUs for a 2-worker PPO run). Without ``--address`` Ray starts here, on
   this machine's CPUs; ``--address`` joins a running Ray cluster (its nodes need this
   package installed and ``--out`` on storage every node mounts);
2. a trial is what ``biped compare`` does for one arm and seed: :func:`training.rl.ppo.train`
   in ``out/runs/<arm>-<seed>`` (a finished run is kept, an interrupted one resumed), then
   its model (``best/``, else ``final/``) walks the evaluation suite through
   :func:`training.experiments.evaluate.run_episodes` into the run's ``evaluation.jsonl``
   (resumable);
   it reports its best validation score (0-2) and its evaluation task score to Tune;
3. the analytic modes walk the same episodes here, into ``out/evaluation/episodes.jsonl``;
4. :func:`training.experiments.compare_report.write_report` writes ``report.md`` (the comparison's
   tables and figures, one arm per mode and configuration), and this module adds the table
   of swept values against the validation score and ``sweep.png`` (``sweep_results.json``
   holds the rows; ``sweep_config.json`` the config).

``--resume`` restores the stopped Tune experiment in ``out/tune`` (``Tuner.restore``):
finished trials are kept, unfinished and errored ones run again, and each of those resumes
its own training from its last checkpoint and its evaluation from its last episode, so a
stopped sweep loses no finished trial and little of an unfinished one.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from envs.resources import CONFIG_DIR
from training.experiments.compare import EVALUATION, run_directory
from training.experiments.sweep_config import SweepConfig, Trial

TUNE = "tune"
TRIAL_EVALUATION = "evaluation.jsonl"
SCORE = "validation_score"
CONFIG_FILE = "sweep_config.json"
RESULTS_FILE = "sweep_results.json"


# --------------------------------------------------------------------------- one trial


def run_trial(config: dict[str, Any]) -> None:
    """The Tune trainable: :func:`trial` reported to Tune."""
    from ray import tune

    tune.report(trial(config))


def trial(config: dict[str, Any]) -> dict[str, Any]:
    """Train (or resume, or keep) one run, evaluate it; its metrics (:func:`trial_metrics`)."""
    from training.rl.ppo import train
    from training.rl.run_files import run_finished
    from training.rl.train_config import TrainConfig

    entry, out = config["trial"], Path(config["out"])
    directory = run_directory(out, entry["arm"], int(entry["seed"]))
    if not run_finished(directory):
        train_cfg = TrainConfig.from_mapping(entry["train"], source=f"trial {entry['key']}")
        train(train_cfg, int(entry["seed"]), directory, resume=directory.exists(), within=out)
    records = evaluate_run(directory, config["evaluation"], workers=int(config["workers"]))
    return trial_metrics(directory, records)


def evaluate_run(
    directory: Path, evaluation: dict[str, Any], *, workers: int
) -> list[dict[str, Any]]:
    """The run's model on the evaluation suite (``biped compare``'s episodes), resumable."""
    from envs.scenarios import load_suite
    from training.experiments.compare_config import EvaluationConfig
    from training.experiments.contenders import model_contender
    from training.experiments.evaluate import run_episodes

    cfg = EvaluationConfig.from_mapping(evaluation)
    suite = load_suite(CONFIG_DIR / cfg.suite)
    jobs = cfg.episodes_to_walk(suite, [model_contender(directory)])
    return run_episodes(
        jobs, directory / TRIAL_EVALUATION, config_dir=CONFIG_DIR, workers=max(1, workers)
    )


def best_validation_score(directory: Path) -> float:
    """The run's best validation score (0-2) over every validation, resumes included."""
    from training.rl.run_files import read_validation

    scores = [row["score"] for row in read_validation(directory)]
    return max(scores) if scores else math.nan


def trial_metrics(directory: Path, records: list[dict[str, Any]]) -> dict[str, Any]:
    """What a trial reports: best validation score, evaluation task score (0-1), falls."""
    from training.experiments.compare_report import score_matrix

    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    task = float(score_matrix(records, scenarios).mean()) if records else math.nan
    falls = float(np.mean([r["fell"] for r in records])) if records else math.nan
    return {SCORE: best_validation_score(directory), "task_score": task, "fall_rate": falls}


# --------------------------------------------------------------------------- the sweep


def _trial_name(trial: Any) -> str:
    return str(trial.config["trial"]["key"])


def _param_space(cfg: SweepConfig, trials: list[Trial], out: Path) -> dict[str, Any]:
    from ray import tune

    workers = max(1, min(cfg.jobs, int(cfg.resources.cpu)))
    entries = [{**dataclasses.asdict(t), "key": t.key} for t in trials]
    return {
        "trial": tune.grid_search(entries),
        "out": str(out),
        "evaluation": cfg.evaluation.to_dict(),
        "workers": workers,
    }


def _start_ray(cfg: SweepConfig, address: str | None) -> None:
    import ray

    runtime_env = {"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}}
    if address is None:
        cpus = os.cpu_count() or 1
        if cfg.resources.cpu > cpus:
            raise ValueError(
                f"resources.cpu {cfg.resources.cpu:g} per trial, and this machine has {cpus} "
                "CPUs: no trial could start (lower it, or join a cluster with --address)"
            )
        ray.init(
            address="local",
            num_cpus=cpus,
            include_dashboard=False,
            runtime_env=runtime_env,
            configure_logging=False,
        )
    else:
        ray.init(address=address, runtime_env=runtime_env, configure_logging=False)
        total = ray.cluster_resources().get("CPU", 0.0)
        if cfg.resources.cpu > total:
            ray.shutdown()
            raise ValueError(
                f"resources.cpu {cfg.resources.cpu:g} per trial, and the cluster at {address} "
                f"has {total:g} CPUs"
            )


def run_tune(cfg: SweepConfig, trials: list[Trial], out: Path, *, resume: bool) -> list[str]:
    """Run (or restore and finish) the Tune experiment in ``out/tune``; the names of the
    trials that errored (empty when every trial finished)."""
    from ray import tune

    trainable = tune.with_resources(run_trial, {"cpu": cfg.resources.cpu, "gpu": cfg.resources.gpu})
    path = out / TUNE
    if resume and tune.Tuner.can_restore(str(path)):
        tuner = tune.Tuner.restore(
            str(path), trainable, resume_unfinished=True, resume_errored=True
        )
    else:
        tuner = tune.Tuner(
            trainable,
            param_space=_param_space(cfg, trials, out),
            tune_config=tune.TuneConfig(
                metric=SCORE,
                mode="max",
                max_concurrent_trials=cfg.max_concurrent,
                trial_name_creator=_trial_name,
                trial_dirname_creator=_trial_name,
            ),
            run_config=tune.RunConfig(
                name=TUNE,
                storage_path=str(out),
                failure_config=tune.FailureConfig(max_failures=0),
                verbose=1,
            ),
        )
    results = tuner.fit()
    outcomes = [results[k] for k in range(len(results))]
    return [f"{r.path}: {r.error}" for r in outcomes if r.error is not None]


def sweep(
    cfg: SweepConfig, out: Path, *, address: str | None = None, resume: bool = False
) -> tuple[Path, list[str]]:
    """The whole sweep (module docstring); the report's path and the errored trials."""
    import ray

    out = out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    saved = out / CONFIG_FILE
    if resume and saved.is_file() and _saved_config(saved) != cfg.to_dict():
        raise ValueError(f"--resume: {saved} is another sweep's config than this one")
    saved.write_text(json.dumps(cfg.to_dict(), indent=2))
    trials = cfg.trials()
    start = time.perf_counter()
    _start_ray(cfg, address)
    try:
        errors = run_tune(cfg, trials, out, resume=resume)
    finally:
        ray.shutdown()
    report = write_sweep_report(cfg, trials, out, wall_s=time.perf_counter() - start)
    return report, errors


def _saved_config(saved: Path) -> dict[str, Any]:
    """A sweep's saved config as this version reads it (a field added since, at its default,
    is the same config); as written when this version cannot read it."""
    written: dict[str, Any] = json.loads(saved.read_text())
    try:
        return SweepConfig.from_mapping(written, source=str(saved)).to_dict()
    except ValueError:
        return written


def _analytic_records(cfg: SweepConfig, out: Path) -> list[dict[str, Any]]:
    from envs.scenarios import load_suite
    from training.experiments.evaluate import run_episodes

    if not cfg.analytic:
        return []
    suite = load_suite(CONFIG_DIR / cfg.evaluation.suite)
    jobs = cfg.evaluation.episodes_to_walk(suite, list(cfg.analytic))
    evaluation = out / EVALUATION
    evaluation.mkdir(exist_ok=True)
    records = run_episodes(
        jobs, evaluation / "episodes.jsonl", config_dir=CONFIG_DIR, workers=cfg.jobs
    )
    return [{**r, "arm": r["mode"]} for r in records]


def write_sweep_report(cfg: SweepConfig, trials: list[Trial], out: Path, *, wall_s: float) -> Path:
    """The comparison report of every finished trial, the sweep table and ``sweep.png``."""
    from training.experiments.compare_report import write_report
    from training.experiments.evaluate import read_records
    from training.rl.run_files import run_finished

    records = _analytic_records(cfg, out)
    runs: dict[str, list[Path]] = {}
    rows: dict[str, dict[str, Any]] = {}
    for trial in trials:
        directory = run_directory(out, trial.arm, trial.seed)
        row = rows.setdefault(
            trial.arm,
            {"arm": trial.arm, "mode": trial.mode, "values": trial.values, "runs": []},
        )
        if not run_finished(directory):
            continue
        trial_records = read_records(directory / TRIAL_EVALUATION)
        if not trial_records:
            continue
        runs.setdefault(trial.arm, []).append(directory)
        records += [{**r, "arm": trial.arm} for r in trial_records]
        row["runs"].append({"seed": trial.seed, **trial_metrics(directory, trial_records)})
    finished = [arm for arm in rows if arm in runs]
    if not finished:
        raise ValueError(f"no trial of the sweep in {out} has finished: nothing to report")
    report = write_report(
        cfg.compare_config(finished), out, records, runs, wall_s=wall_s, title="Sweep"
    )
    table = [rows[arm] for arm in finished]
    table.sort(key=lambda r: -_mean([run[SCORE] for run in r["runs"]]))
    (out / RESULTS_FILE).write_text(json.dumps(table, indent=2))
    sweep_figure(cfg, table, out / "sweep.png")
    text = report.read_text() + "\n" + sweep_table(cfg, table, len(trials), len(records))
    report.write_text(text)
    return report


def _mean(values: list[float]) -> float:
    finite = [v for v in values if not math.isnan(v)]
    return float(np.mean(finite)) if finite else -math.inf


def _value_text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return json.dumps(value) if not isinstance(value, str) else value


def sweep_table(cfg: SweepConfig, table: list[dict[str, Any]], trials: int, episodes: int) -> str:
    """``## Swept values against the validation score``: one row per arm, best first."""
    paths = list(cfg.parameters)
    header = ["arm", "mode", *(f"`{p}`" for p in paths), "seeds", "validation score (0-2)"]
    header += ["per seed", "evaluation task score (0-1)", "evaluation falls"]
    lines = [
        "## Swept values against the validation score",
        "",
        f"{sum(len(r['runs']) for r in table)} of {trials} trials finished. Validation "
        "score: each run's best on the validation suite during training (mean(stood) + "
        "mean(steps on plan / planned), seeds 5000+), mean ± std over the seeds; the "
        "evaluation task score is the report's, over the evaluation suite above. Best "
        "first. ![swept values](sweep.png)",
        "",
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
    ]
    for row in table:
        scores = np.asarray([run[SCORE] for run in row["runs"]], dtype=float)
        spread = float(scores.std(ddof=1)) if scores.size > 1 else 0.0
        cells = [row["arm"], row["mode"], *(_value_text(row["values"][p]) for p in paths)]
        cells += [
            " ".join(str(run["seed"]) for run in row["runs"]),
            f"{scores.mean():.3f} ± {spread:.3f}",
            " ".join(f"{s:.3f}" for s in scores),
            f"{np.mean([run['task_score'] for run in row['runs']]):.3f}",
            f"{np.mean([run['fall_rate'] for run in row['runs']]):.0%}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def sweep_figure(cfg: SweepConfig, table: list[dict[str, Any]], path: Path) -> None:
    """Validation score against each swept value: a point per run, a colour per mode."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from training.common.display import mode_colour, save_figure

    paths = list(cfg.parameters)
    figure = Figure(figsize=(4.5 * len(paths), 3.6), constrained_layout=True)
    axes = np.atleast_1d(figure.subplots(1, len(paths)))
    for axis, name in zip(axes, paths, strict=True):
        parameter = cfg.parameters[name]
        values = [row["values"][name] for row in table]
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
        labels = sorted({_value_text(v) for v in values})
        labelled: set[str] = set()
        for row, value in zip(table, values, strict=True):
            x = float(value) if numeric else labels.index(_value_text(value))
            for run in row["runs"]:
                label = row["mode"] if row["mode"] not in labelled else None
                labelled.add(row["mode"])
                axis.plot(x, run[SCORE], "o", color=mode_colour(row["mode"]), label=label)
        if not numeric:
            axis.set_xticks(range(len(labels)), labels)
        elif parameter.loguniform is not None:
            axis.set_xscale("log")
        axis.set(xlabel=name, ylabel="best validation score (0-2)")
        axis.grid(alpha=0.3)
        axis.legend()
    save_figure(figure, path)


# --------------------------------------------------------------------------- the command
