"""A run's records across a kill and a resume (issue 27): one metrics row per rollout and one
validation row per due step, none repeated, none missing, wherever the kill fell.

Tiny in-process runs (one env, 64-step rollouts, validation on one short episode every
rollout, a checkpoint every two) on the short walk. A kill is an exception that is not
Ctrl-C: nothing is saved on the way out, the files are as the kill left them."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from training.train_config import TrainConfig

ROLLOUT = 64
TOTAL = 4 * ROLLOUT
EVERY_ROLLOUT = [ROLLOUT * k for k in range(1, 5)]


class Killed(Exception):
    """What ``kill -9`` would leave, without the process dying."""


def _config(short_configs: Path) -> TrainConfig:
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None},
            "timesteps": TOTAL,
            "n_envs": 1,
            "workers": 0,
            "ppo": {"n_steps": ROLLOUT, "batch_size": 32, "n_epochs": 1},
            "validation": {"only": ["val_flat"], "episodes": 1, "every_steps": ROLLOUT},
            "checkpoint_every_steps": 2 * ROLLOUT,
        }
    )


def _steps(out: Path, name: str) -> list[int]:
    with (out / name).open() as handle:
        return [int(float(row["timesteps"])) for row in csv.DictReader(handle)]


def _kill_at(monkeypatch: pytest.MonkeyPatch, method: str, call: int) -> None:
    """Kill in the ``call``-th call of ``RunCallbacks.method`` (of ``_checkpoint``: the
    ``call``-th periodic checkpoint, not a best model's save)."""
    from training.callbacks import RunCallbacks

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
    from training.ppo import train

    out = tmp_path / "run"
    train(_config(short_configs), 0, out)
    assert _steps(out, "metrics.csv") == EVERY_ROLLOUT
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT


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
    from training.ppo import train

    cfg, out = _config(short_configs), tmp_path / "run"
    _kill_at(monkeypatch, method, call)
    with pytest.raises(Killed):
        train(cfg, 0, out)
    monkeypatch.undo()
    result = train(cfg, 0, out, resume=True)
    assert result.timesteps == TOTAL
    assert _steps(out, "metrics.csv") == EVERY_ROLLOUT
    assert _steps(out, "validation.csv") == EVERY_ROLLOUT
