"""``--tune``: equal-effort gain grids over the whole drift sweep, one rule for every filter.

Data: every sweep profile (``drift_sweep.profiles``: the walking sway and the robot's own
walk) at every drift level of ``drift_sweep.levels``, on the tuning seeds (``tune_seeds``,
disjoint from the reported ``drift_sweep.seeds``; for the robot walk a seed also picks the
walked episodes, so tuning and reporting see different walks). Each grid point of each
filter runs on every (profile, level, seed) run.

The rule (:func:`choose`), the same for every filter and for the shipped chain:

1. a point's criterion is its worst case over the (profile, level) cells of the seed-mean
   tilt RMS (:func:`~training.tools.ins_stand.sweep.worst_case`); the lowest criterion wins,
2. except that among the points within ``TIE_FRACTION`` (5 %) of it, the one with the
   smallest worst-case seed-mean |heading drift| (compared to 0.1 deg/min) wins: an
   integral term can buy a hair of tilt with a large heading drift (Mahony's k_I).

Grids (``tuning``): variant 4, the paper's I8 as printed (k_v x tau); variant 6, I8 plus the
online bias (k_v x tau x k_b, jointly); Mahony (k_P x k_I) and Madgwick (beta) on the I3
rates. The shipped chain (``shipped``, whose gains go to configs/estimation.yaml) is the
same rule applied to the chosen points of variants 4 and 6. The chosen values are printed;
copying them into the YAML files is a deliberate step.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from estimation.config import Config
from training.tools.ins_stand.config import (
    BenchConfig,
    MadgwickGains,
    MahonyGains,
    OnlineBiasGains,
    PaperGains,
)
from training.tools.ins_stand.sweep import cell_name, prepare_level, sweep_cells, worst_case
from training.tools.ins_stand.trials import score
from training.tools.ins_stand.variants import VARIANTS, run_variant

SPECS = {spec.key: spec for spec in VARIANTS}
TIE_FRACTION = 0.05

#: filter (= BenchConfig section) -> (variant key it runs as, its gains class)
FILTERS: dict[str, tuple[str, type[Config]]] = {
    "paper": ("paper", PaperGains),
    "online_bias": ("paper_online_bias", OnlineBiasGains),
    "mahony": ("mahony", MahonyGains),
    "madgwick": ("madgwick", MadgwickGains),
}

PerLevel = Mapping[str, Sequence[tuple[float, float]]]  # cell -> (tilt RMS, drift) per seed


def choose(candidates: Sequence[PerLevel]) -> int:
    """Index of the candidate the rule picks (module docstring): lowest worst-case tilt RMS,
    and among those within ``TIE_FRACTION`` of it the smallest worst-case |heading drift|."""
    if not candidates:
        raise ValueError("choose needs at least one candidate")
    figures = [worst_case(c) for c in candidates]
    lowest = min(tilt for tilt, _ in figures)
    ties = [i for i, (tilt, _) in enumerate(figures) if tilt <= lowest * (1.0 + TIE_FRACTION)]
    # heading drift compared to 0.1 deg/min, so noise-level differences do not decide
    return min(ties, key=lambda i: (round(figures[i][1], 1), figures[i][0]))


def grids(config: BenchConfig) -> dict[str, list[dict[str, float]]]:
    """Every filter's grid points (gain mappings shaped like its YAML section)."""
    g = config.tuning
    return {
        "paper": [
            {"vertical_gain": k, "vertical_window_s": w}
            for k, w in itertools.product(g.paper_vertical_gain, g.paper_vertical_window_s)
        ],
        "online_bias": [
            {"vertical_gain": k, "vertical_window_s": w, "online_bias_gain": b}
            for k, w, b in itertools.product(
                g.online_vertical_gain, g.online_vertical_window_s, g.online_bias_gain
            )
        ],
        "mahony": [{"k_p": p, "k_i": i} for p, i in itertools.product(g.mahony_k_p, g.mahony_k_i)],
        "madgwick": [{"gain": b} for b in g.madgwick_gain],
    }


