"""Presenting figures, shared by the commands: tables (rich) and plots (matplotlib).

Every plot colours a correction mode with :data:`MODE_COLOURS`, and orders modes as
:data:`envs.correction_stage.MODES` does, whatever order ``--mode`` gave them in: open loop
is the same colour in every figure of the project.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from rich.console import Console
from rich.measure import Measurement
from rich.table import Table

from envs.correction_stage import MODES
from envs.disturbances import PushEvent
from envs.grading import EpisodeReport

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MODE_COLOURS: Mapping[str, str] = {
    "open-loop": "#7f7f7f",  # grey: no correction
    "paper": "#1f77b4",  # blue
    "paper-step": "#17becf",  # cyan: the paper with the capture-point stepper
    "kajita": "#ff7f0e",  # orange
    "learned": "#2ca02c",  # green
    "hybrid": "#9467bd",  # purple
}
"""One colour per correction mode, in every plot (matplotlib's tab10, open loop grey)."""

COMPASS = (
    "forward",
    "forward-left",
    "left",
    "back-left",
    "back",
    "back-right",
    "right",
    "forward-right",
)
"""Eight world directions from azimuth 0 (+x, the walking direction) counter-clockwise."""

# (label, key in EpisodeReport or its quality dict, format)
WALK_FIGURES: tuple[tuple[str, str, str], ...] = (
    ("steps taken / on plan / planned", "steps", "{}"),
    ("walked, s of the plan", "walked", "{}"),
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


def print_table(
    title: str,
    rows: Sequence[dict[str, Any]],
    console: Console | None = None,
    left: Sequence[str] = ("figure",),
) -> None:
    """One rich table; the first row's keys are the columns (those in ``left``: text, left).
    Without a ``console``, printed as wide as the table needs (at least the terminal's
    width, and 160): a cell is never cut (a scenario's or a model's name)."""
    table = Table(title=title)
    if not rows:
        (console or Console()).print(f"{title}: (nothing)")
        return
    for column in rows[0]:
        table.add_column(str(column), justify="left" if column in left else "right")
    for row in rows:
        table.add_row(*(_format(row[column]) for column in rows[0]))
    if console is None:
        wide = Console(width=10_000)
        needed = Measurement.get(wide, wide.options, table).maximum
        console = Console(width=max(Console().width, 160, needed))
    console.print(table)


def _walked(report: EpisodeReport, tick_s: float = 0.01) -> str:
    """How much of the plan was played; says so when the walk was shortened (``--seconds``)
    or its simulation diverged."""
    played = f"{report.ticks * tick_s:.2f} of {report.ticks_planned * tick_s:.2f}"
    if report.physics_diverged:
        return played + " (the simulation diverged)"
    if report.ticks < report.ticks_planned and not report.fell:
        return played + " (shortened)"
    return played


def walk_rows(report: EpisodeReport) -> list[dict[str, str]]:
    """The walk's figures as (figure, value) rows."""
    q = report.quality
    values = {
        "steps": f"{report.steps_taken} / {report.steps_on_plan} / {report.steps_planned}",
        "walked": _walked(report),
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


def mode_colour(mode: str) -> str:
    """The colour of ``mode`` in every plot; a trained policy (``hybrid:<run>``) or a
    comparison arm (``hybrid_phase``) takes its mode's; ``ValueError`` naming the known
    modes otherwise."""
    base = mode.split(":", 1)[0]
    if base in MODE_COLOURS:
        return MODE_COLOURS[base]
    for known in sorted(MODE_COLOURS, key=len, reverse=True):
        if base.startswith(known + "_"):
            return MODE_COLOURS[known]
    raise ValueError(f"no plot colour for mode {mode!r}; known: {list(MODE_COLOURS)}")


def ordered_modes(modes: Sequence[str]) -> list[str]:
    """``modes`` without repeats, in the project's order (:data:`MODES`), unknown ones last."""
    unique = list(dict.fromkeys(modes))
    rank: dict[str, int] = {m: i for i, m in enumerate(MODES)}
    return sorted(unique, key=lambda m: (rank.get(m.split(":", 1)[0], len(MODES)), m))


def compass(azimuth_deg: float) -> str:
    """The nearest of eight world directions (:data:`COMPASS`) to a world azimuth."""
    return COMPASS[round((azimuth_deg % 360.0) / 45.0) % 8]


def push_rows(events: Sequence[PushEvent]) -> list[dict[str, str]]:
    """One row per push: when (plan time), how hard and toward where in the world."""
    return [
        {
            "push": str(i + 1),
            "from, s": f"{e.start_s:.2f}",
            "to, s": f"{e.end_s:.2f}",
            "force, N": f"{e.force_n:g}",
            "azimuth, deg": f"{e.azimuth_deg:.0f}",
            "toward (world)": compass(e.azimuth_deg),
            "body": e.body,
        }
        for i, e in enumerate(events)
    ]


def scenario_figure(
    rows: Sequence[dict[str, Any]], metric: str, label: str | None = None
) -> Figure:
    """Bars per scenario and mode: ``metric`` (mean ± std) above, fall rate (0-100 %) below.

    ``rows`` are ``biped evaluate`` aggregate rows (``scenario``, ``mode``, ``episodes``,
    ``fall_rate``, ``<metric>``, ``<metric>_std``). Modes are ordered and coloured the same
    in every figure (:func:`ordered_modes`, :data:`MODE_COLOURS`). The fall-rate axis is
    always 0-100 % and each bar is labelled with its falls (``0/6``), so a panel with no
    falls reads as such instead of an empty, autoscaled axis.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not rows:
        raise ValueError("rows: nothing to plot")
    missing = sorted({r["mode"] for r in rows if metric not in r})
    if missing:
        raise ValueError(f"metric {metric!r} not in the rows of mode(s) {missing}")
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    modes = ordered_modes([r["mode"] for r in rows])
    colours = {mode: mode_colour(mode) for mode in modes}
    by_key = {(r["scenario"], r["mode"]): r for r in rows}
    fig, axes = plt.subplots(2, 1, figsize=(max(6.0, 1.2 * len(scenarios)), 6), sharex=True)
    width = 0.8 / len(modes)
    x = np.arange(len(scenarios))
    for i, mode in enumerate(modes):
        got = [by_key.get((s, mode)) for s in scenarios]
        values = [r[metric] if r else np.nan for r in got]
        spread = [r.get(f"{metric}_std", 0.0) if r else 0.0 for r in got]
        falls = [100.0 * r["fall_rate"] if r else np.nan for r in got]
        counts = [_falls(r) if r else "" for r in got]
        colour = colours[mode]
        axes[0].bar(x + i * width, values, width, yerr=spread, label=mode, color=colour)
        bars = axes[1].bar(x + i * width, falls, width, label=mode, color=colour)
        axes[1].bar_label(bars, labels=counts, fontsize=7, padding=1)
    axes[0].set_ylabel(label or metric)
    axes[0].set_ylim(bottom=0.0)
    axes[1].set_ylabel("fall rate (%)")
    axes[1].set_ylim(0.0, 110.0)
    axes[1].set_yticks([0, 25, 50, 75, 100])
    axes[1].set_xticks(x + 0.4 - width / 2, scenarios, rotation=30, ha="right")
    axes[0].legend()
    fig.tight_layout()
    return fig


def _falls(row: dict[str, Any]) -> str:
    return f"{round(row['fall_rate'] * row['episodes'])}/{row['episodes']}"


def save_figure(fig: Figure, path: Path) -> None:
    """Write ``fig`` to ``path`` (parent directories made) and free it."""
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
