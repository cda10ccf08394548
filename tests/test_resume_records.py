"""A run's records across a kill and a resume (issue 27): one metrics row per rollout and one
validation row per due step, none repeated, none missing, wherever the kill fell.

Tiny in-process runs (one env, 64-step rollouts, validation on one short episode every
rollout, a checkpoint every two) on the short walk. A kill is an exception that is not
Ctrl-C: nothing is saved on the way out, the files are as the kill left them."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
from test_train_resume import ROLLOUT, TOTAL, _tiny  # the tiny in-process run

from training.rl.train_config import TrainConfig

EVERY_ROLLOUT = [ROLLOUT * k for k in range(1, 5)]


class Killed(Exception):
    """What ``kill -9`` would leave, without the process dying."""


def _config(short_configs: Path) -> TrainConfig:
    return _tiny(
        short_configs,
        validation={"only": ["val_flat"], "episodes": 1, "every_steps": ROLLOUT},
        checkpoint_every_steps=2 * ROLLOUT,
    )


def _steps(out: Path, name: str) -> list[int]:
    with (out / name).open() as handle:
        return [int(float(row["timesteps"])) for row in csv.DictReader(handle)]


def _kill_at(monkeypatch: pytest.MonkeyPatch, method: str, call: int) -> None:
    """Kill in the ``call``-th call of ``RunCallbacks.method`` (of ``_checkpoint``: the
    ``call``-th periodic checkpoint, not a best model's save)."""
    from training.rl.callbacks import RunCallbacks

    original = getattr(RunCallbacks, method)
    calls = {"n": 0}

    def killed(self: RunCallbacks, *args, **kwargs):
        if method != "_checkpoint" or args[0] == "checkpoint":
            calls["n"] += 1
        if calls["n"] == call:
            raise Killed(f"{method} #{call}")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(RunCallbacks, method, killed)


def test_an_uninterrupted_run_validates_each_due_step_once(
    short_configs: Path, tmp_path: Path
) -> None:
    """The last step is due (a multiple of every_steps) and is the end of training too: one
    row there, not two (the old end-of-training validation repeated it)."""
    from training.rl.ppo import train

    out = tmp_path / "run"
    train(_config(short_configs), 0, out)
    assert _steps(out, "metrics.csv") == EVERY_ROLLOUT
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT
    # the exploration std of each rollout: the first collected at log_std_init = -2
    with (out / "metrics.csv").open() as handle:
        stds = [float(row["action_std"]) for row in csv.DictReader(handle)]
    assert stds[0] == pytest.approx(math.exp(-2.0), rel=1e-6)
    assert all(0.05 < s < 0.5 for s in stds)


def test_a_file_from_before_a_column_keeps_its_own_header(tmp_path: Path) -> None:
    from training.rl.callbacks import METRICS, _Csv

    path = tmp_path / "metrics.csv"
    path.write_text("timesteps,wall_s,episodes,ep_rew_mean,ep_len_mean,fps\n64,1.0,0,1.0,2.0,64\n")
    sink = _Csv(path, METRICS)
    sink.write({"timesteps": 128, "wall_s": 2.0, "episodes": 1, "ep_rew_mean": 1.5,
                "ep_len_mean": 3.0, "fps": 64.0, "action_std": 0.1})  # fmt: skip
    sink.close()
    lines = path.read_text().splitlines()
    assert lines[0] == "timesteps,wall_s,episodes,ep_rew_mean,ep_len_mean,fps"
    assert lines[-1] == "128,2.0,1,1.5,3.0,64.0"


@pytest.mark.parametrize(
    ("method", "call"),
    [
        ("validate", 3),  # in the validation at 192, after the checkpoint at 128
        ("validate", 2),  # in the validation at 128, before its checkpoint
        ("_on_rollout_end", 3),  # as the rollout to 192 ends, before its metrics row
        ("_checkpoint", 1),  # in the periodic checkpoint at 128, after its validation
    ],
    ids=["validation-after-checkpoint", "validation-before-checkpoint", "rollout-end",
         "checkpoint"],
)  # fmt: skip
def test_a_killed_and_resumed_run_has_every_row_once(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, method: str, call: int
) -> None:
    from training.rl.ppo import train

    cfg, out = _config(short_configs), tmp_path / "run"
    _kill_at(monkeypatch, method, call)
    with pytest.raises(Killed):
        train(cfg, 0, out)
    monkeypatch.undo()
    result = train(cfg, 0, out, resume=True)
    assert result.timesteps == TOTAL
    assert _steps(out, "metrics.csv") == EVERY_ROLLOUT
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT


def test_a_kill_after_a_best_model_is_saved_leaves_a_checkpoint_at_least_as_new(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Validation at 192 steps, between the periodic checkpoints at 128 and 256; a kill
    right after its best/ is saved. The checkpoint a resume starts from is at 192 (saved
    before the validation), so best/ is never from steps the resume trains again; the
    resumed run has every row once, and best/ is the best row's."""
    import json

    from training.rl.callbacks import RunCallbacks
    from training.rl.ppo import train

    cfg, out = _config(short_configs), tmp_path / "run"
    original = RunCallbacks._checkpoint

    def killed_after_best(self: RunCallbacks, name: str, score: float | None = None) -> None:
        original(self, name, score)
        if name == "best" and self.num_timesteps == 3 * ROLLOUT:
            raise Killed("after best/ at 192")

    monkeypatch.setattr(RunCallbacks, "_checkpoint", killed_after_best)
    with pytest.raises(Killed):
        train(cfg, 0, out)
    monkeypatch.undo()
    best = json.loads((out / "best" / "state.json").read_text())
    resume_from = json.loads((out / "checkpoint" / "state.json").read_text())
    assert best["timesteps"] == 3 * ROLLOUT <= resume_from["timesteps"]
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT[:2]  # its row not yet written
    train(cfg, 0, out, resume=True)
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT
    with (out / "validation.csv").open() as handle:
        rows = [(int(float(r["timesteps"])), float(r["score"])) for r in csv.DictReader(handle)]
    best = json.loads((out / "best" / "state.json").read_text())
    top = max(score for _, score in rows)
    assert best["score"] == top
    assert best["timesteps"] == max(step for step, score in rows if score == top)  # ties: later


def test_a_best_model_from_steps_a_resume_discards_is_removed(tmp_path: Path, capsys) -> None:
    """A run saved before the checkpoint preceded every validation may hold a best/ past its
    checkpoint: resumed at 128 it goes (said aloud); resumed at 192 it stays."""
    import json
    from types import SimpleNamespace

    from training.rl.callbacks import RunCallbacks

    cfg = TrainConfig.from_mapping({"mode": "hybrid", "n_envs": 1, "timesteps": 10_000})
    venv = SimpleNamespace(normalize_obs=lambda obs: obs)
    for resumed_at, kept in ((3 * ROLLOUT, True), (2 * ROLLOUT, False)):
        (tmp_path / "best").mkdir(exist_ok=True)
        (tmp_path / "best" / "state.json").write_text(
            json.dumps({"timesteps": 3 * ROLLOUT, "score": 1.9})
        )
        callbacks = RunCallbacks(cfg, 0, tmp_path, venv, 0.0, resumed_at=resumed_at)
        callbacks.close()
        assert (tmp_path / "best").exists() is kept
        assert callbacks.best_score == (1.9 if kept else None)
    assert "saved past the checkpoint at 128 steps" in capsys.readouterr().out
