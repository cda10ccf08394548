"""The comparison's report: ``report.md``, ``report.json`` and its figures.

- per arm, over every evaluation episode: fall rate with its Wilson 95 % interval, steps on
  plan, the paper's double-support figures, torso tilt (mean ± std over episodes);
- per scenario: fall rate with its interval, steps on plan, mutual force along l;
- across seeds, as the field reports them (``training/common/intervals.py``, Agarwal et al.
  2021): the
  task score of each (run, scenario), ``(mean(stood) + mean(steps on plan / planned)) / 2``
  in [0, 1], aggregated by its interquartile mean with a stratified-bootstrap 95 % interval,
  and the probability that each arm improves on the reference (the paper's corrector);
  an analytic mode is one "run" per scenario;
- figures: learning curves (validation score and episode return against steps, one line
  per run, one colour per arm) and per-scenario bars (``training/common/display.py``'s colours);
- model selection against the evaluation, within each arm (:func:`selection_agreement`).

An episode whose simulation diverged is neither a fall nor a walk (``envs/grading.py``):
every table leaves it out (a paired figure, the pair it belongs to), and the report says
how many each contender had.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from training.common.display import MODE_COLOURS, mode_colour, save_figure, scenario_figure
from training.common.intervals import (
    binomial_ci,
    iqm,
    probability_of_improvement_ci,
    stratified_bootstrap_ci,
)
from training.experiments.compare_config import CompareConfig
from training.experiments.compare_levels import LEVEL_HEADER, LEVEL_ORDER, level_rows, run_key

SCORE = "task score"


def _task_scores(records: list[dict[str, Any]]) -> dict[str, float]:
    """Per scenario: ``(mean(stood) + mean(steps on plan / planned)) / 2``."""
    by_scenario: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        by_scenario.setdefault(record["scenario"], []).append(record)
    return {
        scenario: 0.5
        * (
            float(np.mean([not r["fell"] for r in group]))
            + float(np.mean([r["steps_on_plan"] / r["steps_planned"] for r in group]))
        )
        for scenario, group in by_scenario.items()
    }


def _seed_counts(cfg: CompareConfig) -> str:
    counts = [
        f"{n} a scenario at the {lv} level" for lv, n in cfg.evaluation.episodes_by_level.items()
    ]
    return "; seeds: " + ", ".join(counts) if counts else ""


def score_matrix(
    records: list[dict[str, Any]], scenarios: list[str], *, analytic: bool = False
) -> np.ndarray:
    """(runs, scenarios) task scores of one arm; a run is a trained model (or the mode).

    An analytic mode has no training seeds: its one run is repeated, which the stratified
    bootstrap resamples into itself (a fixed score per scenario: its interval has no width,
    and P(arm > mode) then varies with the arm's runs only). Its episode-to-episode spread
    is in the fall rates' Wilson intervals.
    """
    by_run: dict[str, list[dict[str, Any]]] = {}
    for record in records:
        by_run.setdefault(run_key(record), []).append(record)
    rows = []
    for run_records in by_run.values():
        scores = _task_scores(run_records)
        rows.append([scores[s] for s in scenarios])
    matrix = np.asarray(rows, dtype=float)
    return np.repeat(matrix, 2, axis=0) if analytic and matrix.shape[0] == 1 else matrix


def _fall_cell(records: list[dict[str, Any]]) -> str:
    falls = sum(bool(r["fell"]) for r in records)
    estimate = binomial_ci(falls, len(records))
    return f"{falls}/{len(records)} ({estimate.point:.0%}, {estimate.low:.0%}-{estimate.high:.0%})"


def _mean_std(records: list[dict[str, Any]], key: str, scale: float = 1.0) -> str:
    values = np.asarray([r[key] for r in records], dtype=float) * scale
    return f"{values.mean():.2f} ± {values.std(ddof=1) if values.size > 1 else 0.0:.2f}"


COLUMNS = (
    ("steps on plan", "steps_on_plan", 1.0),
    ("mutual F_l RMS, N", "mutual_force_l_rms", 1.0),
    ("twist l, N·m", "twist_l_rms", 1.0),
    ("M_n, N·m", "moment_n_rms", 1.0),
    ("rocking, °", "rocking_rms_deg", 1.0),
    ("slip, mm", "slip_m", 1e3),
    ("tilt RMS, °", "tilt_rms_deg", 1.0),
)


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def learning_curves(
    runs: dict[str, list[Path]], path: Path, baselines: dict[str, float] | None = None
) -> None:
    """Validation score and episode return against steps, a line per run, a colour per arm;
    the analytic modes' validation scores as dashed lines."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from training.rl.run_files import read_metrics

    figure = Figure(figsize=(10, 4), constrained_layout=True)
    score_axis, return_axis = figure.subplots(1, 2)
    for arm, directories in runs.items():
        colour = _arm_colour(arm)
        # an arm that varies a mode (hybrid_phase_ds) shares its colour: tell it by its line
        style = "o-" if arm in MODE_COLOURS else "s:"
        for k, directory in enumerate(directories):
            label = arm if k == 0 else None
            validation = _read_csv(directory / "validation.csv")
            if validation:
                score_axis.plot(
                    [r["timesteps"] for r in validation], [r["score"] for r in validation],
                    style, color=colour, alpha=0.8, label=label, markersize=3,
                )  # fmt: skip
            metrics = read_metrics(directory)
            if metrics:
                return_axis.plot(
                    [r["timesteps"] for r in metrics], [r["ep_rew_mean"] for r in metrics],
                    style, color=colour, alpha=0.8, label=label, markersize=3,
                )  # fmt: skip
    for mode, score in (baselines or {}).items():
        score_axis.axhline(score, color=mode_colour(mode), linestyle="--", label=mode)
    score_axis.set(xlabel="environment steps", ylabel="validation score (0-2)")
    score_axis.set_title("validation (seeds 5000+)")
    return_axis.set(xlabel="environment steps", ylabel="episode return (training)")
    return_axis.set_title("training episodes")
    for axis in (score_axis, return_axis):
        axis.grid(alpha=0.3)
        if axis.get_legend_handles_labels()[0]:
            axis.legend()
    save_figure(figure, path)


def scored_scenarios(by_arm: Mapping[str, list[dict[str, Any]]], scenarios: list[str]) -> list[str]:
    """The ``scenarios`` in which every run of every arm has a graded episode: a task
    score matrix needs each (run, scenario) cell (a run that diverged on all of a
    scenario's seeds, or an incomplete evaluation, would leave one empty)."""
    walked: dict[str, set[str]] = {}
    for records in by_arm.values():
        for record in records:
            walked.setdefault(run_key(record), set()).add(record["scenario"])
    return [s for s in scenarios if all(s in mine for mine in walked.values())]


def _score_header(reference: str) -> list[str]:
    return ["arm", "runs", f"IQM {SCORE} [95 %]", f"P(arm > {reference}) [95 %]"]


def _score_rows(
    cfg: CompareConfig,
    by_arm: dict[str, list[dict[str, Any]]],
    arms: list[str],
    scenarios: list[str],
    rng: np.random.Generator,
) -> tuple[list[list[str]], dict[str, Any]]:
    """The across-seeds table over ``scenarios`` (IQM of the task score with its
    stratified-bootstrap interval, P(arm > reference)) and its JSON summary."""
    analytic = set(cfg.analytic)
    scenarios = scored_scenarios(by_arm, scenarios)
    by_arm = {arm: [r for r in rs if r["scenario"] in scenarios] for arm, rs in by_arm.items()}
    reference = (
        score_matrix(by_arm[cfg.reference], scenarios, analytic=cfg.reference in analytic)
        if by_arm[cfg.reference]
        else None
    )
    rows, summary = [], {}
    for arm in arms:
        if not by_arm[arm]:
            continue
        matrix = score_matrix(by_arm[arm], scenarios, analytic=arm in analytic)
        runs_of_arm = len({run_key(r) for r in by_arm[arm]})
        if matrix.shape[0] < 2 or (reference is not None and reference.shape[0] < 2):
            summary[arm] = {"runs": runs_of_arm, "iqm": [iqm(matrix)] * 3}
            rows.append([arm, str(runs_of_arm), f"{iqm(matrix):.3f} (1 run: no interval)", "-"])
            continue
        estimate = stratified_bootstrap_ci(matrix, iqm, reps=cfg.evaluation.bootstrap_reps, rng=rng)
        entry: dict[str, Any] = {"runs": runs_of_arm, "iqm": list(estimate)}
        improvement = "-"
        if reference is not None and arm != cfg.reference:
            poi = probability_of_improvement_ci(
                matrix, reference, reps=cfg.evaluation.bootstrap_reps, rng=rng
            )
            entry["p_improvement"] = list(poi)
            improvement = f"{poi.point:.2f} [{poi.low:.2f}, {poi.high:.2f}]"
        summary[arm] = entry
        rows.append([
            arm, str(runs_of_arm),
            f"{estimate.point:.3f} [{estimate.low:.3f}, {estimate.high:.3f}]", improvement,
        ])  # fmt: skip
    return rows, summary


def _level_sections(
    cfg: CompareConfig,
    records: list[dict[str, Any]],
    by_arm: dict[str, list[dict[str, Any]]],
    arms: list[str],
    scenarios: list[str],
    levels: Mapping[str, str],
    rng: np.random.Generator,
    summary: dict[str, Any],
) -> list[str]:
    """The by-level answer (``training/experiments/compare_levels.py``): paired falls and mutual
    loading against the reference, then the task score's IQM and P(improvement) per level."""
    reps = cfg.evaluation.bootstrap_reps
    lines: list[str] = []
    for reference in (cfg.reference, *cfg.also_against):
        lines += [
            f"## By level: against {reference} on the same episodes",
            "",
            "Δ: per trained run, its figure minus the reference's on the same (scenario, seed) "
            "episodes; mutual F_l only over episodes in which both stood (a fall shortens the "
            "RMS window). Mean over runs, 95 % bootstrap interval over runs (with few runs it is "
            "narrow rather than wide: each run's Δ falls is listed beside it); negative = better.",
            "",
            _table(LEVEL_HEADER, level_rows(records, levels, arms, reference, reps=reps, rng=rng)),
            "",
        ]
    summary["levels"] = {}
    for level in LEVEL_ORDER:
        subset = [s for s in scenarios if levels.get(s) == level]
        scored = scored_scenarios(by_arm, subset)
        if not scored:
            continue
        rows, summary["levels"][level] = _score_rows(cfg, by_arm, arms, scored, rng)
        of = "" if len(scored) == len(subset) else f" of {len(subset)}, every run graded there"
        lines += [f"{SCORE} over the {level} scenarios ({len(scored)}{of}):", ""]
        lines += [_table(_score_header(cfg.reference), rows), ""]
    return lines


def selection_agreement(
    runs: dict[str, list[Path]],
    by_arm: dict[str, list[dict[str, Any]]],
    *,
    scenarios: Collection[str] | None = None,
) -> tuple[list[str], dict[str, Any]]:
    """Does model selection agree with the evaluation (issue 22, item 6)? Within an arm,
    selection decides which run ships (``biped ship``: the highest validation score of the
    runs' ``best/``), so the check is made there, like for like: each run's selected
    checkpoint, its validation score against its evaluation task score over ``scenarios``
    (the evaluation's scenarios at the validation's levels; every scenario when None);
    per arm, Kendall's τ over its runs (1: validation orders them as the evaluation does)
    and the evaluation rank of the run selection ships (1: the evaluation's best too; runs
    scoring the same as it rank with it). Of runs tied on validation the first in seed order
    ships, as ``biped ship`` takes the first given and ``runs/<arm>-*`` lists seeds 0-9 so."""
    from scipy.stats import kendalltau

    rows: list[dict[str, Any]] = []
    table: list[list[str]] = []
    for arm, directories in runs.items():
        for directory in directories:
            state = directory / "best" / "state.json"
            mine = [
                r
                for r in by_arm.get(arm, [])
                if Path(str(r.get("model", ""))).parent.name == directory.name
                and (scenarios is None or r["scenario"] in scenarios)
            ]
            if not state.is_file() or not mine:
                continue
            saved = json.loads(state.read_text())
            evaluated = float(np.mean(list(_task_scores(mine).values())))
            rows.append({"arm": arm, "run": directory.name, "validation": saved.get("score"),
                         "step": saved.get("timesteps"), "evaluation": evaluated})  # fmt: skip
            table.append([arm, directory.name, f"{saved.get('score', math.nan):.3f}",
                          f"{saved.get('timesteps', 0):,}", f"{evaluated:.3f}"])  # fmt: skip
    arms: dict[str, dict[str, Any]] = {}
    arm_table = []
    for arm in runs:
        mine = [r for r in rows if r["arm"] == arm]
        if len(mine) < 2:
            continue
        ships = max(mine, key=lambda r: r["validation"])  # ties: the first, as ship takes
        rank = 1 + sum(r["evaluation"] > ships["evaluation"] for r in mine)
        tau = None
        if len(mine) >= 3:
            order = kendalltau([r["validation"] for r in mine], [r["evaluation"] for r in mine])
            statistic = float(order.statistic)
            tau = statistic if math.isfinite(statistic) else None  # all tied: no order
        arms[arm] = {
            "runs": len(mine),
            "kendall_tau": tau,
            "ships": ships["run"],
            "evaluation_rank": rank,
        }
        shown_tau = "-" if tau is None else f"{tau:+.2f}"
        arm_table.append([arm, str(len(mine)), shown_tau, ships["run"], f"{rank} of {len(mine)}"])
    listed = None if scenarios is None else sorted(scenarios)
    summary = {"scenarios": listed, "runs": rows, "arms": arms}
    if not arms:
        return [], summary
    over = (
        "every evaluation scenario"
        if scenarios is None
        else f"the {len(scenarios)} evaluation scenarios at the validation's level"
    )
    lines = [
        "## Model selection against the evaluation",
        "",
        "Each run's selected checkpoint (`best/`: its validation score, 0-2, seeds 5000+) and "
        f"its evaluation {SCORE} over {over} (0-1). Per arm, Kendall's τ between the two over "
        "its runs (1: the validation orders them as the evaluation does; 0: no better than "
        "chance; - with fewer than 3 runs or all tied), and where the run selection ships "
        "(the highest validation score) ranks on the evaluation.",
        "",
        _table(["arm", "runs", "Kendall's τ", "selection ships", "its evaluation rank"], arm_table),
        "",
        _table(["arm", "run", "validation score", "selected at step", SCORE], table),
        "",
    ]
    return lines, summary


def signal_lines(signals: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The early signals' section: a row per run (``training/experiments/value_signal.py``)."""

    def shown(value: Any, digits: int = 3) -> str:
        return (
            "-"
            if value is None
            else f"{value:.{digits}f}"
            if isinstance(value, float)
            else str(value)
        )

    rows = [
        [
            name,
            "yes" if s.get("rising_after_200k") else "no",
            f"{shown(s.get('action_std_first'))} -> {shown(s.get('action_std_last'))}",
            shown(s.get("fall_auc"), 2),
            f"{shown(s.get('fell'))} / {shown(s.get('stood'))} / {shown(s.get('fell_before'))}",
        ]
        for name, s in signals.items()
    ]
    header = ["run", "validation rising after 200k", "exploration std, first -> last",
              "critic's fall AUC", "fell / stood / fell before the reading"]  # fmt: skip
    return [
        "## Early signals (issue 22)",
        "",
        "Per run: whether its best validation score after 200k steps beats its best before; "
        "its exploration std over training; the critic's fall prediction, the ranking AUC of "
        "its value 0.3 s after the push on its validation push episodes (0.5: it cannot tell "
        "a falling episode from a standing one).",
        "",
        _table(header, rows),
        "",
    ]


def _training_wall_s(runs: dict[str, list[Path]]) -> float:
    """The runs' own wall times (``run_card.json``), across every resume of them."""
    total = 0.0
    for directories in runs.values():
        for directory in directories:
            card = directory / "run_card.json"
            if card.is_file():
                total += float(json.loads(card.read_text()).get("wall_s") or 0.0)
    return total


def _read_csv(path: Path) -> list[dict[str, float]]:
    import csv

    if not path.is_file():
        return []
    with path.open() as handle:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]


def _arm_colour(arm: str) -> str:
    return mode_colour(arm)


def write_report(
    cfg: CompareConfig,
    out: Path,
    records: list[dict[str, Any]],
    runs: dict[str, list[Path]],
    *,
    wall_s: float,
    title: str = "Comparison",
    baselines: dict[str, float] | None = None,
    levels: Mapping[str, str] | None = None,
    signals: Mapping[str, Mapping[str, Any]] | None = None,
    validation_levels: Collection[str] | None = None,
    unrecorded: tuple[int, int] = (0, 0),
) -> Path:
    """Write ``report.md``, ``report.json``, ``learning_curves.png``, ``scenarios.png``
    (``title``: the report's heading, ``biped sweep``'s says Sweep; ``levels``: each
    scenario's level, for the by-level answer; ``signals``: each run's early signals, by
    its directory's name; ``validation_levels``: the levels of the validation's scenarios,
    for the selection check over the evaluation's scenarios at the same levels;
    ``unrecorded``: how many of the evaluation's episodes have no record, of how many)."""
    from training.experiments.aggregate import aggregate, physics_diverged

    arms = [*cfg.analytic, *(a.name for a in cfg.arms)]
    walked, records = records, [r for r in records if not physics_diverged(r)]
    by_arm = {arm: [r for r in records if r["arm"] == arm] for arm in arms}
    scenarios = sorted({r["scenario"] for r in records}, key=[r["scenario"] for r in records].index)
    rng = np.random.default_rng(0)
    lines = [f"# {title} `{cfg.name}`", "", cfg.description, ""]
    lines += [
        f"Budget {cfg.timesteps:,} environment steps per run; training seeds "
        f"{list(cfg.seeds)}; evaluation on `{cfg.evaluation.suite}` (its own seeds, disjoint "
        f"from the validation suite's 5000+ and the training draws{_seed_counts(cfg)}); "
        "training wall time "
        f"{_training_wall_s(runs) / 3600:.2f} h (the runs' cards, summed), this invocation "
        f"{wall_s / 3600:.2f} h (a resumed experiment's last part).",
        "",
    ]
    missing, wanted = unrecorded
    if missing:
        lines += [
            f"**Incomplete: {missing} of the evaluation's {wanted} episodes have no record** "
            "(lost by a worker, or the evaluation was stopped); `--resume` walks them. Every "
            "table below is over the recorded ones.",
            "",
        ]
    diverged = {arm: sum(physics_diverged(r) for r in walked if r["arm"] == arm) for arm in arms}
    if any(diverged.values()):
        lines += [
            "Episodes whose simulation diverged (neither a fall nor a walk), left out of every "
            "table below and, in a paired figure, with the episode they pair with: "
            + ", ".join(f"{arm} {n}" for arm, n in diverged.items() if n)
            + ".",
            "",
        ]
    lines += [
        "## Every evaluation episode, per arm",
        "",
        "A trained arm's falls are pooled over its runs, which walk the same episodes: that "
        "Wilson interval counts runs x episodes as independent and is narrower than the "
        "evidence; the paired Δ over runs (By level) is the comparison.",
        "",
    ]
    rows = []
    for arm in arms:
        group = by_arm[arm]
        if group:
            rows.append([arm, _fall_cell(group), *(_mean_std(group, k, s) for _, k, s in COLUMNS)])
    lines += [_table(["arm", "falls (rate, Wilson 95 %)", *(c for c, _, _ in COLUMNS)], rows), ""]
    lines += ["## Per scenario", ""]
    rows = []
    for scenario in scenarios:
        for arm in arms:
            group = [r for r in by_arm[arm] if r["scenario"] == scenario]
            if group:
                figures = (_mean_std(group, k, s) for _, k, s in COLUMNS)
                rows.append([scenario, arm, _fall_cell(group), *figures])
    lines += [_table(["scenario", "arm", "falls", *(c for c, _, _ in COLUMNS)], rows), ""]

    summary: dict[str, Any] = {}
    lines += [
        "## Across seeds (IQM, stratified bootstrap, probability of improvement)",
        "",
        f"{SCORE}: per (run, scenario), (share of episodes standing + mean steps on plan / "
        "planned) / 2, in [0, 1]. IQM over runs x scenarios with its 95 % stratified-bootstrap "
        f"interval ({cfg.evaluation.bootstrap_reps} replicates); P(arm > {cfg.reference}): the "
        "probability that a run of the arm scores above one of the reference on a random "
        "scenario (Mann-Whitney per scenario, averaged), with its interval. An analytic mode is "
        "one fixed run: intervals against it are conditional on the evaluation episodes.",
        "",
    ]
    rows, summary["arms"] = _score_rows(cfg, by_arm, arms, scenarios, rng)
    unscored = [s for s in scenarios if s not in scored_scenarios(by_arm, scenarios)]
    if unscored:
        lines += [
            f"Left out of the task score (some run has no graded episode there): {unscored}.",
            "",
        ]
    lines += [_table(_score_header(cfg.reference), rows), ""]
    if levels:
        lines += _level_sections(cfg, records, by_arm, arms, scenarios, levels, rng, summary)
    like_validation = None
    if levels and validation_levels:
        like_validation = [s for s in scenarios if levels.get(s) in validation_levels] or None
    selection_lines, summary["selection"] = selection_agreement(
        runs, by_arm, scenarios=like_validation
    )
    lines += selection_lines
    if signals:
        lines += signal_lines(signals)
        summary["signals"] = {name: dict(s) for name, s in signals.items()}
    learning_curves(runs, out / "learning_curves.png", baselines)
    if baselines:
        lines += [
            "Validation score (model selection only; seeds 5000+) of the analytic modes: "
            + ", ".join(f"{mode} {score:.3f}" for mode, score in baselines.items())
            + ".",
            "",
        ]
    renamed = [{**r, "mode": r["arm"]} for r in walked]  # the aggregate counts the diverged
    aggregate_rows = aggregate(renamed)
    save_figure(
        scenario_figure(aggregate_rows, "mutual_force_l_rms", "mutual force along l, RMS (N)"),
        out / "scenarios.png",
    )
    lines += [
        "![learning curves](learning_curves.png)",
        "",
        "![per scenario](scenarios.png)",
        "",
    ]
    (out / "report.json").write_text(json.dumps({**summary, "aggregate": aggregate_rows}, indent=2))
    report = out / "report.md"
    report.write_text("\n".join(lines))
    return report
