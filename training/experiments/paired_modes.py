"""Two contenders on the same episodes, by disturbance level: who falls where the other stands.

``biped evaluate`` walks every contender on the same (scenario, seed) episodes, so two of them
are compared pair by pair (issue 21's gate: ``paper-step`` against ``paper``). Per level:

- each one's falls, with its Wilson 95 % interval (:func:`training.common.intervals.binomial_ci`);
- the discordant pairs: episodes only the reference fell in ("saved"), and only the
  contender fell in ("lost"); the exact two-sided sign test on them (McNemar's exact test,
  a binomial test of ``saved`` against ``saved + lost`` at ½: ``scipy.stats.binomtest``);
- Δ falls, the contender's fall rate minus the reference's, in percentage points, with a
  95 % stratified-bootstrap interval (:func:`training.common.intervals.stratified_bootstrap_ci`, the
  scenarios of the level as tasks, the seeds resampled within each: the uncertainty of the
  episodes drawn, not of a training seed; analytic modes have none).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from scipy.stats import binomtest

from training.common.intervals import binomial_ci, stratified_bootstrap_ci
from training.experiments.compare_levels import LEVEL_ORDER


def paired_rows(
    records: Sequence[Mapping[str, Any]],
    levels: Mapping[str, str],
    *,
    reference: str,
    contender: str,
    rng: np.random.Generator,
) -> list[dict[str, Any]]:
    """One row per level (module docstring) of the episodes both contenders walked;
    ``levels`` maps a scenario to its level. Diverged episodes are left out of the pairs."""
    walked: dict[str, dict[tuple[str, int], bool]] = {reference: {}, contender: {}}
    for record in records:
        name = str(record.get("contender", record["mode"]))
        if name in walked and not record.get("physics_diverged", False):
            walked[name][(str(record["scenario"]), int(record["seed"]))] = bool(record["fell"])
    both = sorted(set(walked[reference]) & set(walked[contender]))
    if not both:
        raise ValueError(f"no episode walked by both {reference!r} and {contender!r}")
    rows = []
    present = {levels.get(scenario, "custom") for scenario, _ in both}
    for level in [lv for lv in LEVEL_ORDER if lv in present]:
        pairs = [key for key in both if levels.get(key[0], "custom") == level]
        ref = np.array([walked[reference][key] for key in pairs], dtype=float)
        new = np.array([walked[contender][key] for key in pairs], dtype=float)
        saved = int(np.sum((ref == 1) & (new == 0)))
        lost = int(np.sum((ref == 0) & (new == 1)))
        sign_p = binomtest(saved, saved + lost, 0.5).pvalue if saved + lost else 1.0
        rows.append(
            {
                "level": level,
                "episodes": len(pairs),
                f"{reference} falls": _count(ref),
                f"{contender} falls": _count(new),
                "saved": saved,
                "lost": lost,
                "sign test p": float(sign_p),
                **_delta(pairs, new - ref, rng),
            }
        )
    return rows


def _count(falls: np.ndarray) -> str:
    estimate = binomial_ci(int(falls.sum()), len(falls))
    return (
        f"{int(falls.sum())}/{len(falls)} [{100 * estimate.low:.0f}, {100 * estimate.high:.0f} %]"
    )


def _delta(
    pairs: Sequence[tuple[str, int]], difference: np.ndarray, rng: np.random.Generator
) -> dict[str, Any]:
    """Δ falls (points) and its stratified-bootstrap interval, scenarios as tasks."""
    by_scenario: dict[str, list[float]] = {}
    for (scenario, _), value in zip(pairs, difference.tolist(), strict=True):
        by_scenario.setdefault(scenario, []).append(value)
    runs = min(len(values) for values in by_scenario.values())
    point = 100.0 * float(np.mean(difference))
    if runs < 2:
        return {"Δ falls (points)": point, "95 % interval": "n/a (one seed)"}
    table = np.array([values[:runs] for values in by_scenario.values()]).T  # (seeds, scenarios)
    estimate = stratified_bootstrap_ci(table, lambda x: float(np.mean(x)), rng=rng)
    return {
        "Δ falls (points)": point,
        "95 % interval": f"[{100 * estimate.low:+.0f}, {100 * estimate.high:+.0f}]",
    }


def scenario_pairs(
    records: Sequence[Mapping[str, Any]], *, baseline: str, contenders: Sequence[str]
) -> list[dict[str, Any]]:
    """Each contender on each scenario against itself on ``baseline``'s episodes of the same
    seeds (e.g. a fault against the same walk without it, issue 24): falls of both, the
    episodes it fell in only with the scenario's disturbance ("fell with") and only without
    ("fell without"), and the mean paired change of the mutual force along l over the seeds
    it stood in both (N; a fall shortens the window the RMS is taken over). Diverged
    episodes are left out."""
    walked: dict[tuple[str, str], dict[int, Mapping[str, Any]]] = {}
    for record in records:
        if record.get("physics_diverged", False):
            continue
        name = str(record.get("contender", record["mode"]))
        walked.setdefault((name, str(record["scenario"])), {})[int(record["seed"])] = record
    scenarios = sorted({scenario for _, scenario in walked if scenario != baseline})
    rows = []
    for contender in contenders:
        plain = walked.get((contender, baseline), {})
        for scenario in scenarios:
            disturbed = walked.get((contender, scenario), {})
            seeds = sorted(set(plain) & set(disturbed))
            if not seeds:
                continue
            with_ = [bool(disturbed[s]["fell"]) for s in seeds]
            without = [bool(plain[s]["fell"]) for s in seeds]
            stood = [s for s in seeds if not disturbed[s]["fell"] and not plain[s]["fell"]]
            change = [
                disturbed[s]["mutual_force_l_rms"] - plain[s]["mutual_force_l_rms"] for s in stood
            ]
            rows.append(
                {
                    "contender": contender,
                    "scenario": scenario,
                    "episodes": len(seeds),
                    "falls": f"{sum(with_)}/{len(seeds)}",
                    f"falls on {baseline}": f"{sum(without)}/{len(seeds)}",
                    "fell with": sum(a and not b for a, b in zip(with_, without, strict=True)),
                    "fell without": sum(b and not a for a, b in zip(with_, without, strict=True)),
                    "Δ mutual F_l, N (both stood)": float(np.mean(change)) if change else None,
                }
            )
    return rows
