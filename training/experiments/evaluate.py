"""``biped evaluate``: a scenario suite walked in one or more modes, aggregated per scenario.

Every (mode, scenario, seed) episode is graded by ``envs.episode.run_episode`` and appended
to ``OUT/episodes.jsonl`` the moment it ends, with the run's configuration and suite saved
beside it first: an interrupted evaluation loses nothing it had finished, and ``--resume``
runs only what is missing, and refuses (naming the setting and both values) when the config
dir, ``--ideal-sensors``, ``--seconds``, the robot the config dir resolves to or a scenario's
definition differ from what ``OUT/config.json`` and ``OUT/suite.yaml`` saved (its episodes
would not be one evaluation's). A model contender is stored as ``model:<model dir>`` relative to
the directory of ``episodes.jsonl`` (``training/common/paths.py``), so an evaluation resumes, and
its records name the same models, from a copy of it at another path. Episodes run in
``--jobs`` worker processes (2 on a 2-core laptop); the result does not depend on the
number of jobs (each episode is seeded by its scenario's seed alone). A worker that dies
(killed, out of memory) loses no finished episode: the ones it interrupted are run again,
each alone, and one whose worker dies there too is reported, not recorded
(``training/common/worker_pool.py``); ``--resume`` retries it.

Aggregates per scenario and mode: fall rate, and mean ± std over episodes of the steps
taken and the steps on plan (``envs/grading.py``), torso tilt RMS, R_n tilt error and the
paper's double-support figures (mutual force along l, twist about l, moment about n,
rocking, slip).

An episode whose simulation diverged (MuJoCo flagged a bad ``qpos``/``qvel``/``qacc``:
``envs.physics.PhysicsStage.diverged``) ends there and is recorded as such
(``"physics_diverged": true`` in its record, the figures of the ticks before); it is an
outcome of its own: the aggregate counts it in ``physics_diverged`` and leaves it out of the
fall rate and of the figures' means (it neither fell nor stood), and the table shows a
``diverged`` column when any episode did. The evaluation goes on.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from envs.episode import RunConfig, run_episode
from envs.resources import CONFIG_DIR
from envs.scenarios import Level, Scenario, Suite, dump_suite, load_suite
from training.common.args import analytic_mode
from training.common.paths import loaded_path, stored_config_dir, stored_path
from training.common.progress import Progress
from training.common.provenance import provenance
from training.common.worker_pool import Outcome, survive_worker_deaths
from training.experiments.aggregate import DEFAULT_METRIC, aggregate, plot
from training.experiments.contenders import (
    MODEL_PREFIX,
    contender_label,
    loaded_contender,
    model_contender,
    stored_contender,
)
from training.experiments.paired_modes import paired_rows, scenario_pairs
from training.rl.policy import model_directory

DEFAULT_SUITE = CONFIG_DIR / "scenarios" / "suite.yaml"


def episode_list(
    suite: Suite,
    modes: Sequence[str],
    only: Sequence[str] | None,
    episodes: int | None,
    *,
    episodes_by_level: Mapping[Level, int] | None = None,
) -> list[tuple[str, Scenario, int]]:
    """Every (mode, scenario, seed) to run, in a fixed order: ``episodes`` seeds a scenario
    (None: the scenario's own count), or ``episodes_by_level[level]`` at the levels it names."""
    names = {s.name for s in suite.scenarios}
    unknown = sorted(set(only or ()) - names)
    if unknown:
        raise ValueError(f"--only names unknown scenarios {unknown}; the suite has {sorted(names)}")
    jobs = []
    for scenario in suite.scenarios:
        if only and scenario.name not in only:
            continue
        count = episodes if episodes is not None else scenario.episodes
        count = (episodes_by_level or {}).get(scenario.level, count)
        seeds = [scenario.first_seed + i for i in range(count)]
        jobs += [(mode, scenario, seed) for mode in modes for seed in seeds]
    return jobs


_POLICIES: dict[str, Any] = {}  # per worker process: a loaded policy and its env, by path


def _policy_record(
    contender: str, stored: str, config_dir: str, ideal: bool, scenario: Scenario, seed: int
) -> dict[str, Any]:
    from envs.walk_env import BipedWalkEnv
    from training.rl.policy import SavedPolicy, policy_episode

    path = contender.removeprefix(MODEL_PREFIX)
    if path not in _POLICIES:
        policy = SavedPolicy(path)
        fields: dict[str, Any] = {
            **policy.env_fields,
            "mode": policy.mode,
            "config_dir": config_dir,
            "ideal_sensors": ideal,
            "disturbances": None,
            "episode_figures": True,
        }
        _POLICIES[path] = (policy, BipedWalkEnv(**fields))
    policy, env = _POLICIES[path]
    record = policy_episode(env, policy, scenario, seed)
    record["mode"] = contender_label(contender, policy.mode, policy.timesteps)
    record["model"] = stored.removeprefix(MODEL_PREFIX)
    record["checkpoint"] = Path(path).name  # best, final, checkpoint or a model dir's name
    record["checkpoint_steps"] = policy.timesteps
    return record


Job = tuple[str, str, str, bool, float | None, str, dict[str, Any], int]


def _run_one(job: Job) -> dict[str, Any]:
    mode, stored, config_dir, ideal, seconds, _, scenario_data, seed = job
    scenario = Scenario.from_mapping(scenario_data)
    if mode.startswith(MODEL_PREFIX):
        record = _policy_record(mode, stored, config_dir, ideal, scenario, seed)
    else:
        run = RunConfig.load(config_dir, ideal_sensors=ideal)
        report = run_episode(run, analytic_mode(mode), seed, scenario, seconds=seconds)
        record = report.to_dict()
    record["contender"] = stored
    record.pop("phases")
    record.update(record.pop("quality"))
    return record


def episode_key(record: dict[str, Any], base: Path) -> tuple[str, str, int]:
    """(stored contender, scenario, seed) of a record in ``base``; a record written with an
    absolute model path (before paths were stored relative) means the same model."""
    contender = str(record.get("contender", record["mode"]))
    stored = stored_contender(loaded_contender(contender, base), base)
    return (stored, str(record["scenario"]), int(record["seed"]))


def read_records(path: Path) -> list[dict[str, Any]]:
    """Episode records of a (possibly interrupted) run; a torn last line is ignored."""
    if not path.exists():
        return []
    records = []
    for line in path.read_text().splitlines():
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            continue
    return records


@dataclass(frozen=True)
class Evaluation:
    """What :func:`evaluate_suite` saved in ``out`` and what its tables show."""

    out: Path
    rows: list[dict[str, Any]]  # the aggregate (``aggregate.json``)
    paired: dict[str, list[dict[str, Any]]]  # analytic modes against paper, by level
    against: list[dict[str, Any]]  # each scenario against ``pair_with``'s same seeds
    source: dict[str, Any]  # provenance of the config dir
    saved: list[str]  # the files written in ``out``


def evaluate_suite(
    *,
    suite_file: Path,
    modes: Sequence[str],
    models: Sequence[Path] = (),
    only: Sequence[str] | None = None,
    episodes: int | None = None,
    episodes_by_level: Mapping[Level, int] | None = None,
    seconds: float | None = None,
    config_dir: Path = CONFIG_DIR,
    ideal_sensors: bool = False,
    jobs: int = 2,
    out: Path | None = None,
    resume: bool = False,
    pair_with: str | None = None,
    plot_file: Path | None = None,
    metric: str | None = None,
    arguments: dict[str, Any] | None = None,
) -> Evaluation:
    """``biped evaluate``'s job: the suite's episodes for every contender (module doc),
    appended to ``out/episodes.jsonl`` as they end, then aggregated and paired.

    Parameters
    ----------
    suite_file : Path
        The scenario suite (``configs/scenarios/*.yaml``).
    modes, models : sequence of str, sequence of Path
        The analytic modes; the trained policies (run or model directories).
    only, episodes, seconds : sequence of str, int, float, optional
        Scenario names to run (all: None), episodes per scenario (each scenario's own:
        None), the walk's length (the whole plan: None).
    episodes_by_level : mapping of level to int, optional
        Episodes per scenario at the levels named, over ``episodes`` (an experiment's
        ``evaluation.episodes_by_level``: its report's rows walked again).
    config_dir, ideal_sensors : Path, bool
        The robot's configs; every sensor error off.
    jobs : int
        Worker processes.
    out, resume : Path, bool
        The output directory (``runs/evaluate-<time>``: None); continue it.
    pair_with : str, optional
        Also pair every scenario with this one's episodes of the same seeds.
    plot_file, metric : Path, str, optional
        A bar chart of the aggregate, with ``metric`` above the fall rate.
    arguments : dict, optional
        The command's arguments, saved in ``config.json`` (paths relative to ``out``).

    Raises
    ------
    ValueError
        Naming the option at fault, before any episode runs.
    """
    suite = load_suite(suite_file)
    if pair_with is not None:
        suite.scenario(pair_with)  # --pair-with a name the suite lacks: named, before work
    contenders: list[str] = list(modes) + [model_contender(m) for m in models]
    if models and seconds is not None:
        raise ValueError("--seconds shortens analytic walks only; a policy walks the whole plan")
    todo = episode_list(suite, contenders, only, episodes, episodes_by_level=episodes_by_level)
    if jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {jobs}")
    if episodes is not None and episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {episodes}")
    if metric is not None and plot_file is None:
        raise ValueError("--metric chooses the figure of --plot FILE: give --plot too")
    run_config = RunConfig.load(config_dir)  # fail on a bad config before any work starts
    source = provenance(config_dir)
    out = out or Path("runs") / time.strftime("evaluate-%Y%m%d-%H%M%S")
    results = out / "episodes.jsonl"
    if results.exists() and not resume:
        raise ValueError(f"{results} exists: pass --resume to continue it, or another --out")
    settings = episode_settings(config_dir, ideal_sensors, seconds, run_config, out)
    if results.exists():
        check_resume(out, settings, suite)
    out.mkdir(parents=True, exist_ok=True)
    (out / SUITE_FILE).write_text(dump_suite(suite))
    (out / CONFIG_FILE).write_text(
        json.dumps(
            {
                "provenance": stored_config_dir(source, out),
                "settings": settings,
                "run": run_config.to_dict(),
                "args": _stored_args(arguments or {}, out),
            },
            indent=2,
            default=str,
        )
    )
    for model in models:
        _note_robot_differences(Path(model), config_dir)
    run_episodes(
        todo,
        results,
        config_dir=config_dir,
        ideal_sensors=ideal_sensors,
        seconds=seconds,
        workers=jobs,
    )
    records = read_records(results)
    rows = aggregate(records)
    (out / "aggregate.json").write_text(json.dumps(rows, indent=2))
    saved = ["episodes.jsonl", "aggregate.json", CONFIG_FILE, SUITE_FILE]
    paired = _paired(records, suite, list(modes))
    if paired:
        (out / "paired.json").write_text(json.dumps(paired, indent=2))
        saved.append("paired.json")
    against: list[dict[str, Any]] = []
    if pair_with is not None:
        names = list(dict.fromkeys(str(r.get("contender", r["mode"])) for r in records))
        against = scenario_pairs(records, baseline=pair_with, contenders=names)
        (out / "paired_scenarios.json").write_text(json.dumps(against, indent=2))
        saved.append("paired_scenarios.json")
    if plot_file is not None:
        plot(rows, plot_file, metric or DEFAULT_METRIC)
    return Evaluation(
        out=out, rows=rows, paired=paired, against=against, source=source, saved=saved
    )


def _paired(
    records: Sequence[dict[str, Any]], suite: Suite, modes: Sequence[str]
) -> dict[str, list[dict[str, Any]]]:
    """Every other analytic mode against the reference (``paper`` where walked, else the
    first), paired by level (``training/experiments/paired_modes.py``); none for a single mode
    (trained runs are compared by level in ``biped compare``)."""
    if len(modes) < 2:
        return {}
    reference = "paper" if "paper" in modes else modes[0]
    levels = {scenario.name: scenario.level for scenario in suite.scenarios}
    return {
        contender: paired_rows(
            records,
            levels,
            reference=reference,
            contender=contender,
            rng=np.random.default_rng(0),
        )
        for contender in modes
        if contender != reference
    }


CONFIG_FILE = "config.json"
SUITE_FILE = "suite.yaml"


def episode_settings(
    config_dir: Path, ideal_sensors: bool, seconds: float | None, run_config: RunConfig, out: Path
) -> dict[str, Any]:
    """What every episode of an evaluation depends on besides its (contender, scenario,
    seed), as ``OUT/config.json`` saves it: the config dir (stored relative to ``out``), the
    sensors' errors on or off, the walk's length, and the robot the dir resolves to (its
    files may change under the same name)."""
    return {
        "config_dir": stored_path(config_dir, out),
        "ideal_sensors": bool(ideal_sensors),
        "seconds": seconds,
        "run": json.loads(json.dumps(run_config.to_dict(), default=str)),
    }


def check_resume(out: Path, settings: dict[str, Any], suite: Suite) -> None:
    """A ``ValueError`` naming every setting (``--config-dir``, ``--ideal-sensors``,
    ``--seconds``, a field of the robot configuration, a scenario's definition) in which
    this invocation differs from the evaluation saved in ``out``: its episodes would not be
    episodes of one evaluation."""
    from training.rl.run_card import robot_differences

    config_file = out / CONFIG_FILE
    if not config_file.is_file():
        raise ValueError(
            f"--resume: {out} has episodes but no {CONFIG_FILE}: what they ran with is "
            "unknown; use another --out"
        )
    saved = json.loads(config_file.read_text())
    had = saved.get("settings") or _settings_before_they_were_saved(saved)
    differences = []
    for field in ("config_dir", "ideal_sensors", "seconds"):
        if field not in had:
            continue
        was, now = had[field], settings[field]
        if field == "config_dir":
            was, now = str(loaded_path(was, out)), str(loaded_path(now, out))
        if was != now:
            option = "--" + field.replace("_", "-")
            differences.append(f"{field} ({option}): saved {was!r}, now {now!r}")
    differences += [
        f"run.{difference} (the config dir's files)"
        for difference in robot_differences(had.get("run", settings["run"]), settings["run"])
    ]
    saved_suite = out / SUITE_FILE
    if saved_suite.is_file():
        before = {s.name: s.to_dict() for s in load_suite(saved_suite).scenarios}
        for scenario in suite.scenarios:
            if scenario.name in before and before[scenario.name] != scenario.to_dict():
                differences.append(f"suite scenario {scenario.name!r}: its definition changed")
    if differences:
        raise ValueError(
            f"--resume into {out}: settings differ from the saved evaluation's "
            f"({config_file}): " + "; ".join(differences) + ". Resume with the saved "
            "settings, or give another --out"
        )


def _settings_before_they_were_saved(saved: dict[str, Any]) -> dict[str, Any]:
    """The settings of a ``config.json`` written before ``settings`` was (``args`` and
    ``run``); its config dir only when absolute (a relative one was the cwd's, unknown)."""
    args = saved.get("args", {})
    had: dict[str, Any] = {"ideal_sensors": bool(args.get("ideal_sensors", False))}
    had["seconds"] = args.get("seconds")
    if "run" in saved:
        had["run"] = saved["run"]
    if args.get("config_dir") and Path(args["config_dir"]).is_absolute():
        had["config_dir"] = args["config_dir"]
    return had


def _stored_args(args: dict[str, Any], out: Path) -> dict[str, Any]:
    """The command's arguments with their paths relative to ``out``
    (``training/common/paths.py``)."""

    def stored(value: Any) -> Any:
        if isinstance(value, Path):
            return stored_path(value, out)
        if isinstance(value, list):
            return [stored(item) for item in value]
        return value

    return {key: stored(value) for key, value in args.items()}


def _note_robot_differences(model: Path, config_dir: Path, shown: int = 6) -> None:
    from training.rl.policy import trained_robot_differences

    differences = trained_robot_differences(model_directory(model), config_dir)
    if differences:
        listed = "; ".join(differences[:shown]) + (" ..." if len(differences) > shown else "")
        print(
            f"note: {model} was trained on a robot configured otherwise than {config_dir} "
            f"({len(differences)} field(s), trained -> here): {listed}"
        )


def run_episodes(
    jobs: Sequence[tuple[str, Scenario, int]],
    results: Path,
    *,
    config_dir: Path,
    ideal_sensors: bool = False,
    seconds: float | None = None,
    workers: int = 2,
) -> list[dict[str, Any]]:
    """Run the (contender, scenario, seed) episodes not yet in ``results`` (jsonl), appending
    each record as it ends; returns every record in ``results``. The library side of
    ``biped evaluate`` (``biped compare`` calls it too). Records hold the contender in its
    stored form (:func:`stored_contender`, relative to ``results``' directory)."""
    base = results.parent
    done = {episode_key(r, base) for r in read_records(results)}
    todo: list[Job] = [
        (
            mode,
            stored,
            str(config_dir),
            ideal_sensors,
            seconds,
            scenario.name,
            scenario.to_dict(),
            seed,
        )
        for mode, scenario, seed in jobs
        if ((stored := stored_contender(mode, base)), scenario.name, seed) not in done
    ]
    print(f"{len(jobs)} episodes, {len(jobs) - len(todo)} already done, writing {results}")
    progress = Progress("episodes", len(todo))
    lost: list[str] = []
    _end_torn_line(results)
    with results.open("a") as sink:
        if workers == 1:
            _write_all(map(_run_one, todo), sink, progress)
        else:
            outcomes = survive_worker_deaths(_run_one, todo, workers)
            _write_all(_finished(outcomes, lost), sink, progress)
    progress.close()
    if lost:
        print(f"{len(lost)} episode(s) not recorded (run again with --resume to retry):")
        for line in lost:
            print(f"  {line}")
    return read_records(results)


def _end_torn_line(results: Path) -> None:
    """A record cut by a kill is its own (unread) line: the next one starts on a new line,
    not glued to it and lost with it."""
    if not results.is_file() or results.stat().st_size == 0:
        return
    with results.open("rb") as handle:
        handle.seek(-1, os.SEEK_END)
        torn = handle.read(1) != b"\n"
    if torn:
        with results.open("a") as sink:
            sink.write("\n")


def _finished(
    outcomes: Iterable[Outcome[Job, dict[str, Any]]], lost: list[str]
) -> Iterator[dict[str, Any]]:
    """The finished episodes' records; a lost one (``training/common/worker_pool.py``) named in
    ``lost``."""
    for outcome in outcomes:
        if outcome.result is None:
            contender, _, _, _, _, scenario, _, seed = outcome.job
            lost.append(f"{contender} on {scenario}, seed {seed}: {outcome.lost}")
            continue
        yield outcome.result


def _write_all(records: Iterable[dict[str, Any]], sink: TextIO, progress: Progress) -> None:
    """Append each finished episode's record to ``sink`` at once (nothing lost if killed)."""
    for count, record in enumerate(records, start=1):
        sink.write(json.dumps(record) + "\n")
        sink.flush()
        progress.update(count)
