"""The comparison's answer by disturbance level: does an arm beat the reference there?

The issue's question is asked per level (nominal, hard, severe): on the hardest scenarios
the arm should fall less and load the feet against each other less than the paper's
corrector, without being worse where the corrector already holds. Every contender walks
the same (scenario, seed) episodes, so the comparison is paired: for each trained run,

- Δ falls: its fall rate minus the reference's over the level's episodes (percentage
  points; negative = it falls less);
- Δ mutual F_l: the mean of its mutual force along l (D-figure of the double support,
  RMS over the episode) minus the reference's, over the episodes in which *both* stood
  (a fall ends the walk early and shortens the window the RMS is taken over, so a fallen
  episode's figure is not comparable; N, negative = less mutual loading);

then the mean over runs with a 95 % bootstrap interval over runs (``training/common/intervals.py``'s
stratified bootstrap with the level as one task; an interval over training seeds, the
uncertainty the field asks for). An analytic mode is one run: its Δ has no interval, its
fall rate's Wilson interval is in the table beside it. A run with no episode in which both
stood has no Δ mutual F_l: the mean is then over the runs that have one, and says how many.

An episode whose simulation diverged is neither a fall nor a walk (``envs/grading.py``): a
pair in which either side diverged is left out, as the per-scenario aggregate leaves it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from training.common.intervals import binomial_ci, stratified_bootstrap_ci
from training.experiments.aggregate import physics_diverged

LEVEL_ORDER = ("nominal", "mild", "hard", "severe", "custom")


def run_key(record: dict[str, Any]) -> str:
    """A record's run: the trained model it came from, or its analytic mode."""
    return str(record.get("model", record["mode"]))


def _episode_key(record: dict[str, Any]) -> tuple[str, int]:
    return (str(record["scenario"]), int(record["seed"]))


def paired_differences(
    run_records: list[dict[str, Any]], reference: list[dict[str, Any]]
) -> tuple[float, float]:
    """(Δ fall rate, Δ mutual F_l RMS) of one run against the reference on the episodes
    both walked (module docstring); Δ mutual F_l is NaN when no pair stood in both."""
    by_episode = {_episode_key(r): r for r in reference if not physics_diverged(r)}
    pairs = [
        (r, by_episode[_episode_key(r)])
        for r in run_records
        if _episode_key(r) in by_episode and not physics_diverged(r)
    ]
    if not pairs:
        raise ValueError("no episode of the run was walked (and graded) by the reference too")
    falls = float(np.mean([float(a["fell"]) - float(b["fell"]) for a, b in pairs]))
    stood = [
        a["mutual_force_l_rms"] - b["mutual_force_l_rms"]
        for a, b in pairs
        if not a["fell"] and not b["fell"]
    ]
    return falls, float(np.mean(stood)) if stood else float("nan")


def _paired_or_none(
    run_records: list[dict[str, Any]], reference: list[dict[str, Any]]
) -> tuple[float, float]:
    """:func:`paired_differences`, or NaN for both when no graded episode pairs (every one
    diverged on one side): the run is then counted out of the means, which say so."""
    try:
        return paired_differences(run_records, reference)
    except ValueError:
        return math.nan, math.nan


def _interval(values: list[float], reps: int, rng: np.random.Generator, scale: float) -> str:
    finite = np.asarray([v for v in values if np.isfinite(v)], dtype=float) * scale
    if finite.size == 0:
        return "-"
    # a run without the figure (no episode both stood) is not silently out of the mean
    of_runs = f" ({finite.size} of {len(values)} runs)" if finite.size < len(values) else ""
    if finite.size < 2:
        return f"{finite[0]:+.1f}{of_runs}"
    estimate = stratified_bootstrap_ci(finite[:, None], _mean, reps=reps, rng=rng)
    return f"{estimate.point:+.1f} [{estimate.low:+.1f}, {estimate.high:+.1f}]{of_runs}"


def _mean(scores: np.ndarray) -> float:
    return float(np.mean(scores))


def level_rows(
    records: list[dict[str, Any]],
    levels: Mapping[str, str],
    arms: list[str],
    reference: str,
    *,
    reps: int,
    rng: np.random.Generator,
) -> list[list[str]]:
    """Rows (level, arm, runs, falls with Wilson 95 %, Δ falls pp [95 %], each run's Δ falls
    (sorted, when more than one), mutual F_l mean over standing episodes, Δ mutual F_l N
    [95 %]) for every level present, in
    :data:`LEVEL_ORDER`; ``levels`` maps each scenario to its level."""
    unknown = sorted({str(r["scenario"]) for r in records} - set(levels))
    if unknown:
        raise ValueError(f"no level known for scenarios {unknown}")
    present = {levels[str(r["scenario"])] for r in records}
    rows = []
    for level in [lv for lv in LEVEL_ORDER if lv in present]:
        at_level = [r for r in records if levels[str(r["scenario"])] == level]
        reference_records = [r for r in at_level if r["arm"] == reference]
        for arm in arms:
            group = [r for r in at_level if r["arm"] == arm]
            if not group:
                continue
            falls = sum(bool(r["fell"]) for r in group)
            rate = binomial_ci(falls, len(group))
            stood = [r["mutual_force_l_rms"] for r in group if not r["fell"]]
            mutual = f"{np.mean(stood):.1f}" if stood else "-"
            runs: dict[str, list[dict[str, Any]]] = {}
            for record in group:
                runs.setdefault(run_key(record), []).append(record)
            delta_falls, each_run, delta_mutual = "-", "-", "-"
            if arm != reference and reference_records:
                deltas = [_paired_or_none(rs, reference_records) for rs in runs.values()]
                delta_falls = _interval([d[0] for d in deltas], reps, rng, 100.0)
                delta_mutual = _interval([d[1] for d in deltas], reps, rng, 1.0)
                paired = sorted(d[0] for d in deltas if np.isfinite(d[0]))
                if len(deltas) > 1:  # with 5 runs, the values say more than an interval
                    each_run = " ".join(f"{100 * d:+.0f}" for d in paired)
            rows.append([
                level, arm, str(len(runs)),
                f"{falls}/{len(group)} ({rate.point:.0%}, {rate.low:.0%}-{rate.high:.0%})",
                delta_falls, each_run, mutual, delta_mutual,
            ])  # fmt: skip
    return rows


LEVEL_HEADER = [
    "level", "arm", "runs", "falls (rate, Wilson 95 %)", "Δ falls vs ref, pp [95 %]",
    "each run's Δ falls, pp", "mutual F_l RMS, N (stood)",
    "Δ mutual F_l vs ref, N [95 %] (both stood)",
]  # fmt: skip
