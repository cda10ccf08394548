"""The paired comparison of two contenders by level (``training/experiments/paired_modes.py``), on
crafted records whose answer is known by hand."""

from __future__ import annotations

import numpy as np
import pytest

from training.experiments.paired_modes import paired_rows


def _records(mode: str, falls: dict[tuple[str, int], bool]) -> list[dict]:
    return [{"mode": mode, "scenario": s, "seed": k, "fell": f} for (s, k), f in falls.items()]


def test_saved_lost_and_the_exact_sign_test() -> None:
    levels = {"push_severe": "severe", "tiles_severe": "severe", "flat": "nominal"}
    paper = {("push_severe", k): k < 3 for k in range(6)} | {
        ("tiles_severe", k): k < 2 for k in range(6)
    }
    step = {("push_severe", k): False for k in range(6)} | {
        ("tiles_severe", k): k in (1, 4) for k in range(6)
    }
    paper |= {("flat", k): False for k in range(6)}
    step |= {("flat", k): False for k in range(6)}
    rows = paired_rows(
        _records("paper", paper)
        + _records("paper-step", step)
        + [
            {"mode": "paper-step", "scenario": "flat", "seed": 9, "fell": True}  # unpaired
        ],
        levels,
        reference="paper",
        contender="paper-step",
        rng=np.random.default_rng(0),
    )
    nominal, severe = rows
    assert nominal["level"] == "nominal" and nominal["episodes"] == 6
    assert severe["episodes"] == 12
    # paper falls in push 0,1,2 and tiles 0,1; the stepper in tiles 1,4
    assert severe["paper falls"].startswith("5/12") and severe["paper-step falls"].startswith(
        "2/12"
    )
    assert (severe["saved"], severe["lost"]) == (4, 1)
    # exact two-sided sign test: P(X <= 1 or X >= 4), X ~ B(5, 1/2) = 12/32
    assert severe["sign test p"] == pytest.approx(12 / 32)
    assert severe["Δ falls (points)"] == pytest.approx(100 * (2 - 5) / 12)
    low, high = (float(v) for v in severe["95 % interval"].strip("[]").split(","))
    assert low <= severe["Δ falls (points)"] <= high
    # Wilson's interval of 5/12, by its formula
    z = 1.959963984540054
    p, n = 5 / 12, 12
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert (
        severe["paper falls"]
        == f"5/12 [{100 * (centre - half):.0f}, {100 * (centre + half):.0f} %]"
    )
    assert nominal["sign test p"] == 1.0 and nominal["Δ falls (points)"] == 0.0


def test_no_common_episode_is_named() -> None:
    with pytest.raises(ValueError, match="no episode walked by both"):
        paired_rows(
            _records("paper", {("flat", 0): False}),
            {"flat": "nominal"},
            reference="paper",
            contender="paper-step",
            rng=np.random.default_rng(0),
        )


def test_each_scenario_against_the_same_seeds_without_its_disturbance() -> None:
    from training.experiments.paired_modes import scenario_pairs

    def record(mode, scenario, seed, fell, force):
        return {
            "mode": mode,
            "scenario": scenario,
            "seed": seed,
            "fell": fell,
            "mutual_force_l_rms": force,
        }

    records = [
        record("paper", "flat", 0, False, 30.0),
        record("paper", "flat", 1, False, 31.0),
        record("paper", "flat", 2, True, 99.0),
        record("paper", "fault", 0, True, 80.0),
        record("paper", "fault", 1, False, 36.0),
        record("paper", "fault", 2, False, 40.0),
        record("paper", "fault", 3, True, 1.0),  # no flat episode of seed 3: not paired
        record("kajita", "fault", 0, False, 1.0),  # kajita walked no flat: no row
    ]
    (row,) = scenario_pairs(records, baseline="flat", contenders=["paper", "kajita"])
    assert row["episodes"] == 3 and row["falls"] == "1/3" and row["falls on flat"] == "1/3"
    assert row["fell with"] == 1 and row["fell without"] == 1
    assert row["Δ mutual F_l, N (both stood)"] == pytest.approx(36.0 - 31.0)
