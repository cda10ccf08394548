"""``--tune``: the small, equal-effort gain grids behind the gains in configs/ins_bench.yaml.

Each filter's gains are searched on the same data: the tuning profile (``walking`` by
default) with the tuning seeds (``tune_seeds``, not the reported seed), each figure the
mean over those seeds (sensor error draws). One rule for every filter: the lowest tilt
RMS, except that among the points within ``TIE_FRACTION`` (5%) of that best tilt RMS the
one with the smallest |heading drift| wins (an integral term can buy a hair of tilt with a
large heading drift, e.g. Mahony's k_I):

- the paper's I8 correction: ``vertical_gain`` x ``vertical_window_s`` (full chain, I3+I4);
- variant 6: ``online_bias_gain`` with the best I8 gains;
- Mahony: ``k_P`` x ``k_I`` on the I3 rates (no I4);
- Madgwick: ``gain`` on the I3 rates (no I4).

The chosen values are printed; copying them into the YAML is a deliberate step.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import numpy as np

from training.ins_bench.bench import PreparedProfile, prepare, score
from training.ins_bench.config import (
    BenchConfig,
    MadgwickGains,
    MahonyGains,
    PaperGains,
)
from training.ins_bench.variants import VARIANTS, VariantSpec, run_variant

SPECS = {spec.key: spec for spec in VARIANTS}


TIE_FRACTION = 0.05


def _tilt_rms(
    spec: VariantSpec, prepared: list[PreparedProfile], config: BenchConfig
) -> tuple[float, float]:
    """Mean (tilt RMS deg, |heading drift| deg/min) over the tuning seeds' data."""
    tilts, drifts = [], []
    for data in prepared:
        result = run_variant(spec, data.run, config)
        figures = score(result.rotations, data.truth, data.time_s, result.saturated)
        tilts.append(figures.tilt_rms_deg)
        drifts.append(abs(figures.heading_drift_deg_per_min))
    return float(np.mean(tilts)), float(np.mean(drifts))


def _search(
    label: str,
    grid: list[dict[str, float]],
    evaluate: Callable[[dict[str, float]], tuple[float, float]],
    report: Callable[[str], None],
) -> dict[str, float]:
    if not grid:
        raise ValueError(f"empty tuning grid for {label}")
    rows = []
    for point in grid:
        rms, drift = evaluate(point)
        report(f"  {label:<9} {point}  tilt RMS {rms:.3f} deg, |heading drift| {drift:.2f} deg/min")
        rows.append((rms, drift, point))
    lowest = min(rms for rms, _, _ in rows)
    ties = [row for row in rows if row[0] <= lowest * (1.0 + TIE_FRACTION)]
    # heading drift compared to 0.1 deg/min, so noise-level differences do not decide
    rms, drift, best = min(ties, key=lambda row: (round(row[1], 1), row[0]))
    report(f"  {label:<9} chosen {best}  tilt RMS {rms:.3f} deg, |heading drift| {drift:.2f}")
    return best


def tune(config: BenchConfig, report: Callable[[str], None] = print) -> dict[str, Any]:
    """Run the grids; return the chosen gains as a mapping shaped like the YAML sections."""
    grid = config.tuning
    if grid.profile not in config.profiles:
        raise ValueError(f"tuning.profile {grid.profile!r} is not a configured profile")
    profile = config.profiles[grid.profile]
    prepared = [prepare(grid.profile, profile, config, seed) for seed in config.tune_seeds]
    report(f"tuning on profile {grid.profile!r}, mean over seeds {config.tune_seeds}")

    def paper(point: dict[str, float]) -> tuple[float, float]:
        gains = config.paper.model_copy(update=point)
        return _tilt_rms(SPECS["paper"], prepared, config.model_copy(update={"paper": gains}))

    paper_grid = [
        {"vertical_gain": g, "vertical_window_s": w}
        for g, w in itertools.product(grid.vertical_gain, grid.vertical_window_s)
    ]
    best_paper = _search("paper I8", paper_grid, paper, report)
    tuned = config.model_copy(
        update={"paper": PaperGains(**{**config.paper.to_dict(), **best_paper})}
    )

    def online(point: dict[str, float]) -> tuple[float, float]:
        gains = tuned.paper.model_copy(update=point)
        return _tilt_rms(
            SPECS["paper_online_bias"], prepared, tuned.model_copy(update={"paper": gains})
        )

    best_online = _search(
        "online", [{"online_bias_gain": k} for k in grid.online_bias_gain], online, report
    )

    def mahony(point: dict[str, float]) -> tuple[float, float]:
        gains = MahonyGains(**point)
        return _tilt_rms(SPECS["mahony"], prepared, config.model_copy(update={"mahony": gains}))

    mahony_grid = [
        {"k_p": p, "k_i": i} for p, i in itertools.product(grid.mahony_k_p, grid.mahony_k_i)
    ]
    best_mahony = _search("Mahony", mahony_grid, mahony, report)

    def madgwick(point: dict[str, float]) -> tuple[float, float]:
        gains = MadgwickGains(**point)
        return _tilt_rms(SPECS["madgwick"], prepared, config.model_copy(update={"madgwick": gains}))

    best_madgwick = _search("Madgwick", [{"gain": g} for g in grid.madgwick_gain], madgwick, report)
    return {
        "paper": {**best_paper, **best_online},
        "mahony": best_mahony,
        "madgwick": best_madgwick,
    }
