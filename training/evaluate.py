"""``biped evaluate``: a scenario suite walked in one or more modes, aggregated per scenario.

Every (mode, scenario, seed) episode is graded by ``envs.episode.run_episode`` and appended
to ``OUT/episodes.jsonl`` the moment it ends, with the run's configuration and suite saved
beside it first: an interrupted evaluation loses nothing it had finished, and ``--resume``
runs only what is missing, and refuses (naming the setting and both values) when the config
dir, ``--ideal-sensors``, ``--seconds``, the robot the config dir resolves to or a scenario's
definition differ from what ``OUT/config.json`` and ``OUT/suite.yaml`` saved (its episodes
would not be one evaluation's). A model contender is stored as ``model:<model dir>`` relative to
the directory of ``episodes.jsonl`` (``training/paths.py``), so an evaluation resumes, and
its records name the same models, from a copy of it at another path. Episodes run in
``--jobs`` worker processes (2 on a 2-core laptop); the result does not depend on the
number of jobs (each episode is seeded by its scenario's seed alone). A worker that dies
(killed, out of memory) loses no finished episode: the ones it interrupted are run again,
each alone, and one whose worker dies there too is reported, not recorded
(``training/worker_pool.py``); ``--resume`` retries it.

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

import argparse
import json
import math
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from envs.episode import RunConfig, run_episode
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, Suite, dump_suite, load_suite
from training.args import positive_float, positive_int
from training.paired_modes import paired_rows, scenario_pairs
from training.paths import loaded_path, stored_config_dir, stored_path
from training.progress import Progress
from training.provenance import provenance, provenance_line
from training.report import print_table, save_figure, scenario_figure
from training.walk import ANALYTIC_MODES, MODES_NOT_YET
from training.worker_pool import Outcome, survive_worker_deaths

DEFAULT_SUITE = CONFIG_DIR / "scenarios" / "suite.yaml"

# figure of an episode record -> its label (with units) in tables and plots
FIGURES: dict[str, str] = {
    "steps_taken": "steps taken (landed with load, standing)",
    "steps_on_plan": "steps on plan (within touchdown_tolerance of the plan)",
    "tilt_rms_deg": "torso tilt RMS (deg)",
    "attitude_error_rms_deg": "R_n tilt error RMS (deg)",
    "mutual_force_l_rms": "mutual force along l, RMS (N)",
    "mutual_force_l_peak": "mutual force along l, peak (N)",
    "twist_l_rms": "twist about l, RMS (N·m)",
    "moment_n_rms": "moment about n, RMS (N·m)",
    "rocking_rms_deg": "foot rocking RMS (deg)",
    "slip_m": "slip (m)",
}
DEFAULT_METRIC = "mutual_force_l_rms"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mode",
        nargs="+",
        choices=ANALYTIC_MODES,
        default=["paper"],
        help=f"correction modes to compare; {MODES_NOT_YET}",
    )
    parser.add_argument(
        "--model",
        nargs="+",
        type=Path,
        default=None,
        help="trained policies (run or model directories, biped train's) evaluated beside "
        "the modes; a run directory's best/ model, else its final/",
    )
    parser.add_argument("--suite", type=Path, default=DEFAULT_SUITE, help="scenario suite file")
    parser.add_argument(
        "--only", nargs="*", default=None, help="scenario names to run (default: all)"
    )
    parser.add_argument(
        "--episodes",
        type=positive_int,
        default=None,
        help="episodes per scenario (default: each scenario's own)",
    )
    parser.add_argument(
        "--seconds",
        type=positive_float,
        default=None,
        help="walk only this long, s (default: the whole plan)",
    )
    parser.add_argument(
        "--config-dir", type=Path, default=CONFIG_DIR, help="directory of the YAML configs"
    )
    parser.add_argument("--ideal-sensors", action="store_true", help="all sensor errors off")
    parser.add_argument("--jobs", type=positive_int, default=2, help="worker processes")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: runs/evaluate-<time>)"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="skip episodes already in --out; refused when --config-dir, --ideal-sensors, "
        "--seconds, the config dir's files or a scenario differ from the saved ones",
    )
    parser.add_argument(
        "--pair-with",
        default=None,
        metavar="SCENARIO",
        help="also pair every scenario with this one's episodes of the same seeds, per "
        "contender (e.g. flat: each fault against the same walk without it)",
    )
    parser.add_argument("--json", action="store_true", help="print the aggregate as JSON")
    parser.add_argument(
        "--plot", type=Path, default=None, help="bar chart of the aggregate (png, svg, pdf)"
    )
    parser.add_argument(
        "--metric",
        choices=tuple(FIGURES),
        default=None,
        metavar="NAME",
        help=f"figure in the upper panel of --plot, above the fall rate: one of "
        f"{', '.join(FIGURES)} (default: {DEFAULT_METRIC})",
    )


def episode_list(
    suite: Suite, modes: Sequence[str], only: Sequence[str] | None, episodes: int | None
) -> list[tuple[str, Scenario, int]]:
    """Every (mode, scenario, seed) to run, in a fixed order."""
    names = {s.name for s in suite.scenarios}
    unknown = sorted(set(only or ()) - names)
    if unknown:
        raise ValueError(f"--only names unknown scenarios {unknown}; the suite has {sorted(names)}")
    jobs = []
    for scenario in suite.scenarios:
        if only and scenario.name not in only:
            continue
        count = episodes if episodes is not None else scenario.episodes
        seeds = [scenario.first_seed + i for i in range(count)]
        jobs += [(mode, scenario, seed) for mode in modes for seed in seeds]
    return jobs


MODEL_PREFIX = "model:"
_POLICIES: dict[str, Any] = {}  # per worker process: a loaded policy and its env, by path


def model_directory(directory: Path) -> Path:
    """The model directory ``--model`` means: a run directory's ``best/`` if it has one, else
    its ``final/``, else ``directory`` itself when it holds a ``model.zip``."""
    for candidate in (directory / "best", directory / "final", directory):
        if (candidate / "model.zip").is_file():
            return candidate.resolve()
    raise FileNotFoundError(f"--model: no model.zip in {directory} (nor best/, final/)")


def model_contender(directory: Path) -> str:
    """The ``--model`` contender of a run or model directory: ``model:<model dir>``
    (:func:`model_directory`, absolute; :func:`stored_contender` is its saved form)."""
    return MODEL_PREFIX + str(model_directory(directory))


def stored_contender(contender: str, base: Path) -> str:
    """A contender as records in the directory ``base`` hold it: a model's path relative to
    ``base`` (an analytic mode as it is)."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    return MODEL_PREFIX + stored_path(contender.removeprefix(MODEL_PREFIX), base)


