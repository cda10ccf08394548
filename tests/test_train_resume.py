"""Training's interrupt and resume: Ctrl-C saves a checkpoint and says how to resume; a run
killed before its first checkpoint starts again without repeating its metrics rows; a
resumed run's card has its real rate; the progress line counts to the configured total.

Tiny in-process runs (one env in the main process, 64-step rollouts, no validation) on the
short walk."""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml

from training.rl.train_config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
ROLLOUT = 64
TOTAL = 4 * ROLLOUT


def _tiny(short_configs: Path, **fields: Any) -> TrainConfig:
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None},
            "timesteps": TOTAL,
            "n_envs": 1,
            "workers": 0,
            "ppo": {"n_steps": ROLLOUT, "batch_size": 32, "n_epochs": 1},
            "validation": None,
            "checkpoint_every_steps": 10 * TOTAL,  # none before the end
            **fields,
        }
    )


def _metric_steps(out: Path) -> list[int]:
    with (out / "metrics.csv").open() as handle:
        return [int(float(row["timesteps"])) for row in csv.DictReader(handle)]


def _interrupt_at_rollout_end(monkeypatch: pytest.MonkeyPatch, rollout: int) -> None:
    """Ctrl-C as the ``rollout``-th rollout ends (before its metrics row is written)."""
    from training.rl.callbacks import RunCallbacks

    original = RunCallbacks._on_rollout_end
    ended = {"count": 0}

    def on_rollout_end(self: RunCallbacks) -> None:
        ended["count"] += 1
        if ended["count"] == rollout:
            raise KeyboardInterrupt
        original(self)

    monkeypatch.setattr(RunCallbacks, "_on_rollout_end", on_rollout_end)