def with_gains(config: BenchConfig, name: str, point: dict[str, float]) -> BenchConfig:
    """``config`` with filter ``name``'s gains set to ``point``."""
    return config.model_copy(update={name: FILTERS[name][1](**point)})


Job = tuple[BenchConfig, str, str, int, dict[str, list[dict[str, float]]]]


def _evaluate(job: Job) -> dict[str, list[tuple[float, float]]]:
    """Every grid point of every filter on one (profile, level, seed) run: (tilt RMS,
    heading drift)."""
    config, profile, level, seed, points = job
    data = prepare_level(config, profile, level, seed)
    out: dict[str, list[tuple[float, float]]] = {}
    for name, grid in points.items():
        spec = SPECS[FILTERS[name][0]]
        rows = []
        for point in grid:
            result = run_variant(spec, data.run, with_gains(config, name, point))
            s = score(result.rotations, data.truth, data.time_s, result.saturated)
            rows.append((s.tilt_rms_deg, s.heading_drift_deg_per_min))
        out[name] = rows
    return out


def _describe(per_level: PerLevel) -> str:
    tilt, drift = worst_case(per_level)
    levels = ", ".join(
        f"{name} {np.mean([t for t, _ in rows]):.3f}" for name, rows in per_level.items()
    )
    return f"worst tilt RMS {tilt:.3f} deg, worst |heading drift| {drift:.2f} deg/min ({levels})"


def tune(
    config: BenchConfig, report: Callable[[str], None] = print, jobs: int = 1
) -> dict[str, Any]:
    """Run the grids over the sweep; return the chosen gains shaped like the YAML sections."""
    sweep = config.drift_sweep
    points = grids(config)
    cells = sweep_cells(config)
    # seed-major: a worker that records a robot walk reuses it for the levels that follow
    work: list[Job] = [
        (config, profile, level, seed, points)
        for seed in config.tune_seeds
        for profile, level in cells
    ]
    report(
        f"tuning on {list(sweep.profiles)} at drift levels {list(sweep.levels)}, seeds "
        f"{config.tune_seeds}: {sum(len(g) for g in points.values())} points x {len(work)} runs"
    )
    if jobs <= 1:
        results = [_evaluate(job) for job in work]
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, len(work))) as pool:
            results = list(pool.map(_evaluate, work))
    # table[filter][point] = {cell: [(tilt, drift) per seed]}
    names = [cell_name(profile, level) for profile, level in cells]
    table: dict[str, list[dict[str, list[tuple[float, float]]]]] = {
        name: [{cell: [] for cell in names} for _ in grid] for name, grid in points.items()
    }
    for (_, profile, level, _, _), result in zip(work, results, strict=True):
        for name, rows in result.items():
            for i, row in enumerate(rows):
                table[name][i][cell_name(profile, level)].append(row)
    chosen: dict[str, Any] = {}
    best_rows = {}
    for name, grid in points.items():
        for point, per_level in zip(grid, table[name], strict=True):
            report(f"  {name:<11} {point}  {_describe(per_level)}")
        i = choose(table[name])
        chosen[name] = grid[i]
        best_rows[name] = table[name][i]
        report(f"  {name:<11} chosen {grid[i]}  {_describe(table[name][i])}")
    paper_side = ["paper", "online_bias"]
    winner = paper_side[choose([best_rows[name] for name in paper_side])]
    shipped_key = FILTERS[winner][0]
    report(f"  shipped chain: {shipped_key} {chosen[winner]}")
    return {
        **chosen,
        "shipped": shipped_key,
        "estimation_attitude": {
            "vertical_gain": chosen[winner]["vertical_gain"],
            "vertical_window_s": chosen[winner]["vertical_window_s"],
            "online_bias_gain": chosen[winner].get("online_bias_gain", 0.0),
        },
    }
