"""``--sweep``: the sweep's profiles at several gyro drift levels, every variant side by side.

A level (:class:`~training.tools.ins_stand.config.DriftLevel`) replaces only the gyro drift of the
run's sensor errors (Gauss-Markov or random walk, at a given drive); everything else (I4
cross-axis error, per-sign scale, bias, noise, 12-bit codes, accelerometer errors) stays.
Every profile of ``drift_sweep.profiles`` (the walking sway and the robot's own walk) runs
at every level: each (profile, level, seed) cell is one run; every variant runs on its
codes. A (profile, seed)'s generator is the same at every level (common random numbers), so
the levels differ by the drift alone.

Figures per (profile, level) are means over the seeds: tilt RMS (deg) and |heading drift|
(deg/min; its sign is random under a random drift, so the mean of the magnitude). A
variant's worst case is its largest (profile, level) mean (:func:`worst_case`), the figure
the tuning rule minimises (:mod:`.tune`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from training.tools.ins_stand.config import BenchConfig, DriftLevel
from training.tools.ins_stand.trials import PreparedProfile, motion_seconds, prepare, score
from training.tools.ins_stand.variants import VARIANTS, VariantSpec, run_variant

AHRS_KINDS = ("mahony", "madgwick")


@dataclass(frozen=True)
class CellFigures:
    """One variant on one (level, seed) run."""

    tilt_rms_deg: float
    tilt_max_deg: float
    heading_drift_deg_per_min: float


def worst_case(per_level: Mapping[str, Sequence[tuple[float, float]]]) -> tuple[float, float]:
    """(largest level-mean tilt RMS, largest level-mean |heading drift|) of one variant.

    ``per_level`` maps each (profile, level) cell name to that variant's ``(tilt RMS,
    heading drift)`` per seed.
    """
    if not per_level or any(len(rows) == 0 for rows in per_level.values()):
        raise ValueError("worst_case needs at least one level, each with at least one seed")
    tilt = max(float(np.mean([t for t, _ in rows])) for rows in per_level.values())
    drift = max(float(np.mean([abs(d) for _, d in rows])) for rows in per_level.values())
    return tilt, drift


def cell_name(profile: str, level: str) -> str:
    """The name of one (profile, level) of the sweep, as tables and JSON show it."""
    return f"{profile}/{level}"


def sweep_motion_seconds(config: BenchConfig, profile: str) -> float:
    """Motion seconds of one sweep profile (``drift_sweep.motion_seconds`` overrides)."""
    sweep = config.drift_sweep
    if sweep.motion_seconds is not None:
        return sweep.motion_seconds
    return motion_seconds(config.profiles[profile], config)


def level_config(config: BenchConfig, level: DriftLevel) -> BenchConfig:
    """``config`` with the sweep level's drift in its sensor errors."""
    errors = config.errors()
    errors = errors.model_copy(update={"gyro": level.gyro_errors(errors.gyro)})
    return config.model_copy(update={"sensor_errors": errors})


def prepare_level(config: BenchConfig, profile: str, level_name: str, seed: int) -> PreparedProfile:
    """Truth and codes of one sweep profile at one drift level, one seed."""
    level = config.drift_sweep.levels[level_name]
    spec = config.profiles[profile].model_copy(
        update={"seconds": sweep_motion_seconds(config, profile)}
    )
    # one generator per (seed, profile), whatever the level: common random numbers
    return prepare(profile, spec, level_config(config, level), seed)


def run_cell(
    config: BenchConfig,
    profile: str,
    level_name: str,
    seed: int,
    variants: Sequence[VariantSpec] = VARIANTS,
) -> dict[str, CellFigures]:
    """Every variant on one (profile, level, seed) run."""
    data = prepare_level(config, profile, level_name, seed)
    out = {}
    for spec in variants:
        result = run_variant(spec, data.run, config)
        s = score(result.rotations, data.truth, data.time_s, result.saturated)
        out[spec.key] = CellFigures(s.tilt_rms_deg, s.tilt_max_deg, s.heading_drift_deg_per_min)
    return out


def _run_cell_job(job: tuple[BenchConfig, str, str, int]) -> dict[str, CellFigures]:
    return run_cell(*job)


@dataclass(frozen=True)
class LevelResult:
    """One (profile, level) of the sweep: every variant's figures per seed."""

    profile: str
    name: str  # the level's name
    level: DriftLevel
    motion_seconds: float
    sigma_end_rad_s: float  # 1-sigma drift per axis at the end of the run
    cells: dict[str, list[CellFigures]]  # variant key -> one entry per seed

    @property
    def cell(self) -> str:
        return cell_name(self.profile, self.name)

    def tilt_rms_deg(self, key: str) -> float:
        return float(np.mean([c.tilt_rms_deg for c in self.cells[key]]))

    def abs_heading_drift(self, key: str) -> float:
        return float(np.mean([abs(c.heading_drift_deg_per_min) for c in self.cells[key]]))


@dataclass(frozen=True)
class SweepResult:
    profiles: list[str]
    seeds: list[int]
    levels: list[LevelResult]  # every (profile, level), profile-major

    @property
    def variant_keys(self) -> list[str]:
        return list(self.levels[0].cells)

    def of_profile(self, profile: str) -> list[LevelResult]:
        return [r for r in self.levels if r.profile == profile]

    def worst(self, key: str, profile: str | None = None) -> tuple[float, float]:
        """``key``'s worst case over the whole sweep (or over one profile's levels)."""
        rows = self.levels if profile is None else self.of_profile(profile)
        return worst_case(
            {
                r.cell: [(c.tilt_rms_deg, c.heading_drift_deg_per_min) for c in r.cells[key]]
                for r in rows
            }
        )


def sweep_cells(config: BenchConfig) -> list[tuple[str, str]]:
    """Every (profile, level) of the sweep, profile-major."""
    sweep = config.drift_sweep
    return [(profile, level) for profile in sweep.profiles for level in sweep.levels]


def run_sweep(
    config: BenchConfig, seeds: Sequence[int] | None = None, jobs: int = 1
) -> SweepResult:
    """Every (profile, level) x seed (``drift_sweep.seeds`` unless given); results do not
    depend on jobs."""
    sweep = config.drift_sweep
    seeds = list(sweep.seeds if seeds is None else seeds)
    cells_of_sweep = sweep_cells(config)
    work = [(config, p, name, seed) for p, name in cells_of_sweep for seed in seeds]
    if jobs <= 1:
        cells = [_run_cell_job(job) for job in work]
    else:
        with ProcessPoolExecutor(max_workers=min(jobs, len(work))) as pool:
            cells = list(pool.map(_run_cell_job, work))
    levels = []
    for i, (profile, name) in enumerate(cells_of_sweep):
        mine = cells[i * len(seeds) : (i + 1) * len(seeds)]
        level = sweep.levels[name]
        motion_s = sweep_motion_seconds(config, profile)
        levels.append(
            LevelResult(
                profile=profile,
                name=name,
                level=level,
                motion_seconds=motion_s,
                sigma_end_rad_s=level.sigma_at(config.rest_s + motion_s),
                cells={key: [cell[key] for cell in mine] for key in mine[0]},
            )
        )
    return SweepResult(list(sweep.profiles), seeds, levels)


def sweep_goal(result: SweepResult, shipped: str, limit_deg: float) -> dict[str, Any]:
    """Per (profile, level): the shipped chain and the paper's chain vs the limit and the
    best ahrs filter on the same data."""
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
        per_level[r.cell] = row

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
