"""``--sweep``: one motion profile at several gyro drift levels, every variant side by side.

A level (:class:`~training.ins_bench.config.DriftLevel`) replaces only the gyro drift of the
run's sensor errors (Gauss-Markov or random walk, at a given drive); everything else (I4
cross-axis error, per-sign scale, bias, noise, 12-bit codes, accelerometer errors) stays.
Each (level, seed) cell is one synthetic run of the profile; every variant runs on its
codes. A seed's generator is the same at every level (common random numbers), so the
levels differ by the drift alone.

Figures per level are means over the seeds: tilt RMS (deg) and |heading drift| (deg/min;
its sign is random under a random drift, so the mean of the magnitude). A variant's
worst case is its largest level mean (:func:`worst_case`), the figure the tuning rule
minimises (:mod:`.tune`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from training.ins_bench.bench import PreparedProfile, prepare, score
from training.ins_bench.config import BenchConfig, DriftLevel
from training.ins_bench.variants import VARIANTS, VariantSpec, run_variant

AHRS_KINDS = ("mahony", "madgwick")


@dataclass(frozen=True)
class CellFigures:
    """One variant on one (level, seed) run."""

    tilt_rms_deg: float
    tilt_max_deg: float
    heading_drift_deg_per_min: float


def worst_case(per_level: Mapping[str, Sequence[tuple[float, float]]]) -> tuple[float, float]:
    """(largest level-mean tilt RMS, largest level-mean |heading drift|) of one variant.

    ``per_level`` maps each level to that variant's ``(tilt RMS, heading drift)`` per seed.
    """
    if not per_level or any(len(rows) == 0 for rows in per_level.values()):
        raise ValueError("worst_case needs at least one level, each with at least one seed")
    tilt = max(float(np.mean([t for t, _ in rows])) for rows in per_level.values())
    drift = max(float(np.mean([abs(d) for _, d in rows])) for rows in per_level.values())
    return tilt, drift


def sweep_motion_seconds(config: BenchConfig) -> float:
    sweep = config.drift_sweep
    if sweep.motion_seconds is not None:
        return sweep.motion_seconds
    seconds = config.profiles[sweep.profile].seconds
    return seconds if seconds is not None else config.motion_seconds


def level_config(config: BenchConfig, level: DriftLevel) -> BenchConfig:
    """``config`` with the sweep level's drift in its sensor errors."""
    errors = config.errors()
    errors = errors.model_copy(update={"gyro": level.gyro_errors(errors.gyro)})
    return config.model_copy(update={"sensor_errors": errors})


def prepare_level(config: BenchConfig, level_name: str, seed: int) -> PreparedProfile:
    """Truth and codes of the sweep profile at one drift level, one seed."""
    sweep = config.drift_sweep
    level = sweep.levels[level_name]
    profile = config.profiles[sweep.profile].model_copy(
        update={"seconds": sweep_motion_seconds(config)}
    )
    # one generator per (seed, profile), whatever the level: common random numbers
    return prepare(sweep.profile, profile, level_config(config, level), seed)


def run_cell(
    config: BenchConfig, level_name: str, seed: int, variants: Sequence[VariantSpec] = VARIANTS
) -> dict[str, CellFigures]:
    """Every variant on one (level, seed) run."""
    data = prepare_level(config, level_name, seed)
    out = {}
    for spec in variants:
        result = run_variant(spec, data.run, config)
        s = score(result.rotations, data.truth, data.time_s, result.saturated)
        out[spec.key] = CellFigures(s.tilt_rms_deg, s.tilt_max_deg, s.heading_drift_deg_per_min)
    return out


def _run_cell_job(job: tuple[BenchConfig, str, int]) -> dict[str, CellFigures]:
    return run_cell(*job)


@dataclass(frozen=True)
class LevelResult:
    name: str
    level: DriftLevel
    sigma_end_rad_s: float  # 1-sigma drift per axis at the end of the run
    cells: dict[str, list[CellFigures]]  # variant key -> one entry per seed

    def tilt_rms_deg(self, key: str) -> float:
        return float(np.mean([c.tilt_rms_deg for c in self.cells[key]]))

    def abs_heading_drift(self, key: str) -> float:
        return float(np.mean([abs(c.heading_drift_deg_per_min) for c in self.cells[key]]))


@dataclass(frozen=True)
class SweepResult:
    profile: str
    motion_seconds: float
    seeds: list[int]
    levels: list[LevelResult]

    @property
    def variant_keys(self) -> list[str]:
        return list(self.levels[0].cells)

    def worst(self, key: str) -> tuple[float, float]:
        return worst_case(
            {
                r.name: [(c.tilt_rms_deg, c.heading_drift_deg_per_min) for c in r.cells[key]]
                for r in self.levels
            }
        )


def run_sweep(
    config: BenchConfig, seeds: Sequence[int] | None = None, jobs: int = 1
) -> SweepResult:
    """Every level x seed (``drift_sweep.seeds`` unless given); results do not depend on jobs."""
    sweep = config.drift_sweep
    seeds = list(sweep.seeds if seeds is None else seeds)
    work = [(config, name, seed) for name in sweep.levels for seed in seeds]
    if jobs <= 1:
        cells = [_run_cell_job(job) for job in work]
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, len(work))) as pool:
            cells = list(pool.map(_run_cell_job, work))
    motion_s = sweep_motion_seconds(config)
    levels = []
    for i, (name, level) in enumerate(sweep.levels.items()):
        mine = cells[i * len(seeds) : (i + 1) * len(seeds)]
        levels.append(
            LevelResult(
                name=name,
                level=level,
                sigma_end_rad_s=level.sigma_at(config.rest_s + motion_s),
                cells={key: [cell[key] for cell in mine] for key in mine[0]},
            )
        )
    return SweepResult(sweep.profile, motion_s, seeds, levels)


def sweep_goal(result: SweepResult, shipped: str, limit_deg: float) -> dict[str, Any]:
    """Per level: the shipped chain and the paper's chain vs the limit and the best ahrs."""
    kinds = {spec.key: spec.kind for spec in VARIANTS}
    ahrs = [k for k in result.variant_keys if kinds.get(k) in AHRS_KINDS]
    per_level: dict[str, Any] = {}
    for r in result.levels:
        best = min(ahrs, key=r.tilt_rms_deg) if ahrs else None
        best_tilt = r.tilt_rms_deg(best) if best else None
        row: dict[str, Any] = {"best_ahrs": best, "best_ahrs_tilt_rms_deg": best_tilt}
        for key in dict.fromkeys((shipped, "paper")):
            if key in r.cells:
                tilt = r.tilt_rms_deg(key)
                row[key] = {
                    "tilt_rms_deg": tilt,
                    "under_limit": tilt < limit_deg,
                    "at_least_as_good_as_ahrs": bool(best_tilt is None or tilt <= best_tilt),
                }
        per_level[r.name] = row

    def met(key: str) -> bool:
        rows = [row[key] for row in per_level.values() if key in row]
        return bool(rows) and all(x["under_limit"] and x["at_least_as_good_as_ahrs"] for x in rows)

    return {
        "limit_deg": limit_deg,
        "shipped": shipped,
        "shipped_met_at_every_level": met(shipped),
        "paper_met_at_every_level": met("paper"),
        "levels": per_level,
    }
