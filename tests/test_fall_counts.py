"""The demo's fall counts: Wilson intervals, paired counts, and the line on what n allows.

The Wilson limits below are worked by hand from the formula (z = 1.959964 for 95 %):
    (p + z²/2n ∓ z √(p(1 − p)/n + z²/4n²)) / (1 + z²/n).
1/2: centre 0.5, half-width 1.959964/2.920729 · √(0.125 + 0.240091) = 0.405473,
     so [0.094527, 0.905473];
2/2: centre 1.960365/2.920729 = 0.671193, half-width 0.671059 · √0.240091 = 0.328807,
     so [0.342386, 1] (and 0/2 is [0, 0.657614] by symmetry): 0/2 and 2/2 overlap.
n = 6: 0/6 is [0, 0.390334]; 4/6 starts at 0.299994 (overlaps), 5/6 at 0.436497 (not).
n = 10: 5/10 ends at 0.763; 10/10 starts at 0.7225 (overlap). n = 12: 6/12 ends at
0.746217, 12/12 starts at 0.757507 (disjoint): 50 % from 100 % needs 12 episodes.
"""

from __future__ import annotations

import pytest

from training.experiments.fall_counts import (
    episodes_per_scenario,
    episodes_to_tell_half_from_all,
    fall_rows,
    smallest_told_apart,
    what_n_allows,
)


def test_two_episodes_cannot_tell_half_from_all() -> None:
    line = what_n_allows(2)
    assert line.startswith("2 episodes per scenario")
    assert "1/2 falls has the 95 % interval [9 %, 91 %]" in line
    assert "cannot tell 50 % from 100 %" in line
    assert "needs 12 episodes per scenario" in line
    assert smallest_told_apart(2) is None


def test_six_episodes_tell_zero_only_from_five() -> None:
    assert smallest_told_apart(6) == 5
    line = what_n_allows(6)
    assert "3/6 falls has the 95 % interval [19 %, 81 %]" in line
    assert "5/6 or more" in line


def test_half_from_all_needs_twelve_episodes() -> None:
    assert episodes_to_tell_half_from_all() == 12
    assert "needs" not in what_n_allows(12)


def _record(mode: str, scenario: str, seed: int, fell: bool) -> dict[str, object]:
    return {"mode": mode, "scenario": scenario, "seed": seed, "fell": fell}


def test_rows_pair_the_same_seeds_against_paper() -> None:
    records = [
        _record("hybrid:hybrid@100,000", "push_severe", 0, False),
        _record("hybrid:hybrid@100,000", "push_severe", 1, True),
        _record("paper", "push_severe", 0, True),
        _record("paper", "push_severe", 1, True),
        _record("paper", "flat", 0, False),
        _record("paper", "flat", 1, False),
        _record("hybrid:hybrid@100,000", "flat", 0, False),
        _record("hybrid:hybrid@100,000", "flat", 1, True),
    ]
    rows = fall_rows(records)
    assert [(r["scenario"], r["contender"]) for r in rows] == [
        ("push_severe", "paper"),
        ("push_severe", "hybrid:hybrid@100,000"),
        ("flat", "paper"),
        ("flat", "hybrid:hybrid@100,000"),
    ]
    paper, hybrid = rows[0], rows[1]
    assert paper["falls"] == "2/2" and paper["Wilson 95 %"] == "[34 %, 100 %]"
    assert hybrid["falls"] == "1/2" and hybrid["Wilson 95 %"] == "[9 %, 91 %]"
    assert paper["paired vs paper"] == "-"
    assert hybrid["paired vs paper"] == "both 1, only paper 1, only this 0 (of 2)"
    assert rows[2]["Wilson 95 %"] == "[0 %, 66 %]"
    assert rows[3]["paired vs paper"] == "both 0, only paper 0, only this 1 (of 2)"
    assert episodes_per_scenario(records) == 2


def test_no_records_is_a_named_error() -> None:
    with pytest.raises(ValueError, match="no episode records"):
        episodes_per_scenario([])
