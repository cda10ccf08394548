"""A resumed training run counts its steps on from its checkpoint (training/rl/ppo.py ``train``):
it ends at the configured total, its metrics rows go on from the checkpoint without a
repeat or a gap, and its final model says the total. In process and in one env, so the fast
tier catches what only the slow kill-and-resume test (tests/test_train.py) did."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from training.rl.ppo import train
from training.rl.run_files import CHECKPOINT, FINAL, STATE_FILE
from training.rl.train_config import TrainConfig


def _config(short_configs: Path, timesteps: int) -> TrainConfig:
    return TrainConfig.from_mapping(
        {"mode": "hybrid", "env": {"config_dir": str(short_configs), "disturbances": None},
         "timesteps": timesteps, "n_envs": 1, "workers": 0, "validation": None,
         "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
         "checkpoint_every_steps": 64}
    )  # fmt: skip


def _steps(out: Path) -> list[int]:
    with (out / "metrics.csv").open() as handle:
        return [int(float(row["timesteps"])) for row in csv.DictReader(handle)]


def test_a_resumed_run_goes_on_from_its_checkpoint_to_the_total(
    short_configs: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run"
    first = train(_config(short_configs, 128), 1, out)
    assert first.timesteps == 128
    assert json.loads((out / CHECKPOINT / STATE_FILE).read_text())["timesteps"] == 128
    assert _steps(out) == [64, 128]
    resumed = train(_config(short_configs, 256), 1, out, resume=True)
    assert resumed.timesteps == 256
    assert _steps(out) == [64, 128, 192, 256]
    assert json.loads((out / FINAL / STATE_FILE).read_text())["timesteps"] == 256


def test_an_interrupt_right_after_a_resume_counts_from_the_resume(tmp_path) -> None:
    """Ctrl-C before the resumed run has learned a rollout: the interrupt's record is the
    resume point's (its steps and its wall time so far), not zero and not a crash."""
    import json
    from types import SimpleNamespace

    from training.rl.callbacks import RunCallbacks
    from training.rl.ppo import _save_interrupted
    from training.rl.train_config import TrainConfig

    cfg = TrainConfig.from_mapping({"mode": "hybrid", "n_envs": 1, "timesteps": 10_000})
    venv = SimpleNamespace(normalize_obs=lambda obs: obs)
    callbacks = RunCallbacks(
        cfg, seed=0, out=tmp_path, venv=venv, elapsed_before=12.5, resumed_at=4096
    )
    assert (callbacks.learned_timesteps, callbacks.learned_wall_s) == (4096, 12.5)
    interrupted = _save_interrupted(None, venv, callbacks, cfg, 0, tmp_path, done=4096)
    card = json.loads((tmp_path / "run_card.json").read_text())
    assert card["status"] == "interrupted" and card["wall_s"] == 12.5
    assert "nothing saved" in interrupted.saved
