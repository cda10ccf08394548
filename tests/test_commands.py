"""The command-line jobs: their output contracts, the evaluation's bookkeeping."""

from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import shutil
import subprocess
from importlib import metadata
from pathlib import Path

import pytest

from envs.correction_stage import MODES
from envs.resources import CONFIG_DIR
from envs.scenarios import load_suite
from training import cli
from training.common.display import MODE_COLOURS, scenario_figure
from training.experiments.aggregate import FIGURES, aggregate
from training.experiments.evaluate import episode_list, read_records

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
    # provenance: which configuration and which commit made these figures
    source = report["provenance"]
    assert source["config_dir"] == str(CONFIG_DIR.resolve())
    assert source["version"] == metadata.version("biped-fts-ins")
    assert re.fullmatch(r"[0-9a-f]{4,40}(\+dirty)?|unknown", source["commit"])
    if shutil.which("git") and source["commit"] != "unknown":
        head = subprocess.run(
            ["git", "-C", str(CONFIG_DIR), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        assert source["commit"].split("+")[0] == head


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


def test_evaluate_walks_more_seeds_at_the_levels_named(tmp_path: Path, capsys) -> None:
    """``--episodes-by-level severe=3`` over ``--episodes 1``: an experiment's severe rows
    walked again on their own seeds (first_seed + i), the flat scenario on one; a bad
    LEVEL=N is refused naming it."""
    args = ["evaluate", "--mode", "open-loop", "--suite", str(CONFIG_DIR / "scenarios" /
            "suite.yaml"), "--only", "flat", "push_severe", "--episodes", "1",
            "--episodes-by-level", "severe=3", "--seconds", "0.2", "--jobs", "1",
            "--out", str(tmp_path), "--json"]  # fmt: skip
    assert cli.main(args) == 0
    suite = load_suite(CONFIG_DIR / "scenarios" / "suite.yaml")
    seeds: dict[str, list[int]] = {}
    for record in read_records(tmp_path / "episodes.jsonl"):
        seeds.setdefault(record["scenario"], []).append(int(record["seed"]))
    first = suite.scenario("push_severe").first_seed
    assert seeds == {"flat": [suite.scenario("flat").first_seed],
                     "push_severe": [first, first + 1, first + 2]}  # fmt: skip
    capsys.readouterr()
    with pytest.raises(SystemExit):
        cli.main(["evaluate", "--episodes-by-level", "severe=0"])
    assert "'severe=0': N must be a whole number >= 1" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_runs_end_to_end(tmp_path: Path) -> None:
    """The README's first command, shortened: every stage runs and leaves its outputs."""
    args = ["demo", "--out", str(tmp_path), "--episodes", "1", "--seconds", "2"]
    assert cli.main(args) == 0
    assert (tmp_path / "walk.png").stat().st_size > 1000
    assert (tmp_path / "evaluate.png").exists()
    assert len(read_records(tmp_path / "evaluate" / "episodes.jsonl")) == 9


@pytest.mark.parametrize(("base", "modes"), [("paper-step", ["paper", "paper-step"]),
                                             ("paper", ["paper"]), (None, ["paper"])])  # fmt: skip
def test_the_demo_walks_a_shipped_hybrid_beside_the_mode_it_walks_over(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, base: str | None, modes: list[str]
) -> None:
    """A hybrid over the capture-point stepper is shown against paper and paper-step (the
    gate's own baseline); a card from before the base was a choice is a hybrid over paper."""
    from training.tools import demo

    shipped = tmp_path / "hybrid"
    shipped.mkdir()
    (shipped / "model.zip").write_bytes(b"")
    env = {} if base is None else {"hybrid_base": base}
    card = {"config": {"env": {}}, "env_resolved": env}
    (shipped / "run_card.json").write_text(json.dumps(card))
    monkeypatch.setattr(demo, "SHIPPED_HYBRID", shipped)
    title, args = demo.demo_steps(tmp_path / "out", episodes=1, seconds=1.0)[-1]
    assert title.startswith("5/5")
    assert args[args.index("--mode") + 1 : args.index("--model")] == modes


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


PUSH_SCENARIO = """
name: test_pushes
scenarios:
  - name: early_pushes
    families:
      - family: push
        force_n: 40.0
        duration_s: 0.05
        azimuth_deg: 90.0
        start_s: 0.1
        repeat_period_s: 0.25
"""


def test_walk_reports_push_times_directions_and_provenance(tmp_path: Path, capsys) -> None:
    """The table says when and toward where each push of the walked time came, and its source."""
    scenario = tmp_path / "pushes.yaml"
    scenario.write_text(PUSH_SCENARIO)
    args = ["walk", "--seconds", "0.5", "--no-phases", "--scenario", str(scenario)]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    # pushes start at 0.10 and 0.35 s in the 0.5 s walked (0.60 s is after it), toward +y
    rows = [line for line in out.splitlines() if "left" in line and "torso" in line]
    assert len(rows) == 2
    assert "0.10" in rows[0] and "0.15" in rows[0] and "0.35" in rows[1]
    assert all(" 90 " in row and " 40 " in row for row in rows)
    assert "0.60" not in out
    assert str(CONFIG_DIR.resolve()) in out and "commit" in out
    assert cli.main([*args, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert [e["start_s"] for e in report["push_events"]] == pytest.approx([0.1, 0.35])
    assert [e["azimuth_deg"] for e in report["push_events"]] == pytest.approx([90.0, 90.0])


def test_walk_frame_at_the_asked_size_and_time(tmp_path: Path, capsys) -> None:
    import imageio.v2 as imageio

    frame = tmp_path / "frame.png"
    args = ["walk", "--seconds", "0.3", "--no-phases", "--size", "64x48", "--json"]
    assert cli.main([*args, "--frame", str(frame), "--frame-time", "0.2"]) == 0
    captured = capsys.readouterr()
    assert "30/30 ticks" in captured.err  # the progress line, on stderr (stdout is the JSON)
    outputs = json.loads(captured.out)["outputs"]
    assert outputs == {"frame": {"path": str(frame), "plan_time_s": 0.2, "size": "64x48"}}
    assert imageio.imread(frame).shape[:2] == (48, 64)


@pytest.mark.slow
def test_walk_video_and_frame_paths_are_printed(tmp_path: Path, capsys) -> None:
    import imageio.v2 as imageio

    video, frame = tmp_path / "walk.mp4", tmp_path / "frame.png"
    args = ["walk", "--seconds", "0.4", "--no-phases", "--size", "64x48"]
    args += ["--video", str(video), "--frame", str(frame), "--frame-time", "0.3"]
    assert cli.main(args) == 0
    captured = capsys.readouterr()
    assert "40/40 ticks" in captured.err
    assert f"video: {video} (20 frames, 0.40 s at 50 fps, 64x48)" in captured.out
    assert f"frame: {frame} (plan time 0.30 s, 64x48)" in captured.out
    reader = imageio.get_reader(video)
    assert reader.count_frames() == 20 and tuple(reader.get_meta_data()["size"]) == (64, 48)
    reader.close()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--size", "320x241"], "even"),
        (["--size", "big"], "WIDTHxHEIGHT"),
        (["--frame-time", "0.1"], "--frame-time needs --frame"),
        (["--frame", "x.png", "--frame-time", "5"], "after the end of the walk (0.2 s)"),
    ],
)
def test_walk_rendering_options_are_checked(extra: list[str], message: str, capsys) -> None:
    try:
        code = cli.main(["walk", "--seconds", "0.2", *extra])
    except SystemExit as exit_:  # argparse's own errors
        code = int(exit_.code or 0)
    assert code == 2
    assert message in capsys.readouterr().err


def test_version_is_the_installed_distributions(capsys) -> None:
    assert cli.main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"biped {metadata.version('biped-fts-ins')}"


@pytest.mark.parametrize("command", list(cli.COMMANDS))
def test_help_shows_every_default(command: str, capsys, monkeypatch) -> None:
    """Every option with a default says it in --help (walk's --mode: open-loop)."""
    monkeypatch.setenv("COLUMNS", "400")  # no wrapping inside long default paths
    with pytest.raises(SystemExit) as exit_:
        cli.main([command, "--help"])
    assert exit_.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    parser = argparse.ArgumentParser()
    importlib.import_module(cli.COMMANDS[command][0]).add_arguments(parser)
    for action in parser._actions:
        default = action.default
        if not action.option_strings or default in (None, False, argparse.SUPPRESS):
            continue
        shown = " ".join(map(str, default)) if isinstance(default, list) else str(default)
        if action.type is not None and isinstance(default, str) and action.type is not str:
            shown = default  # parsed from its text (walk --size 320x240)
        assert f"(default: {shown})" in text, action.dest
    if command == "walk":
        assert "(default: open-loop)" in text


def _rows(modes: list[str], falls: bool) -> list[dict]:
    records = [
        _record(scenario, mode, seed, falls and seed == 0, 10.0 + seed)
        for mode in modes
        for scenario in ("flat", "push_hard")
        for seed in range(3)
    ]
    return aggregate(records)


def _bars(fig, panel: int) -> dict[str, tuple]:
    from matplotlib.container import BarContainer

    containers = [c for c in fig.axes[panel].containers if isinstance(c, BarContainer)]
    return {c.get_label(): c.patches[0].get_facecolor() for c in containers}


def test_a_mode_has_one_colour_whatever_the_mode_order() -> None:
    from matplotlib.colors import to_rgba

    one = scenario_figure(_rows(["paper", "open-loop", "kajita"], True), "mutual_force_l_rms")
    two = scenario_figure(_rows(["kajita", "open-loop", "paper"], True), "mutual_force_l_rms")
    for fig in (one, two):
        for panel in (0, 1):
            bars = _bars(fig, panel)
            assert set(bars) == {"open-loop", "paper", "kajita"}
            for mode, colour in bars.items():
                assert colour == to_rgba(MODE_COLOURS[mode])
    assert [t.get_text() for t in one.axes[0].get_legend().get_texts()] == [
        t.get_text() for t in two.axes[0].get_legend().get_texts()
    ]
    # every mode, including those still to come, has its own colour
    assert set(MODES) <= set(MODE_COLOURS)
    assert len({MODE_COLOURS[m] for m in MODES}) == len(MODES)


def test_fall_rate_panel_without_falls_has_a_percent_axis() -> None:
    fig = scenario_figure(_rows(["paper", "open-loop"], False), "twist_l_rms")
    low, high = fig.axes[1].get_ylim()
    assert low == 0.0 and high >= 100.0
    labels = [t.get_text() for t in fig.axes[1].texts]
    assert labels and set(labels) == {"0/3"}  # each bar says "no falls in 3" instead of nothing


def test_bad_metric_names_the_known_metrics(capsys, tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main(["evaluate", "--metric", "no_such", "--plot", str(tmp_path / "p.png")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "no_such" in err and all(name in err for name in FIGURES)
    args = ["evaluate", "--metric", "slip_m", "--out", str(tmp_path / "o"), "--only", "flat"]
    assert cli.main(args) == 2
    assert "--plot" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before any work


def test_frame_asked_after_a_fall_is_the_last_tick_and_says_so(tmp_path: Path, capsys) -> None:
    scenario = tmp_path / "shove.yaml"
    scenario.write_text(
        "name: shove\nscenarios:\n  - name: shove\n    families:\n      - family: push\n"
        "        force_n: 400.0\n        duration_s: 0.2\n        azimuth_deg: 0\n"
        "        start_s: 0.3\n"
    )
    frame = tmp_path / "f.png"
    args = ["walk", "--seconds", "1", "--scenario", str(scenario), "--json", "--size", "32x32"]
    assert cli.main([*args, "--frame", str(frame), "--frame-time", "0.9"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["fell"] and report["walked_s"] < 0.9
    out = report["outputs"]["frame"]
    assert out["plan_time_s"] == pytest.approx(report["walked_s"])
    assert "fell before the frame time 0.90 s" in out["note"]
    assert frame.exists()
