"""The command-line jobs: their output contracts, the evaluation's bookkeeping."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from envs.scenarios import load_suite
from training import cli
from training.evaluate import aggregate, episode_list, read_records

SUITE = Path(__file__).resolve().parents[1] / "configs" / "scenarios" / "suite.yaml"


def _record(scenario: str, mode: str, seed: int, fell: bool, mutual: float) -> dict:
    figures = dict.fromkeys(
        (
            "steps_taken",
            "steps_on_plan",
            "tilt_rms_deg",
            "attitude_error_rms_deg",
            "mutual_force_l_peak",
            "twist_l_rms",
            "moment_n_rms",
            "rocking_rms_deg",
            "slip_m",
        ),
        1.0,
    )
    return {
        "scenario": scenario,
        "mode": mode,
        "seed": seed,
        "fell": fell,
        "mutual_force_l_rms": mutual,
        **figures,
    }


def test_aggregate_fall_rate_and_spread_by_hand() -> None:
    records = [
        _record("a", "paper", 0, True, 10.0),
        _record("a", "paper", 1, False, 20.0),
        _record("a", "paper", 2, False, 30.0),
        _record("a", "open-loop", 0, True, 5.0),
    ]
    rows = {(r["scenario"], r["mode"]): r for r in aggregate(records)}
    paper = rows[("a", "paper")]
    assert paper["episodes"] == 3
    assert paper["fall_rate"] == pytest.approx(1 / 3)
    assert paper["mutual_force_l_rms"] == pytest.approx(20.0)
    assert paper["mutual_force_l_rms_std"] == pytest.approx(10.0)  # sample std of 10, 20, 30
    assert rows[("a", "open-loop")]["mutual_force_l_rms_std"] == 0.0


def test_interrupted_results_file_keeps_every_whole_line(tmp_path: Path) -> None:
    path = tmp_path / "episodes.jsonl"
    whole = json.dumps(_record("a", "paper", 0, False, 1.0))
    path.write_text(whole + "\n" + whole[: len(whole) // 2])  # killed mid-write
    assert len(read_records(path)) == 1


def test_unknown_scenario_is_named() -> None:
    with pytest.raises(ValueError, match="no_such"):
        episode_list(load_suite(SUITE), ["paper"], ["no_such"], 1)


def test_bad_command_and_bad_config_give_clear_errors(capsys, tmp_path: Path) -> None:
    assert cli.main(["no-such-command"]) == 2
    assert "unknown command" in capsys.readouterr().err
    (tmp_path / "gait.yaml").write_text("step_time: -1\n")
    assert cli.main(["walk", "--config-dir", str(tmp_path), "--seconds", "0.1"]) == 2
    assert "step_time" in capsys.readouterr().err


def test_walk_json_has_every_figure(capsys) -> None:
    assert cli.main(["walk", "--seconds", "1", "--json", "--mode", "paper"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in (
        "steps_taken",
        "steps_on_plan",
        "fell",
        "mean_speed",
        "attitude_error_rms_deg",
        "foot_force_error_rms_pct",
        "quality",
        "phases",
    ):
        assert key in report
    assert report["mode"] == "paper" and report["ticks"] == 100
    assert math.isfinite(report["attitude_error_rms_deg"])


@pytest.mark.slow
def test_evaluate_resume_does_no_work_twice(tmp_path: Path, capsys) -> None:
    args = [
        "evaluate",
        "--mode",
        "open-loop",
        "--only",
        "flat",
        "--episodes",
        "1",
        "--seconds",
        "1",
        "--jobs",
        "1",
        "--out",
        str(tmp_path),
        "--json",
    ]
    assert cli.main(args) == 0
    first = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    assert cli.main([*args, "--resume"]) == 0
    out = capsys.readouterr().out
    assert "1 already done" in out
    assert json.loads(out.split("\n", 1)[1]) == first
    assert len(read_records(tmp_path / "episodes.jsonl")) == 1


@pytest.mark.slow
def test_demo_runs_end_to_end(tmp_path: Path) -> None:
    """The README's first command, shortened: every stage runs and leaves its outputs."""
    args = ["demo", "--out", str(tmp_path), "--episodes", "1", "--seconds", "2"]
    assert cli.main(args) == 0
    assert (tmp_path / "walk.png").stat().st_size > 1000
    assert (tmp_path / "evaluate.png").exists()
    assert len(read_records(tmp_path / "evaluate" / "episodes.jsonl")) == 9


def test_unknown_scenario_name_is_a_clear_cli_error(capsys) -> None:
    args = ["walk", "--scenario", str(SUITE), "--name", "no_such_scenario"]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert "no_such_scenario" in err and "known:" in err


@pytest.mark.slow
def test_evaluation_does_not_depend_on_the_number_of_jobs(tmp_path: Path, capsys) -> None:
    def aggregate_with(jobs: int) -> list:
        out = tmp_path / f"jobs{jobs}"
        args = [
            "evaluate",
            "--mode",
            "paper",
            "--only",
            "push_mild",
            "landing_errors_hard",
            "--episodes",
            "2",
            "--seconds",
            "3",
            "--jobs",
            str(jobs),
            "--out",
            str(out),
        ]
        assert cli.main(args) == 0
        capsys.readouterr()
        records = read_records(out / "episodes.jsonl")
        for record in records:
            record.pop("wall_time")
        return sorted(records, key=lambda r: (r["scenario"], r["seed"]))

    assert aggregate_with(1) == aggregate_with(2)