def loaded_contender(contender: str, base: Path) -> str:
    """A stored contender of the directory ``base`` with its model path absolute."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    return MODEL_PREFIX + str(loaded_path(contender.removeprefix(MODEL_PREFIX), base))


def _policy_record(
    contender: str, stored: str, config_dir: str, ideal: bool, scenario: Scenario, seed: int
) -> dict[str, Any]:
    from envs.walk_env import BipedWalkEnv
    from training.policy import SavedPolicy, policy_episode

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


def contender_label(
    contender: str, policy_mode: str | None = None, timesteps: int | None = None
) -> str:
    """A contender's name in the tables: the mode, or ``<mode>:<run>@<steps>`` for a model
    (the step count its checkpoint was trained to, when its ``state.json`` says)."""
    if not contender.startswith(MODEL_PREFIX):
        return contender
    path = Path(contender.removeprefix(MODEL_PREFIX))
    run = path.parent.name if path.name in ("best", "final", "checkpoint") else path.name
    steps = "" if timesteps is None else f"@{timesteps:,}"
    return f"{policy_mode or 'policy'}:{run}{steps}"


Job = tuple[str, str, str, bool, float | None, str, dict[str, Any], int]


def _run_one(job: Job) -> dict[str, Any]:
    mode, stored, config_dir, ideal, seconds, _, scenario_data, seed = job
    scenario = Scenario.from_mapping(scenario_data)
    if mode.startswith(MODEL_PREFIX):
        record = _policy_record(mode, stored, config_dir, ideal, scenario, seed)
    else:
        run = RunConfig.load(config_dir, ideal_sensors=ideal)
        record = run_episode(run, mode, seed, scenario, seconds=seconds).to_dict()  # type: ignore[arg-type]
    record["contender"] = stored
    record.pop("phases")
    record.update(record.pop("quality"))
    return record


def _key(record: dict[str, Any], base: Path) -> tuple[str, str, int]:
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


def _mean_std(values: Iterable[float]) -> tuple[float, float]:
    array = np.asarray([v for v in values if v is not None and not math.isnan(v)], dtype=float)
    if array.size == 0:
        return math.nan, math.nan
    return float(array.mean()), float(array.std(ddof=1)) if array.size > 1 else 0.0


def physics_diverged(record: dict[str, Any]) -> bool:
    """Whether an episode record's simulation diverged (a record written before the field
    existed: no)."""
    return bool(record.get("physics_diverged", False))


def aggregate(records: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (scenario, mode): episodes, how many diverged, fall rate, mean and std of every
    figure; the fall rate and the figures over the episodes that did not diverge (module
    docstring; NaN when all did)."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault((record["scenario"], record["mode"]), []).append(record)
    rows = []
    for (scenario, mode), group in groups.items():
        graded = [r for r in group if not physics_diverged(r)]
        row: dict[str, Any] = {
            "scenario": scenario,
            "mode": mode,
            "episodes": len(group),
            "physics_diverged": len(group) - len(graded),
            "fall_rate": float(np.mean([r["fell"] for r in graded])) if graded else math.nan,
        }
        for figure in FIGURES:
            mean, std = _mean_std(r[figure] for r in graded)
            row[figure] = mean
            row[f"{figure}_std"] = std
        rows.append(row)
    return rows


def _table_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, str]]:
    def pm(row: dict[str, Any], name: str, digits: int) -> str:
        return f"{row[name]:.{digits}f} ± {row[name + '_std']:.{digits}f}"

    diverged = any(row.get("physics_diverged", 0) for row in rows)
    return [
        {
            "scenario": row["scenario"],
            "mode": row["mode"],
            "n": str(row["episodes"]),
            **({"diverged": str(row.get("physics_diverged", 0))} if diverged else {}),
            "falls": "n/a" if math.isnan(row["fall_rate"]) else f"{row['fall_rate']:.0%}",
            "steps taken": pm(row, "steps_taken", 1),
            "steps on plan": pm(row, "steps_on_plan", 1),
            "F_l mutual RMS N": pm(row, "mutual_force_l_rms", 1),
            "twist l N·m": pm(row, "twist_l_rms", 2),
            "M_n N·m": pm(row, "moment_n_rms", 2),
            "rocking °": pm(row, "rocking_rms_deg", 2),
            "slip mm": f"{1e3 * row['slip_m']:.1f}",
            "tilt RMS °": pm(row, "tilt_rms_deg", 2),
        }
        for row in rows
    ]


def plot(rows: Sequence[dict[str, Any]], path: Path, metric: str = DEFAULT_METRIC) -> None:
    """The aggregate as bars per scenario and mode: ``metric`` above, the fall rate below."""
    if metric not in FIGURES:
        raise ValueError(f"metric {metric!r} is not one of {list(FIGURES)}")
    save_figure(scenario_figure(rows, metric, FIGURES[metric]), path)


def run(args: argparse.Namespace) -> int:
    suite = load_suite(args.suite)
    if args.pair_with is not None:
        suite.scenario(args.pair_with)  # --pair-with a name the suite lacks: named, before work
    modes: list[str] = list(args.mode) + [model_contender(m) for m in args.model or ()]
    if args.model and args.seconds is not None:
        raise ValueError("--seconds shortens analytic walks only; a policy walks the whole plan")
    jobs = episode_list(suite, modes, args.only, args.episodes)
    if args.jobs < 1:
        raise ValueError(f"--jobs must be at least 1, got {args.jobs}")
    if args.episodes is not None and args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    if args.metric is not None and args.plot is None:
        raise ValueError("--metric chooses the figure of --plot FILE: give --plot too")
    metric = args.metric or DEFAULT_METRIC
    run_config = RunConfig.load(args.config_dir)  # fail on a bad config before any work starts
    source = provenance(args.config_dir)
    out: Path = args.out or Path("runs") / time.strftime("evaluate-%Y%m%d-%H%M%S")
    results = out / "episodes.jsonl"
    if results.exists() and not args.resume:
        raise ValueError(f"{results} exists: pass --resume to continue it, or another --out")
    settings = episode_settings(args.config_dir, args.ideal_sensors, args.seconds, run_config, out)
    if results.exists():
        check_resume(out, settings, suite)
    out.mkdir(parents=True, exist_ok=True)
    (out / "suite.yaml").write_text(dump_suite(suite))
    (out / "config.json").write_text(
        json.dumps(
            {
                "provenance": stored_config_dir(source, out),
                "settings": settings,
                "run": run_config.to_dict(),
                "args": _stored_args(vars(args), out),
            },
            indent=2,
            default=str,
        )
    )
    for model in args.model or ():
        _note_robot_differences(Path(model), args.config_dir)
    run_episodes(
        jobs,
        results,
        config_dir=args.config_dir,
        ideal_sensors=args.ideal_sensors,
        seconds=args.seconds,
        workers=args.jobs,
    )
    records = read_records(results)
    rows = aggregate(records)
    (out / "aggregate.json").write_text(json.dumps(rows, indent=2))
    paired = _paired(records, suite, list(args.mode))
    if paired:
        (out / "paired.json").write_text(json.dumps(paired, indent=2))
    against: list[dict[str, Any]] = []
    if args.pair_with is not None:
        contenders = list(dict.fromkeys(str(r.get("contender", r["mode"])) for r in records))
        against = scenario_pairs(records, baseline=args.pair_with, contenders=contenders)
        (out / "paired_scenarios.json").write_text(json.dumps(against, indent=2))
    if args.plot is not None:
        plot(rows, args.plot, metric)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print_table(f"biped evaluate: {args.suite.name}", _table_rows(rows))
    if against:
        shown = [{k: ("" if v is None else f"{v:+.1f}" if isinstance(v, float) else v)
                  for k, v in row.items()} for row in against]  # fmt: skip
        print_table(f"each scenario against {args.pair_with}, same seeds", shown)
    for contender, paired_table in paired.items():
        reference = args.mode[0] if "paper" not in args.mode else "paper"
        print_table(f"paired by level: {contender} against {reference}", paired_table)
    if args.seconds is not None:
        print(
            f"every walk shortened to its first {args.seconds:g} s (--seconds): steps planned "
            "in that time only"
        )
    print(provenance_line(source))
    saved = "episodes.jsonl, aggregate.json, config.json, suite.yaml" + (
        ", paired.json" if paired else ""
    )
    print(f"results: {out} ({saved})" + (f"; plot: {args.plot}" if args.plot else ""))
    return 0


def _paired(
    records: Sequence[dict[str, Any]], suite: Suite, modes: Sequence[str]
) -> dict[str, list[dict[str, Any]]]:
    """Every other analytic mode against the reference (``paper`` where walked, else the
    first), paired by level (``training/paired_modes.py``); none for a single mode (trained
    runs are compared by level in ``biped compare``)."""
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
    from training.run_card import robot_differences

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
    """The command's arguments with their paths relative to ``out`` (``training/paths.py``)."""

    def stored(value: Any) -> Any:
        if isinstance(value, Path):
            return stored_path(value, out)
        if isinstance(value, list):
            return [stored(item) for item in value]
        return value

    return {key: stored(value) for key, value in args.items()}


def _note_robot_differences(model: Path, config_dir: Path, shown: int = 6) -> None:
    from training.policy import trained_robot_differences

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
    done = {_key(r, base) for r in read_records(results)}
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


def _finished(
    outcomes: Iterable[Outcome[Job, dict[str, Any]]], lost: list[str]
) -> Iterator[dict[str, Any]]:
    """The finished episodes' records; a lost one (``training/worker_pool.py``) named in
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