def test_ctrl_c_saves_a_checkpoint_and_the_resume_finishes_the_run(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    from training.rl.ppo import TrainingInterrupted, train

    cfg, out = _tiny(short_configs), tmp_path / "run"
    _interrupt_at_rollout_end(monkeypatch, rollout=3)
    with pytest.raises(TrainingInterrupted) as interrupted:
        train(cfg, 0, out)
    # two rollouts learned: the checkpoint counts their steps, the third is collected again
    assert interrupted.value.timesteps == 2 * ROLLOUT
    assert f"biped train --resume {out}" in str(interrupted.value)
    state = json.loads((out / "checkpoint" / "state.json").read_text())
    assert state["timesteps"] == 2 * ROLLOUT and state["wall_s"] > 0
    card = json.loads((out / "run_card.json").read_text())
    assert card["status"] == "interrupted"
    assert [s["from_timesteps"] for s in card["segments"]] == [0]
    assert _metric_steps(out) == [ROLLOUT, 2 * ROLLOUT]
    capsys.readouterr()

    monkeypatch.undo()
    result = train(cfg, 0, out, resume=True)
    assert result.timesteps == TOTAL
    assert _metric_steps(out) == [ROLLOUT * k for k in range(1, 5)]  # each rollout once
    card = json.loads((out / "run_card.json").read_text())
    assert card["status"] == "finished"
    # what code each part of the run trained on: the start, and the resume at its checkpoint
    assert [s["from_timesteps"] for s in card["segments"]] == [0, 2 * ROLLOUT]
    # the run's real rate: its steps over its wall time, both sessions
    assert card["wall_s"] > state["wall_s"]
    assert card["steps_per_s"] == pytest.approx(TOTAL / card["wall_s"])
    # the progress line counts towards the configured total, from where the run resumed
    progress = capsys.readouterr().err
    assert f"train: {3 * ROLLOUT}/{TOTAL} steps" in progress
    assert f"train: {TOTAL}/{TOTAL} steps" in progress


def test_a_run_killed_before_its_first_checkpoint_starts_again_cleanly(
    short_configs: Path, tmp_path: Path
) -> None:
    """What a kill before the first checkpoint leaves (a running card, rows, a best model
    of that attempt, no checkpoint): the resume starts from scratch, every rollout's row
    once, no best/ of the dead attempt."""
    from training.rl.ppo import train
    from training.rl.run_card import write_run_card

    cfg, out = _tiny(short_configs), tmp_path / "run"
    out.mkdir()
    write_run_card(out, cfg, 0, begins_at=0, status="running")
    write_run_card(out, cfg, 0, begins_at=ROLLOUT, status="running")  # a resume, then the kill
    (out / "metrics.csv").write_text(
        "timesteps,wall_s,episodes,ep_rew_mean,ep_len_mean,fps\n"
        f"{ROLLOUT},1.0,0,nan,nan,64.0\n{2 * ROLLOUT},2.0,0,nan,nan,64.0\n"
    )
    (out / "validation.csv").write_text(
        "timesteps,wall_s,score,fall_rate,steps_on_plan,mutual_force_l_rms\n64,1.0,1.9,0,4,20\n"
    )
    (out / "best").mkdir()
    (out / "best" / "state.json").write_text(json.dumps({"timesteps": 64, "score": 1.9}))
    result = train(cfg, 0, out, resume=True)
    assert result.timesteps == TOTAL
    assert _metric_steps(out) == [ROLLOUT * k for k in range(1, 5)]
    assert (out / "validation.csv").read_text().splitlines() == [
        "timesteps,wall_s,score,fall_rate,steps_on_plan,mutual_force_l_rms"
    ]
    assert not (out / "best").exists() and result.best_score is None
    card = json.loads((out / "run_card.json").read_text())
    assert [s["from_timesteps"] for s in card["segments"]] == [0]  # a new run, a new list


@pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")
def test_an_experiments_runs_inside_a_repository_record_its_clean_commit(
    tmp_path: Path,
) -> None:
    """An experiment committed in the repository it runs from (docs/results/...), its runs
    reading the experiment's own committed configs/ copy: the second run's card names the
    commit, not '+dirty' from the first run's checkpoints; a change to the copy the runs
    read is still '+dirty'; a run alone there is dirty by the experiment's other runs."""
    from conftest import write_short_configs

    from training.rl.ppo import train

    repo = tmp_path / "repo"
    experiment = repo / "docs" / "results" / "step"
    configs = write_short_configs(experiment / "configs")
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@example.org"]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "add", "."], check=True)
    subprocess.run([*git, "commit", "-q", "-m", "the experiment's configs"], check=True)
    head = subprocess.run(
        [*git, "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    cfg = _tiny(configs, timesteps=ROLLOUT)

    def card_commit(seed: int, **within: Path) -> str:
        result = train(cfg, seed, experiment / "runs" / f"hybrid-{seed}", **within)
        card = json.loads((result.out / "run_card.json").read_text())
        assert card["segments"] == [{"from_timesteps": 0, "commit": card["provenance"]["commit"]}]
        return str(card["provenance"]["commit"])

    assert card_commit(0, within=experiment) == head
    assert card_commit(1, within=experiment) == head  # hybrid-0's files are the experiment's
    gait = configs / "gait.yaml"
    committed = gait.read_text()
    gait.write_text(committed + "# edited after the commit\n")
    assert card_commit(2, within=experiment) == f"{head}+dirty"
    gait.write_text(committed)
    assert card_commit(3) == f"{head}+dirty"  # alone: the other runs are changes


def test_the_commit_ignores_an_experiments_output_but_the_configs_it_reads(
    tmp_path: Path,
) -> None:
    from training.rl.run_card import outputs_beside

    experiment = tmp_path / "step"
    for path in ("configs/scenarios", "runs/hybrid-0", "evaluation"):
        (experiment / path).mkdir(parents=True)
    (experiment / "compare.json").write_text("{}")
    (experiment / "configs" / "gait.yaml").write_text("")
    aside = outputs_beside(experiment, experiment / "configs" / "scenarios")
    assert aside == [experiment / "compare.json", experiment / "evaluation",
                     experiment / "runs", experiment / "configs" / "gait.yaml"]  # fmt: skip
    assert outputs_beside(experiment / "runs", tmp_path / "elsewhere") == [experiment / "runs"]


def test_truncating_at_zero_keeps_the_header_only(tmp_path: Path) -> None:
    from training.rl.callbacks import _truncate_after

    path = tmp_path / "metrics.csv"
    path.write_text("timesteps,score\n1024,1.0\n2048,1.5\n")
    _truncate_after(path, 0)
    assert path.read_text().splitlines() == ["timesteps,score"]


def test_a_resumed_progress_line_counts_to_the_total_at_its_own_rate() -> None:
    import io

    from training.common.progress import Progress

    stream = io.StringIO()
    progress = Progress("train", 400, "steps", stream=stream, initial=200)
    assert progress.text().startswith("train: 200/400 steps (50%")
    progress.update(300)
    assert "train: 300/400 steps (75%" in stream.getvalue()
    with pytest.raises(ValueError, match="initial"):
        Progress("train", 400, initial=500)


def _sigint_as_in_a_terminal() -> None:
    """SIGINT's default action in the child: a shell without job control starts a
    background command (this test run, say) with SIGINT ignored, and children inherit it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
def test_ctrl_c_in_biped_train_prints_how_to_resume_without_a_traceback(
    short_configs: Path, tmp_path: Path
) -> None:
    """A real SIGINT to the whole process group of ``biped train`` (the main process and
    its two env worker processes, as a terminal's Ctrl-C sends it) once a checkpoint
    exists: exit status 130, the resume command, no traceback from any process; the
    resume then finishes the run."""
    cfg = _tiny(short_configs, n_envs=2, workers=None, checkpoint_every_steps=2 * ROLLOUT)
    cfg = TrainConfig.from_mapping({**cfg.to_dict(), "timesteps": 200 * ROLLOUT})
    config = tmp_path / "train.yaml"
    config.write_text(yaml.safe_dump(cfg.to_dict()))
    out = tmp_path / "run"
    command = [sys.executable, "-m", "training.cli", "train", "--config", str(config)]
    process = subprocess.Popen(
        [*command, "--out", str(out)], cwd=ROOT, env={**os.environ, "MUJOCO_GL": "egl"},
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
        preexec_fn=_sigint_as_in_a_terminal,
    )  # fmt: skip
    deadline = time.monotonic() + 300
    while not (out / "checkpoint").is_dir() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert (out / "checkpoint").is_dir(), "no checkpoint before the deadline"
    time.sleep(1.0)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr[-2000:]
    assert "Traceback" not in stderr, stderr[-3000:]
    assert f"resume with: biped train --resume {out}" in stderr
    steps = json.loads((out / "checkpoint" / "state.json").read_text())["timesteps"]
    assert steps > 0 and steps % (2 * ROLLOUT) == 0  # a rollout boundary
    assert _metric_steps(out) == [2 * ROLLOUT * k for k in range(1, len(_metric_steps(out)) + 1)]


def test_ctrl_c_in_an_experiment_says_how_to_resume_the_experiment(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    """Ctrl-C while ``biped compare`` trains a run: the run's checkpoint is kept and the
    message resumes the experiment, not only that run; any other command's Ctrl-C is one
    line, exit status 130, without a traceback."""
    import training.commands.compare as compare
    import training.commands.walk as walk
    from training import cli
    from training.rl.ppo import TrainingInterrupted

    run = tmp_path / "experiment" / "runs" / "hybrid-0"

    def interrupted(*_: Any, **__: Any) -> Path:
        raise TrainingInterrupted(run, 128, "checkpoint at 128 of 256 steps saved")

    monkeypatch.setattr(compare, "compare", interrupted)
    config = ROOT / "configs" / "compare" / "quick.yaml"
    out = tmp_path / "experiment"
    assert cli.main(["compare", "--config", str(config), "--out", str(out)]) == 130
    error = capsys.readouterr().err
    assert "interrupted in hybrid-0: checkpoint at 128 of 256 steps saved" in error
    assert f"resume the experiment with: biped compare --config {config} --out {out} --resume" in (
        error
    )

    def ctrl_c(*_: Any, **__: Any) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(walk, "walk_once", ctrl_c)
    assert cli.main(["walk", "--seconds", "0.1"]) == 130
    assert capsys.readouterr().err == "biped walk: interrupted\n"


def test_a_save_killed_between_its_renames_is_put_back(tmp_path: Path) -> None:
    """save_atomically renames the old directory aside, then the new one in: a kill between
    leaves no checkpoint/ but a complete .partial (the newer) and .previous; a kill before
    the second rename of a first save, .partial alone. The newer complete one comes back."""
    from training.rl.run_files import (
        MODEL_FILE,
        NORMALISATION_FILE,
        STATE_FILE,
        recover_interrupted_saves,
    )

    def save(directory: Path, steps: int, complete: bool = True) -> None:
        """As save_atomically writes: the model, the statistics, then state.json (whole)."""
        directory.mkdir(parents=True)
        for name in (MODEL_FILE, NORMALISATION_FILE):
            (directory / name).write_bytes(b"saved")
        if complete:
            (directory / STATE_FILE).write_text(json.dumps({"timesteps": steps}))

    out = tmp_path / "run"
    save(out / "checkpoint.previous", 128)
    save(out / "checkpoint.partial", 192)
    save(out / "best.previous", 64)
    save(out / "best.partial", 192, complete=False)  # killed before its state: not taken
    save(out / "final", 256)
    assert recover_interrupted_saves(out) == ["checkpoint", "best"]
    assert json.loads((out / "checkpoint" / STATE_FILE).read_text())["timesteps"] == 192
    assert json.loads((out / "best" / STATE_FILE).read_text())["timesteps"] == 64
    assert recover_interrupted_saves(out) == []


def test_a_run_killed_after_its_final_save_is_finished_by_a_resume(
    short_configs: Path, tmp_path: Path
) -> None:
    """final/ saved, the card not yet 'finished' (a kill between): not a finished run, so
    an experiment resumes it; the resume has nothing to learn and marks it finished."""
    from training.rl.ppo import train
    from training.rl.run_files import run_finished

    cfg, out = _tiny(short_configs), tmp_path / "run"
    train(cfg, 0, out)
    assert run_finished(out)
    card = json.loads((out / "run_card.json").read_text())
    (out / "run_card.json").write_text(json.dumps({**card, "status": "running"}))
    assert not run_finished(out)
    rows = _metric_steps(out)
    result = train(cfg, 0, out, resume=True)
    assert result.timesteps == TOTAL and run_finished(out)
    assert _metric_steps(out) == rows


def test_ctrl_c_during_an_update_saves_the_policy_as_the_update_began(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C in the second update, after one of its two minibatch steps: the checkpoint
    holds the policy as it was when the rollout being learned from began (64 steps), not
    the parameters part-way through the update, which the resume does again."""
    import torch

    from training.rl.callbacks import RunCallbacks
    from training.rl.ppo import TrainingInterrupted, train
    from training.rl.run_files import load_model

    at_start: dict[int, dict[str, torch.Tensor]] = {}
    starting = RunCallbacks._on_rollout_start

    def on_rollout_start(self: RunCallbacks) -> None:
        starting(self)
        at_start[self.num_timesteps] = {
            k: v.detach().clone() for k, v in self.model.policy.state_dict().items()
        }

    stepping = torch.optim.Adam.step
    steps = {"n": 0}

    def step(self: torch.optim.Adam, *args, **kwargs):
        steps["n"] += 1
        if steps["n"] == 4:  # update 1: steps 1-2; update 2: step 3 applied, then Ctrl-C
            raise KeyboardInterrupt
        return stepping(self, *args, **kwargs)

    monkeypatch.setattr(RunCallbacks, "_on_rollout_start", on_rollout_start)
    monkeypatch.setattr(torch.optim.Adam, "step", step)
    with pytest.raises(TrainingInterrupted) as interrupted:
        train(_tiny(short_configs), 0, tmp_path / "run")
    monkeypatch.undo()
    assert interrupted.value.timesteps == ROLLOUT
    saved = load_model(tmp_path / "run" / "checkpoint" / "model.zip", device="cpu")
    for name, value in saved.policy.state_dict().items():
        assert torch.equal(value, at_start[ROLLOUT][name]), name
