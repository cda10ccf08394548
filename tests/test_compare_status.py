"""``biped compare --status``: an experiment's state read back from hand-made run files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from training.cli import main
from training.experiments.compare import snapshot_configs
from training.experiments.compare_config import CompareConfig
from training.experiments.compare_status import experiment_status, format_status

TWO = {"only": ["val_flat", "val_push_severe"], "episodes": 1, "every_steps": 500}
ONE = {"only": ["val_flat"], "episodes": 1, "every_steps": 500}
EXPERIMENT = {
    "name": "status",
    "seeds": [0, 1],
    "timesteps": 1000,
    "arms": [
        {"name": "hybrid", "train": "train/hybrid.yaml", "overrides": {"validation": TWO}},
        {"name": "learned", "train": "train/learned.yaml", "overrides": {"validation": ONE}},
    ],
}


def _checkpoint(directory: Path, steps: int) -> None:
    directory.mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.pkl"):
        (directory / name).write_bytes(b"")
    (directory / "state.json").write_text(json.dumps({"timesteps": steps, "seed": 0}))


def _rows(path: Path, header: str, rows: list[str]) -> None:
    path.write_text("\n".join([header, *rows]) + "\n")


@pytest.fixture
def experiment(tmp_path: Path) -> Path:
    """hybrid-0 finished (1000 steps in 2 s, validated at 500 and 1000); learned-0 saved at
    400 and trained to 600 in 3 s; hybrid-1 killed before its first checkpoint (trained to
    100); learned-1 not begun."""
    out = tmp_path / "experiment"
    out.mkdir()
    cfg = CompareConfig.from_mapping(EXPERIMENT)
    (out / "compare.json").write_text(json.dumps(cfg.to_dict()))
    snapshot_configs(out)
    metrics = "timesteps,wall_s,episodes,ep_rew_mean,ep_len_mean,fps,action_std"
    validation = "timesteps,wall_s,score,fall_rate"
    finished = out / "runs" / "hybrid-0"
    _checkpoint(finished / "final", 1000)
    (finished / "run_card.json").write_text(json.dumps({"status": "finished"}))
    _rows(finished / "metrics.csv", metrics, ["500,1,1,1,1,1,1", "1000,2,2,1,1,1,1"])
    _rows(finished / "validation.csv", validation, ["500,1,1.0,0.5", "1000,2,1.5,0.0"])
    interrupted = out / "runs" / "learned-0"
    _checkpoint(interrupted / "checkpoint", 400)
    _rows(interrupted / "metrics.csv", metrics, ["600,3,1,1,1,1,1"])
    _rows(interrupted / "validation.csv", validation, ["500,2,1.0,1.0"])
    killed = out / "runs" / "hybrid-1"
    killed.mkdir()
    _rows(killed / "metrics.csv", metrics, ["100,1,1,1,1,1,1"])
    return out


def test_status_counts_what_a_resume_keeps_and_what_is_left(experiment: Path) -> None:
    status = experiment_status(experiment)
    assert [r.name for r in status.runs] == ["hybrid-0", "learned-0", "hybrid-1", "learned-1"]
    finished, interrupted, killed, untouched = status.runs
    assert finished.finished and finished.saved == 1000
    assert not interrupted.finished and (interrupted.saved, interrupted.trained) == (400, 600)
    assert (killed.saved, killed.trained) == (0, 100)
    assert untouched.saved == untouched.trained == 0
    # the evaluation: paper, kajita, open loop and the 4 runs on the copied suite's episodes
    from envs.scenarios import load_suite

    suite = load_suite(experiment / "configs" / "scenarios" / "severe.yaml")
    assert status.evaluation_episodes == 7 * sum(s.episodes for s in suite.scenarios)
    assert f"evaluation: 0 of {status.evaluation_episodes} episodes recorded" in (
        format_status(status)
    )
    # each arm's own validation: hybrid 2 scenarios x 1 episode, learned 1 x 1
    assert [r.validation_episodes for r in status.runs] == [2, 1, 2, 1]
    # left: learned-0 from its checkpoint (600), hybrid-1 from 0 (its 100 are lost), learned-1
    assert status.steps_left == 600 + 1000 + 1000
    # hybrid's runs: 1100 steps in 3 s; learned's: 600 in 3 s
    assert status.steps_per_s("hybrid") == pytest.approx(1100 / 3)
    assert status.steps_per_s("learned") == pytest.approx(600 / 3)
    expected = 600 / 200 + 1000 / (1100 / 3) + 1000 / 200
    assert status.seconds_left == pytest.approx(expected)
    text = format_status(status)
    assert "| hybrid-0 | finished | 1/2 @ 500, 0/2 @ 1k |" in text
    assert "| learned-0 | checkpoint 400 of 1k (trained to 600) | 1/1 @ 500 |" in text
    assert "| hybrid-1 | no checkpoint yet (trained to 100; a resume restarts it) | - |" in text
    assert "| learned-1 | not begun | - |" in text
    assert "1 of 4 runs finished; 3k steps left" in text
    assert "(hybrid 367, learned 200)" in text


def test_an_arm_not_yet_begun_is_reckoned_at_every_runs_rate(tmp_path: Path) -> None:
    """Nothing of learned has run: its two runs are reckoned at hybrid's 100 steps/s, the
    only rate there is (2 x 1000 + hybrid-1's 1000 steps: 30 s)."""
    out = tmp_path / "experiment"
    out.mkdir()
    (out / "compare.json").write_text(json.dumps(CompareConfig.from_mapping(EXPERIMENT).to_dict()))
    run = out / "runs" / "hybrid-0"
    _checkpoint(run / "final", 1000)
    _rows(run / "metrics.csv", "timesteps,wall_s", ["1000,10"])
    status = experiment_status(out)
    assert status.steps_per_s("learned") is None
    assert status.seconds_left == pytest.approx(3000 / 100)
    assert [r.validation_episodes for r in status.runs] == [0] * 4  # no configs copied yet
    assert "about 0.0 h" in format_status(status)


def test_status_from_the_command_line_and_its_errors(experiment: Path, capsys) -> None:
    assert main(["compare", "--out", str(experiment), "--status"]) == 0
    assert "| hybrid-0 | finished |" in capsys.readouterr().out
    assert main(["compare", "--out", str(experiment.parent), "--status"]) == 2
    assert "no compare.json" in capsys.readouterr().err
    assert main(["compare", "--status"]) == 2
    assert "--status needs --out" in capsys.readouterr().err
    assert main(["compare", "--out", str(experiment)]) == 2
    assert "--config is needed" in capsys.readouterr().err
    assert main(["compare", "--out", str(experiment), "--status", "--resume"]) == 2
    assert "leave out --config and --resume" in capsys.readouterr().err


def test_a_reader_that_stops_early_gets_no_traceback(experiment: Path) -> None:
    """``biped compare --status | head -1``: a reader gone before the table is written; the
    command ends quietly with status 141 (as a shell reports SIGPIPE), no BrokenPipeError,
    not even the one Python reports when it flushes stdout at exit."""
    import subprocess
    import sys

    script = (
        "import sys, time\nfrom training.cli import main\ntime.sleep(1.0)\n"
        f"sys.exit(main(['compare', '--out', {str(experiment)!r}, '--status']))"
    )
    biped = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert biped.stdout is not None and biped.stderr is not None
    biped.stdout.close()  # the reader is gone before the table is written
    errors = biped.stderr.read().decode()
    assert biped.wait() == 141, errors
    assert "BrokenPipeError" not in errors and "Traceback" not in errors


def test_a_broken_pipe_that_is_not_stdout_is_an_error(monkeypatch) -> None:
    """A worker's pipe breaking is not the reader going away: it surfaces as itself."""
    from training.commands import compare as command

    def broken(args: object) -> int:
        raise BrokenPipeError("a worker's pipe")

    monkeypatch.setattr(command, "run", broken)
    with pytest.raises(BrokenPipeError, match="a worker's pipe"):
        main(["compare", "--status"])


def test_a_run_killed_between_final_and_its_card_is_trained_but_not_finished(
    experiment: Path,
) -> None:
    """hybrid-0's final/ is saved but its card still says running (a kill between the two):
    not finished, nothing left to train, and the state says the resume finishes it."""
    card = experiment / "runs" / "hybrid-0" / "run_card.json"
    card.write_text(json.dumps({"status": "running"}))
    status = experiment_status(experiment)
    hybrid = status.runs[0]
    assert not hybrid.finished and hybrid.saved == 1000
    assert status.steps_left == 600 + 1000 + 1000  # as when it was finished
    assert "| hybrid-0 | trained, not yet marked finished (a resume finishes it) |" in (
        format_status(status)
    )


def test_the_evaluation_count_reads_records_not_torn_lines(experiment: Path) -> None:
    evaluation = experiment / "evaluation"
    evaluation.mkdir()
    record = json.dumps({"mode": "paper", "scenario": "flat", "seed": 0})
    (evaluation / "episodes.jsonl").write_text(f"{record}\n{record[:9]}\n{record}\n")
    assert experiment_status(experiment).evaluated_episodes == 2
