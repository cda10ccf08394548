"""Printing figures as tables (rich), shared by the commands."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from rich.console import Console
from rich.table import Table

from envs.grading import EpisodeReport

# (label, key in EpisodeReport or its quality dict, format)
WALK_FIGURES: tuple[tuple[str, str, str], ...] = (
    ("steps taken / on plan / planned", "steps", "{}"),
    ("fell (plan time, s)", "fall", "{}"),
    ("distance, m", "distance", "{:.3f}"),
    ("mean speed, m/s", "mean_speed", "{:.3f}"),
    ("torso tilt RMS / max, deg", "tilt", "{}"),
    ("R_n tilt error RMS / max, deg", "attitude", "{}"),
    ("foot force error RMS, % body weight", "foot_force_error_rms_pct", "{:.2f}"),
    ("foot moment error RMS, N·m", "foot_moment_error_rms", "{:.2f}"),
    ("mutual force along l RMS / peak, N", "mutual", "{}"),
    ("twist about l RMS, N·m", "twist_l_rms", "{:.2f}"),
    ("moment about n RMS, N·m", "moment_n_rms", "{:.2f}"),
    ("foot rocking RMS, deg", "rocking_rms_deg", "{:.3f}"),
    ("slip, m", "slip_m", "{:.4f}"),
)


def _format(value: Any) -> str:
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        return f"{value:.4g}"
    return str(value)


def print_table(title: str, rows: Sequence[dict[str, Any]], console: Console | None = None) -> None:
    """One rich table; the first row's keys are the columns."""
    console = console or Console(width=max(Console().width, 160))
    table = Table(title=title)
    if not rows:
        console.print(f"{title}: (nothing)")
        return
    for column in rows[0]:
        table.add_column(str(column), justify="right" if column != "figure" else "left")
    for row in rows:
        table.add_row(*(_format(row[column]) for column in rows[0]))
    console.print(table)


def walk_rows(report: EpisodeReport) -> list[dict[str, str]]:
    """The walk's figures as (figure, value) rows."""
    q = report.quality
    values = {
        "steps": f"{report.steps_taken} / {report.steps_on_plan} / {report.steps_planned}",
        "fall": f"{report.fall_time:.2f}" if report.fell else "no",
        "distance": report.distance,
        "mean_speed": report.mean_speed,
        "tilt": f"{report.tilt_rms_deg:.2f} / {report.tilt_max_deg:.2f}",
        "attitude": f"{report.attitude_error_rms_deg:.2f} / {report.attitude_error_max_deg:.2f}",
        "foot_force_error_rms_pct": report.foot_force_error_rms_pct,
        "foot_moment_error_rms": report.foot_moment_error_rms,
        "mutual": f"{q['mutual_force_l_rms']:.1f} / {q['mutual_force_l_peak']:.1f}",
        **{k: q[k] for k in ("twist_l_rms", "moment_n_rms", "rocking_rms_deg", "slip_m")},
    }
    return [{"figure": label, "value": fmt.format(values[key])} for label, key, fmt in WALK_FIGURES]
