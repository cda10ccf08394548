"""Reports of a bench run: the rich tables, the JSON object, the goal checks, the plot."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from training.tools.ins_stand.sweep import SweepResult, sweep_goal
from training.tools.ins_stand.trials import ProfileResult
from training.tools.ins_stand.variants import VARIANTS

LABELS = {spec.key: spec.label for spec in VARIANTS}
TILT_GOAL_DEG = 0.5
AHRS_UNCORRECTED = ("mahony", "madgwick")


def goal_check(results: list[ProfileResult], shipped: str = "paper") -> dict[str, Any]:
    """The bench's goals: walking tilt of the shipped chain (and of the paper's chain, I8 as
    printed) against the limit and the best ahrs filter, and what I4 is worth on turning."""
    by_name = {r.name: r for r in results}
    goal: dict[str, Any] = {}
    walking = by_name.get("walking")
    if walking is not None and "paper" in walking.scores:
        paper = walking.scores["paper"].tilt_rms_deg
        ahrs = {k: walking.scores[k].tilt_rms_deg for k in AHRS_UNCORRECTED if k in walking.scores}
        best = min(ahrs, key=ahrs.__getitem__) if ahrs else None
        goal["walking"] = {
            "paper_tilt_rms_deg": paper,
            "limit_deg": TILT_GOAL_DEG,
            "paper_under_limit": paper < TILT_GOAL_DEG,
            "best_ahrs_uncorrected": best,
            "best_ahrs_tilt_rms_deg": ahrs[best] if best else None,
            "paper_at_least_as_good": bool(best is None or paper <= ahrs[best]),
        }
        if shipped in walking.scores:
            tilt = walking.scores[shipped].tilt_rms_deg
            goal["walking"].update(
                {
                    "shipped": shipped,
                    "shipped_tilt_rms_deg": tilt,
                    "shipped_under_limit": tilt < TILT_GOAL_DEG,
                    "shipped_at_least_as_good": bool(best is None or tilt <= ahrs[best]),
                }
            )
    turning = by_name.get("turning")
    if turning is not None and {"paper", "paper_no_xaxis"} <= turning.scores.keys():
        with_i4 = turning.scores["paper"]
        without = turning.scores["paper_no_xaxis"]
        goal["turning"] = {
            "heading_drift_with_i4_deg_per_min": with_i4.heading_drift_deg_per_min,
            "heading_drift_without_i4_deg_per_min": without.heading_drift_deg_per_min,
            "i4_heading_effect_deg_per_min": without.heading_drift_deg_per_min
            - with_i4.heading_drift_deg_per_min,
            "tilt_rms_with_i4_deg": with_i4.tilt_rms_deg,
            "tilt_rms_without_i4_deg": without.tilt_rms_deg,
        }
    return goal


def sweep_json(sweep: SweepResult, shipped: str) -> dict[str, Any]:
    """The drift sweep: per profile and level, each variant's seed means and per-seed figures;
    the worst cases over the whole sweep; the goal per (profile, level)."""
    return {
        "profiles": {
            profile: {
                "motion_seconds": sweep.of_profile(profile)[0].motion_seconds,
                "levels": {
                    r.name: {
                        **r.level.to_dict(),
                        "drift_sigma_at_end_deg_s": math.degrees(r.sigma_end_rad_s),
                        "variants": {
                            key: {
                                "tilt_rms_deg": r.tilt_rms_deg(key),
                                "abs_heading_drift_deg_per_min": r.abs_heading_drift(key),
                                "per_seed": [vars(c) for c in cells],
                            }
                            for key, cells in r.cells.items()
                        },
                    }
                    for r in sweep.of_profile(profile)
                },
            }
            for profile in sweep.profiles
        },
        "seeds": sweep.seeds,
        "worst_case": {
            key: {"tilt_rms_deg": tilt, "abs_heading_drift_deg_per_min": drift}
            for key in sweep.variant_keys
            for tilt, drift in [sweep.worst(key)]
        },
        "goal": sweep_goal(sweep, shipped, TILT_GOAL_DEG),
    }


def to_json(
    results: list[ProfileResult],
    meta: dict[str, Any],
    sweep: SweepResult | None = None,
) -> dict[str, Any]:
    """One JSON-ready object with every figure of the tables (``drift_sweep`` if run)."""
    extra = {} if sweep is None else {"drift_sweep": sweep_json(sweep, meta["shipped"])}
    return {
        **meta,
        **extra,
        "profiles": {
            r.name: {
                "description": r.description,
                "motion_seconds": r.motion_seconds,
                "peak_rate_deg_s": r.peak_rate_deg_s,
                "peak_accel_m_s2": r.peak_accel_m_s2,
                "variants": {key: s.figures() for key, s in r.scores.items()},
            }
            for r in results
        },
        "goal": goal_check(results, meta.get("shipped", "paper")),
    }


def print_tables(results: list[ProfileResult], meta: dict[str, Any], console: Console) -> None:
    """One table per profile, the variants side by side on the same data, then the goals."""
    console.print(
        f"[bold]INS bench[/bold] (SPEC I5): seed {meta['seed']}, {meta['sample_hz']:g} Hz, "
        f"rest {meta['rest_s']:g} s then motion; sensor errors: {meta['sensor_errors']}"
    )
    for r in results:
        table = Table(
            title=f"{r.name}: {r.description}\n{r.motion_seconds:g} s, peak rate "
            f"{r.peak_rate_deg_s:.0f} deg/s, peak acceleration {r.peak_accel_m_s2:.2f} m/s^2",
            title_justify="left",
        )
        table.add_column("variant")
        table.add_column(escape("tilt RMS\n[deg]"), justify="right")
        table.add_column(escape("tilt max\n[deg]"), justify="right")
        table.add_column(escape("heading drift\n[deg/min]"), justify="right")
        table.add_column(escape("heading err\nat end [deg]"), justify="right")
        table.add_column(escape("rate out of\nrange [%]"), justify="right")
        for key, s in r.scores.items():
            table.add_row(
                LABELS.get(key, key),
                f"{s.tilt_rms_deg:.3f}",
                f"{s.tilt_max_deg:.3f}",
                f"{s.heading_drift_deg_per_min:+.2f}",
                f"{s.final_heading_error_deg:+.2f}",
                f"{100.0 * s.saturated_fraction:.1f}",
            )
        console.print(table)
    goal = goal_check(results, meta.get("shipped", "paper"))
    if "walking" in goal:
        w = goal["walking"]
        chains = [("paper", "paper's chain (I8 as printed)")]
        if "shipped" in w and w["shipped"] != "paper":
            chains.insert(0, ("shipped", f"shipped chain ({LABELS.get(w['shipped'])})"))
        for prefix, name in chains:
            ok = w[f"{prefix}_under_limit"] and w[f"{prefix}_at_least_as_good"]
            console.print(
                f"goal (walking): {name} tilt RMS {w[f'{prefix}_tilt_rms_deg']:.3f} deg "
                f"(limit {w['limit_deg']}), best ahrs on uncorrected rates "
                f"{w['best_ahrs_uncorrected']} {w['best_ahrs_tilt_rms_deg']:.3f} deg -> "
                f"{'met' if ok else 'NOT met'}"
            )
    if "turning" in goal:
        t = goal["turning"]
        console.print(
            "I4 on turning (full chain with vs without I4): heading drift "
            f"{t['heading_drift_with_i4_deg_per_min']:+.2f} vs "
            f"{t['heading_drift_without_i4_deg_per_min']:+.2f} deg/min, i.e. the cross-axis "
            f"error is worth {t['i4_heading_effect_deg_per_min']:+.2f} deg/min of heading "
            f"drift; tilt RMS {t['tilt_rms_with_i4_deg']:.3f} vs "
            f"{t['tilt_rms_without_i4_deg']:.3f} deg (isolate it: --sensor-errors "
            "cross_axis_only)"
        )


def _level_header(r: Any) -> str:
    level = r.level
    kind = "GM" if level.model == "gauss_markov" else "RW"
    return f"{r.name}\n{kind} {math.degrees(r.sigma_end_rad_s):.2f}°/s"


def print_sweep(sweep: SweepResult, shipped: str, console: Console) -> None:
    """Per profile two tables (tilt RMS, |heading drift|), variants by drift level; then the
    worst cases over the whole sweep and the goal."""
    seeds = ", ".join(str(s) for s in sweep.seeds)
    console.print(
        f"[bold]drift sweep[/bold]: profiles {', '.join(sweep.profiles)}, mean over seeds "
        f"{seeds}; GM = Gauss-Markov (tau 100 s), RW = random walk; the figure under each "
        "level is its 1-sigma drift per axis at the end of the run"
    )
    for profile in sweep.profiles:
        rows = sweep.of_profile(profile)
        for title, figure, fmt in (
            ("tilt RMS [deg]", "tilt", "{:.3f}"),
            ("|heading drift| [deg/min]", "drift", "{:.2f}"),
        ):
            table = Table(
                title=escape(f"drift sweep, {profile} ({rows[0].motion_seconds:g} s): {title}"),
                title_justify="left",
            )
            table.add_column("variant", no_wrap=True)
            for r in rows:
                table.add_column(_level_header(r), justify="right")
            table.add_column("worst", justify="right")
            for key in sweep.variant_keys:
                values = [
                    r.tilt_rms_deg(key) if figure == "tilt" else r.abs_heading_drift(key)
                    for r in rows
                ]
                worst = sweep.worst(key, profile)[0 if figure == "tilt" else 1]
                label = LABELS.get(key, key) + (" (shipped)" if key == shipped else "")
                table.add_row(label, *(fmt.format(v) for v in values), fmt.format(worst))
            console.print(table)
    table = Table(
        title="drift sweep: worst case over every profile and level", title_justify="left"
    )
    table.add_column("variant", no_wrap=True)
    table.add_column(escape("tilt RMS [deg]"), justify="right")
    table.add_column(escape("|heading drift| [deg/min]"), justify="right")
    for key in sweep.variant_keys:
        tilt, drift = sweep.worst(key)
        label = LABELS.get(key, key) + (" (shipped)" if key == shipped else "")
        table.add_row(label, f"{tilt:.3f}", f"{drift:.2f}")
    console.print(table)
    goal = sweep_goal(sweep, shipped, TILT_GOAL_DEG)
    verdicts = {shipped: "shipped_met_at_every_level", "paper": "paper_met_at_every_level"}
    for key, met in verdicts.items():
        failing = [
            name
            for name, row in goal["levels"].items()
            if key in row and not (row[key]["under_limit"] and row[key]["at_least_as_good_as_ahrs"])
        ]
        verdict = "met" if goal[met] else f"NOT met (levels {', '.join(failing)})"
        console.print(
            f"goal (sweep), {LABELS.get(key, key)}: tilt RMS < {TILT_GOAL_DEG} deg and <= the "
            f"best ahrs filter at every profile and level -> {verdict}"
        )


def plot(results: list[ProfileResult], path: str | Path) -> None:
    """Tilt error over time per variant, one panel per profile (matplotlib Agg)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(11, 3.2 * len(results)), squeeze=False)
    for ax, r in zip(axes[:, 0], results, strict=True):
        for key, s in r.scores.items():
            ax.plot(r.time_s, s.tilt_deg, label=LABELS.get(key, key), linewidth=0.8)
        ax.set_yscale("log")
        ax.set_ylim(1e-3, None)
        ax.set_title(f"{r.name}: {r.description}", fontsize=9)
        ax.set_ylabel("tilt error [deg]")
        ax.grid(True, which="both", alpha=0.3)
    axes[-1, 0].set_xlabel("motion time [s]")
    axes[0, 0].legend(fontsize=7, ncol=2, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
