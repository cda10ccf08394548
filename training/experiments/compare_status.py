"""``biped compare --status``: where an experiment stands, read from its files alone.

An experiment of 15 runs x 3M steps lasts days across sessions; this says, without training
or walking anything, which runs are finished, how far an unfinished one got (its last
checkpoint, what a resume continues from, and the steps trained since, lost if it is
stopped now), each run's validations (falls of the validation episodes at each), and what is
left at the rate the runs so far kept (their steps over their wall time, validations
included; each arm at its own, an arm not yet begun at every run's).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from training.experiments.compare import (
    CONFIGS,
    EXPERIMENT_FILE,
    recorded_episodes,
    run_directory,
    training_order,
)
from training.experiments.compare_config import ArmConfig, CompareConfig
from training.rl.run_files import (
    CHECKPOINT,
    FINAL,
    STATE_FILE,
    complete_checkpoint,
    read_metrics,
    read_validation,
    run_finished,
)


@dataclass(frozen=True)
class RunStatus:
    """One arm x seed: ``saved`` steps a resume keeps (all of them once finished),
    ``trained`` the steps its metrics reached, ``validations`` (steps, fall rate) pairs over
    ``validation_episodes`` episodes each (0: none configured)."""

    name: str
    arm: str
    validation_episodes: int
    finished: bool
    saved: int
    trained: int
    wall_s: float
    validations: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class ExperimentStatus:
    budget: int  # steps a run
    runs: tuple[RunStatus, ...]
    evaluated_episodes: int
    evaluation_episodes: int | None = None  # the evaluation's whole count (None: unknown)

    @property
    def steps_left(self) -> int:
        return sum(self.budget - (self.budget if r.finished else r.saved) for r in self.runs)

    def steps_per_s(self, arm: str | None = None) -> float | None:
        """Steps over wall time (validations included) of the runs of ``arm`` begun so far
        (None: of every run begun); None before any."""
        runs = [r for r in self.runs if arm is None or r.arm == arm]
        steps = sum(r.trained for r in runs)
        wall = sum(r.wall_s for r in runs)
        return steps / wall if wall > 0 and steps > 0 else None

    @property
    def seconds_left(self) -> float | None:
        """The training left, each run at its arm's rate so far (an arm not yet begun at
        every run's); None before any run has begun."""
        pooled = self.steps_per_s()
        if pooled is None:
            return None
        total = 0.0
        for run in self.runs:
            if not run.finished:
                total += (self.budget - run.saved) / (self.steps_per_s(run.arm) or pooled)
        return total


def experiment_status(out: Path) -> ExperimentStatus:
    """The status of the experiment in ``out`` (a ``ValueError`` if it holds none)."""
    saved_file = out / EXPERIMENT_FILE
    if not saved_file.is_file():
        raise ValueError(f"{out}: no {EXPERIMENT_FILE}, not an experiment (nothing to report)")
    cfg = CompareConfig.from_mapping(json.loads(saved_file.read_text()), source=str(saved_file))
    configs = out / CONFIGS
    runs = []
    counts = {arm.name: _validation_count(cfg, arm, configs) for arm in cfg.arms}
    for arm, seed in training_order(cfg):
        directory = run_directory(out, arm.name, seed)
        runs.append(_run_status(directory, arm.name, cfg.timesteps, counts[arm.name]))
    return ExperimentStatus(
        budget=cfg.timesteps,
        runs=tuple(runs),
        evaluated_episodes=recorded_episodes(out),
        evaluation_episodes=_evaluation_count(cfg, configs, len(runs)),
    )


def _evaluation_count(cfg: CompareConfig, configs: Path, runs: int) -> int | None:
    """Episodes the evaluation walks: every analytic mode and trained run on the suite of
    the experiment's own configs (None before they are copied)."""
    from envs.scenarios import load_suite

    if not configs.is_dir():
        return None
    contenders = [*cfg.analytic, *(f"run {i}" for i in range(runs))]
    return len(
        cfg.evaluation.episodes_to_walk(load_suite(configs / cfg.evaluation.suite), contenders)
    )


def _run_status(directory: Path, arm: str, budget: int, validation_episodes: int) -> RunStatus:
    finished = run_finished(directory)
    # final/ saved but its card not finished: a resume finishes it without learning
    state_dir = directory / (FINAL if complete_checkpoint(directory / FINAL) else CHECKPOINT)
    saved = 0
    if complete_checkpoint(state_dir):
        saved = int(json.loads((state_dir / STATE_FILE).read_text())["timesteps"])
    metrics = read_metrics(directory)
    last = metrics[-1] if metrics else {"timesteps": 0.0, "wall_s": 0.0}
    return RunStatus(
        name=directory.name,
        arm=arm,
        validation_episodes=validation_episodes,
        finished=finished,
        saved=budget if finished else saved,
        trained=int(last["timesteps"]),
        wall_s=float(last["wall_s"]),
        validations=tuple(
            (int(row["timesteps"]), row["fall_rate"]) for row in read_validation(directory)
        ),
    )


def _validation_count(cfg: CompareConfig, arm: ArmConfig, configs: Path) -> int:
    """Episodes of the arm's validation, from the experiment's own configs (0 before they
    are copied)."""
    from training.rl.callbacks import validation_episodes

    return len(validation_episodes(cfg.train_config(arm, configs))) if configs.is_dir() else 0


def format_status(status: ExperimentStatus) -> str:
    """The status as a table and a line of what is left."""
    lines = ["| run | state | validation falls (at steps) |", "|---|---|---|"]
    for run in status.runs:
        if run.finished:
            state = "finished"
        elif run.trained == 0 and run.saved == 0:
            state = "not begun"
        elif run.saved == 0:
            state = f"no checkpoint yet (trained to {_steps(run.trained)}; a resume restarts it)"
        elif run.saved >= status.budget:
            state = "trained, not yet marked finished (a resume finishes it)"
        else:
            state = f"checkpoint {_steps(run.saved)} of {_steps(status.budget)}"
            if run.trained > run.saved:
                state += f" (trained to {_steps(run.trained)})"
        episodes = run.validation_episodes
        shown = [
            f"{round(rate * episodes)}/{episodes} @ {_steps(steps)}"
            if episodes
            else f"{rate:.0%} @ {_steps(steps)}"
            for steps, rate in run.validations
        ]
        lines.append(f"| {run.name} | {state} | {', '.join(shown) or '-'} |")
    done = sum(r.finished for r in status.runs)
    left = f"{done} of {len(status.runs)} runs finished; {_steps(status.steps_left)} steps left"
    seconds = status.seconds_left
    if seconds is not None and status.steps_left:
        rates = {r.arm: status.steps_per_s(r.arm) for r in status.runs}
        known = ", ".join(f"{arm} {rate:.0f}" for arm, rate in rates.items() if rate)
        left += f", about {seconds / 3600:.1f} h at the steps/s of the runs begun ({known})"
    of = "" if status.evaluation_episodes is None else f" of {status.evaluation_episodes}"
    lines += ["", left + f"; evaluation: {status.evaluated_episodes}{of} episodes recorded"]
    return "\n".join(lines)


def _steps(count: int) -> str:
    if count >= 1_000_000:
        return f"{count / 1e6:.2f}M"
    if count >= 1_000:
        return f"{count / 1e3:.0f}k"
    return str(count)
