"""An evaluation's aggregate: per (scenario, contender), the fall rate and each figure's mean
and standard deviation over the episodes that did not diverge; its table and its bar chart.

The figures are the walk's (steps taken and on plan, ``envs/grading.py``), the torso tilt,
the R_n tilt error, and the paper's double-support figures (``docs/FIGURES.md`` defines
each).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from training.common.display import save_figure, scenario_figure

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


def table_rows(rows: Sequence[dict[str, Any]]) -> list[dict[str, str]]:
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
