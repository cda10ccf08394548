"""PPO training: config errors, the zero start, reproducibility, kill-and-resume, compare.

The slow ones run tiny budgets (a few hundred steps) on a short walk.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from envs.resources import CONFIG_DIR, MODELS_DIR
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.experiments.compare_config import CompareConfig
from training.rl.policy import policy_episode
from training.rl.train_config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
LANDING = Scenario.from_mapping(
    {"name": "landing_test", "families": [{"family": "landing_errors", "position_m": 0.004}]}
)


def _tiny(short_configs: Path, **fields: Any) -> TrainConfig:
    data = {
        "mode": "hybrid",
        "env": {"config_dir": str(short_configs)},
        "timesteps": 512,
        "n_envs": 2,
        "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 2},
        "validation": {"only": ["val_flat"], "episodes": 1, "every_steps": 256},
        "checkpoint_every_steps": 128,
        **fields,
    }
    cfg = TrainConfig.from_mapping(data)
    cfg.check_files()
    return cfg


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"timestep": 10}, "timestep"),  # unknown key
        ({"n_envs": "two"}, "n_envs"),  # wrong type
        ({"mode": "paper"}, "mode"),  # nothing to learn
        ({"env": {"mode": "learned"}}, "env.mode"),  # contradiction
        ({"ppo": {"n_steps": 100, "batch_size": 64}}, "batch_size"),  # does not divide
        ({"validation": {"suite": "scenarios/nope.yaml"}}, "validation.suite"),  # missing file
        ({"validation": {"only": ["val_nope"]}}, "validation.only"),
        ({"env": {"disturbances": "disturbances/nope.yaml"}}, "env.disturbances"),
        ({"n_envs": 2, "workers": 3}, "workers"),  # a worker without an env
        ({"workers": -1}, "workers"),
    ],
)
def test_bad_train_config_names_the_field(tmp_path: Path, change: dict, field: str) -> None:
    file = tmp_path / "train.yaml"
    base = yaml.safe_load((CONFIG_DIR / "train" / "hybrid.yaml").read_text())
    file.write_text(yaml.safe_dump({**base, **change}))
    with pytest.raises(ConfigError, match=field.split(".")[-1]):
        TrainConfig.load(file)


def test_workers_default_keeps_one_process_per_env() -> None:
    """``workers`` unset is the layout before it existed: one SubprocVecEnv process per env
    (one env in-process; SB3's class, Ctrl-C held through its pipe exchanges); set, it
    counts the processes the envs are spread over."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from training.rl.ctrl_c import CtrlCSafeSubprocVecEnv
    from training.rl.ppo import vectorise
    from training.rl.vec_env import BatchedSubprocVecEnv

    assert TrainConfig.load(CONFIG_DIR / "train" / "hybrid.yaml").workers is None
    base = {"mode": "hybrid", "ppo": {"n_steps": 128, "batch_size": 64}}
    processes = {
        (1, None): 1, (3, None): 3, (8, 2): 2, (8, 0): 1, (8, 8): 8,
    }  # fmt: skip
    for (n_envs, workers), expected in processes.items():
        cfg = TrainConfig.from_mapping({**base, "n_envs": n_envs, "workers": workers})
        assert cfg.processes == expected
    assert issubclass(CtrlCSafeSubprocVecEnv, SubprocVecEnv)
    kinds = {(None, 1): DummyVecEnv, (None, 2): CtrlCSafeSubprocVecEnv, (0, 2): DummyVecEnv}
    kinds |= {(1, 2): BatchedSubprocVecEnv}
    for (workers, n_envs), kind in kinds.items():
        venv = vectorise([_Pendulum()] * n_envs, workers, "forkserver")
        try:
            assert type(venv) is kind and venv.num_envs == n_envs
        finally:
            venv.close()


class _Pendulum:
    def __call__(self) -> Any:
        import gymnasium as gym

        return gym.make("Pendulum-v1")


def test_shipped_train_and_compare_configs_load() -> None:
    for file in (CONFIG_DIR / "train").glob("*.yaml"):
        cfg = TrainConfig.load(file)
        assert file.stem.startswith(cfg.mode) or file.stem == "demo", file
    for file in (CONFIG_DIR / "compare").glob("*.yaml"):
        cfg = CompareConfig.load(file)
        # against paper, or against the analytic mode its hybrids refine (paper-step)
        bases = {cfg.train_config(a, CONFIG_DIR).env_fields().get("hybrid_base") for a in cfg.arms}
        assert cfg.reference in {"paper", *bases} and len(cfg.seeds) >= 1, file


def test_fresh_hybrid_policy_is_the_paper_corrector(short_configs: Path) -> None:
    """Zero-initialised action net: the deterministic action is exactly 0, so a fresh hybrid
    model's episode equals paper-only's bit for bit (issue: residual starts at zero)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.rl.ppo import build_model

    cfg = _tiny(short_configs, n_envs=1)
    fields = cfg.env_fields() | {"disturbances": None}
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**fields)]))
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    hybrid = BipedWalkEnv(**fields)
    paper = BipedWalkEnv(**(fields | {"mode": "paper"}))

    def act(obs: np.ndarray) -> np.ndarray:
        action, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        assert not np.any(action)
        return np.asarray(action, dtype=np.float32)

    learned = policy_episode(hybrid, act, LANDING, seed=2)
    analytic = policy_episode(paper, lambda obs: np.zeros(12, np.float32), LANDING, seed=2)
    assert {**learned, "mode": ""} == {**analytic, "mode": ""}
    # and the exploration noise starts small: std = exp(log_std_init)
    std = np.exp(model.policy.log_std.detach().numpy())  # type: ignore[operator]
    np.testing.assert_allclose(std, np.exp(cfg.policy.log_std_init), rtol=1e-6)


def _metrics_without_clock(out: Path) -> list[dict[str, str]]:
    import csv

    with (out / "metrics.csv").open() as handle:
        return [
            {k: v for k, v in r.items() if k not in ("wall_s", "fps")}
            for r in csv.DictReader(handle)
        ]


@pytest.mark.slow
def test_same_config_and_seed_train_the_same(short_configs: Path, tmp_path: Path) -> None:
    """Reproducibility: two tiny runs of one config and seed give the same metrics.csv and
    validation records (clock columns aside), and the same final weights."""
    from training.rl.ppo import train

    cfg = _tiny(short_configs)
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        train(cfg, 3, out)
    assert _metrics_without_clock(outs[0]) == _metrics_without_clock(outs[1])
    validations = [(o / "validation.csv").read_text().splitlines() for o in outs]
    strip = [[line.split(",", 2)[0] + line.split(",", 2)[2] for line in v] for v in validations]
    assert strip[0] == strip[1]
    from stable_baselines3 import PPO

    weights = [PPO.load(o / "final" / "model.zip").policy.state_dict() for o in outs]
    for key in weights[0]:
        np.testing.assert_array_equal(weights[0][key].numpy(), weights[1][key].numpy())
    card = json.loads((outs[0] / "run_card.json").read_text())
    assert card["status"] == "finished" and card["seed"] == 3
    assert {"commit", "config_dir", "version"} <= set(card["provenance"])
    assert card["steps_per_s"] > 0 and "stable-baselines3" in card["packages"]


@pytest.mark.slow
def test_killed_run_resumes_to_the_same_step_count(short_configs: Path, tmp_path: Path) -> None:
    """SIGKILL a training process after its first checkpoint, resume it: it finishes at
    the configured total with a loadable model."""
    cfg = _tiny(short_configs, timesteps=2048, checkpoint_every_steps=256)
    config = tmp_path / "train.yaml"
    config.write_text(yaml.safe_dump(cfg.to_dict()))
    out = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    command = [sys.executable, "-m", "training.cli", "train", "--config", str(config)]
    process = subprocess.Popen(
        [*command, "--out", str(out), "--seed", "1"], cwd=ROOT, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 300
    state = out / "checkpoint" / "state.json"
    while not state.is_file() and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.2)
    assert state.is_file(), "no checkpoint before the deadline"
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    killed_at = json.loads(state.read_text())["timesteps"]
    assert 0 < killed_at < cfg.timesteps
    done = subprocess.run(
        [sys.executable, "-m", "training.cli", "train", "--resume", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    final = json.loads((out / "final" / "state.json").read_text())
    assert cfg.timesteps <= final["timesteps"] < cfg.timesteps + 256  # one rollout's rounding
    from training.rl.policy import SavedPolicy

    policy = SavedPolicy(out / "final")
    assert policy(np.zeros(20, np.float32)).shape == (12,)


def test_worker_seeds_of_different_runs_never_meet() -> None:
    """Runs of seeds 0-9 with 2 or 4 workers: no two workers share a reset seed (episode
    stream); a resume takes a block of its own."""
    from training.rl.ppo import worker_seed

    for n_envs in (2, 4):
        blocks = [{worker_seed(seed, n_envs) + i for i in range(n_envs)} for seed in range(10)]
        assert len(set().union(*blocks)) == 10 * n_envs
        resumed = {worker_seed(3, n_envs, 50_000) + i for i in range(n_envs)}
        assert not resumed & set().union(*blocks)


def test_resume_drops_rows_logged_after_the_checkpoint(tmp_path: Path) -> None:
    from training.rl.callbacks import _truncate_after

    path = tmp_path / "metrics.csv"
    path.write_text("timesteps,score\n1024,1.0\n2048,1.5\n3072,1.2\n")
    _truncate_after(path, 2048)
    assert path.read_text().splitlines() == ["timesteps,score", "1024,1.0", "2048,1.5"]


def test_a_model_without_run_card_is_an_error(tmp_path: Path) -> None:
    from training.rl.policy import SavedPolicy

    shipped = MODELS_DIR / "hybrid" / "model.zip"
    (tmp_path / "model").mkdir()
    shutil.copy(shipped, tmp_path / "model" / "model.zip")
    with pytest.raises(FileNotFoundError, match="run_card"):
        SavedPolicy(tmp_path / "model")
    policy = SavedPolicy(MODELS_DIR / "hybrid")
    assert policy.mode == "hybrid" and policy.env_fields["residual"]["max_translation"] == 0.003
