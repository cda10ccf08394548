"""The README's tables reproduce: what they print is what their commands give today.

The corrector table ("The paper's corrector against the disturbances") once said paper
mode leaves 23.3 N of mutual force on flat ground where today's configs give 31.6 N. The
fast tests bind the table to its recorded aggregate (``docs/results/suite_aggregate.json``)
and show the check catches that stale row; the slow ones (``make results-check``) re-run the
cheapest tables' commands, the corrector table's flat and ``push_hard`` rows and the INS
bench's per-profile table, and compare every printed figure at its printed precision.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from training import cli

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
CORRECTOR_HEADER = "| scenario | falls: open-loop / paper / kajita |"
CORRECTOR_MODES = ("open-loop", "paper", "kajita")
INS_HEADER = "| variant | walking sway | turning at 28°/s |"
INS_PROFILES = ("walking", "turning", "slow_sweeps", "fast_swing", "robot_walk")
INS_VARIANTS = {  # the row's label as printed -> the bench's variant key
    "4 the paper's chain": "paper",
    "5 `ahrs` Mahony, I3 rates": "mahony",
    "5 `ahrs` Madgwick, I3 rates": "madgwick",
    "6 the rule's choice, shipped": "paper_online_bias",
}


def table_after(text: str, header: str) -> list[list[str]]:
    """The cells of the markdown table whose header line starts with ``header``."""
    lines = text.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith(header)]
    if len(starts) != 1:
        raise ValueError(f"{len(starts)} tables start with {header!r}")
    rows = []
    for line in lines[starts[0] + 2 :]:  # past the header and the |---| line
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip().strip("|").split("|")])
    return rows


def _value(printed: str) -> float:
    return float(printed.replace("**", "").replace("−", "-").strip())


def _stale(what: str, printed: str, measured: float) -> list[str]:
    """``[]`` when ``measured`` rounds to ``printed`` (at its printed decimals)."""
    text = printed.replace("**", "").strip()
    decimals = len(text.split(".")[1]) if "." in text else 0
    if abs(measured - _value(text)) <= 0.5 * 10.0**-decimals + 1e-9:
        return []
    return [f"{what}: README {text}, measured {measured:.{decimals + 2}f}"]


def corrector_row_stale(cells: list[str], aggregate: list[dict[str, Any]]) -> list[str]:
    """The printed figures of one corrector-table row that its aggregate does not give."""
    scenario = cells[0]
    rows = {(r["scenario"], r["mode"]): r for r in aggregate}
    by_mode = [rows[(scenario, mode)] for mode in CORRECTOR_MODES]
    stale: list[str] = []
    for mode, printed, row in zip(CORRECTOR_MODES, cells[1].split(" / "), by_mode, strict=True):
        falls = f"{round(row['fall_rate'] * row['episodes'])}/{row['episodes']}"
        if printed != falls:
            stale.append(f"{scenario} {mode} falls: README {printed}, measured {falls}")
    for column, key in ((2, "mutual_force_l_rms"), (4, "twist_l_rms"), (5, "rocking_rms_deg")):
        for mode, printed, row in zip(
            CORRECTOR_MODES, cells[column].split(" / "), by_mode, strict=True
        ):
            stale += _stale(f"{scenario} {mode} {key}", printed, row[key])
    ratio = by_mode[1]["mutual_force_l_rms"] / by_mode[0]["mutual_force_l_rms"]
    return stale + _stale(f"{scenario} paper / open-loop", cells[3], ratio)


def ins_row_stale(cells: list[str], profiles: dict[str, Any]) -> list[str]:
    """The printed figures of one INS-bench row that the bench's ``--json`` does not give."""
    label = next(name for name in INS_VARIANTS if cells[0].startswith(name))
    key = INS_VARIANTS[label]
    stale: list[str] = []
    for profile, cell in zip(INS_PROFILES, cells[1:], strict=True):
        tilt, drift = cell.split(" / ")
        figures = profiles[profile]["variants"][key]
        stale += _stale(f"{key} {profile} tilt", tilt, figures["tilt_rms_deg"])
        stale += _stale(f"{key} {profile} drift", drift, figures["heading_drift_deg_per_min"])
    return stale


def _recorded_aggregate() -> list[dict[str, Any]]:
    return json.loads((ROOT / "docs" / "results" / "suite_aggregate.json").read_text())


def test_the_tables_are_found() -> None:
    text = README.read_text(encoding="utf-8")
    corrector = table_after(text, CORRECTOR_HEADER)
    assert len(corrector) == 15 and corrector[0][0] == "flat"
    assert {row[0] for row in corrector} >= {"push_hard", "landing_errors_hard"}
    ins = table_after(text, INS_HEADER)
    assert len(ins) == len(INS_VARIANTS)
    assert all(any(row[0].startswith(n) for n in INS_VARIANTS) for row in ins)


def test_the_corrector_table_is_its_recorded_aggregate() -> None:
    aggregate = _recorded_aggregate()
    rows = table_after(README.read_text(encoding="utf-8"), CORRECTOR_HEADER)
    assert [problem for row in rows for problem in corrector_row_stale(row, aggregate)] == []


def test_the_stale_flat_row_is_caught() -> None:
    # the row the README printed before its re-measurement (commit 4e4a661's configs)
    old = (
        "| flat | 0/6 / 0/6 / 0/6 | 23.5 / 23.3 / 27.7 | 0.99 | 2.4 / 2.0 / 3.7 "
        "| 0.14 / 0.13 / 0.45 |"
    )
    cells = [cell.strip() for cell in old.strip("|").split("|")]
    problems = corrector_row_stale(cells, _recorded_aggregate())
    assert any("flat paper mutual_force_l_rms: README 23.3" in p for p in problems)
    assert any("paper / open-loop: README 0.99" in p for p in problems)
    assert not any("open-loop mutual" in p for p in problems)  # open loop's 23.5 still holds
    stale_falls = [cells[0], "0/6 / 1/6 / 0/6", *cells[2:]]
    stale = corrector_row_stale(stale_falls, _recorded_aggregate())
    assert any("paper falls: README 1/6, measured 0/6" in p for p in stale)


@pytest.mark.slow
def test_the_corrector_tables_flat_and_push_hard_rows_reproduce(tmp_path: Path) -> None:
    """The README's command for those two rows on today's configs (~2 min on 2 cores)."""
    out = tmp_path / "final"
    argv = ["evaluate", "--mode", *CORRECTOR_MODES, "--only", "flat", "push_hard"]
    assert cli.main([*argv, "--episodes", "6", "--out", str(out), "--json"]) == 0
    aggregate = json.loads((out / "aggregate.json").read_text())
    rows = table_after(README.read_text(encoding="utf-8"), CORRECTOR_HEADER)
    checked = [row for row in rows if row[0] in ("flat", "push_hard")]
    assert len(checked) == 2
    assert [problem for row in checked for problem in corrector_row_stale(row, aggregate)] == []


@pytest.mark.slow
def test_the_ins_bench_table_reproduces(capsys: pytest.CaptureFixture[str]) -> None:
    """``biped ins-bench`` (seed 0, 60 s profiles; ~1.5 min) against the README's table."""
    assert cli.main(["ins-bench", "--json"]) == 0
    profiles = json.loads(capsys.readouterr().out)["profiles"]
    rows = table_after(README.read_text(encoding="utf-8"), INS_HEADER)
    assert [problem for row in rows for problem in ins_row_stale(row, profiles)] == []
