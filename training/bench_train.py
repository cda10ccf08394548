"""``biped bench train``: PPO's env steps/s on the biped beside Gymnasium's Walker2d-v5.

One run measures, side by side, stable-baselines3 PPO with the training config's settings
(``n_steps``, ``batch_size``, ``n_epochs``, the MLP, ``n_envs`` workers with the same start
method and one torch thread a process) on:

1. ``BipedWalk-v0`` in ``hybrid`` mode on the training distribution (the real training loop:
   rollouts, updates, resets, IPC), and
2. Gymnasium's ``Walker2d-v5`` (MuJoCo, 6 actuators, frame skip 4),

each for ``timesteps`` after a warm-up of one rollout; steps/s = timesteps / wall time of
``learn``. Also the biped with one worker (``DummyVecEnv``), for the second core's gain.
Goals (issue "Training throughput"): biped ≥ 0.6 × Walker2d, ≥ 1,000 steps/s here; two
workers ≥ 1.5 × one.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from envs.env_config import CONFIG_DIR
from training.train_config import TrainConfig

RATIO_GOAL = 0.6
WORKER_GAIN_GOAL = 1.5
DEFAULT_CONFIG = CONFIG_DIR / "train" / "hybrid.yaml"


class _Walker:
    def __call__(self) -> Any:
        import gymnasium as gym

        return gym.make("Walker2d-v5")


def _steps_per_s(cfg: TrainConfig, factory: Any, n_envs: int, timesteps: int, seed: int) -> float:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from training.ppo import _limit_threads, build_model

    _limit_threads(cfg.torch_threads)
    factories = [factory for _ in range(n_envs)]
    if n_envs == 1:
        venv: Any = DummyVecEnv(factories)
    else:
        venv = SubprocVecEnv(factories, start_method=cfg.start_method)
    venv.seed(seed)
    venv = VecNormalize(venv, gamma=cfg.ppo.gamma)
    bench_cfg = cfg.model_copy(update={"n_envs": n_envs})
    model = build_model(bench_cfg, venv, seed, tensorboard=None)
    try:
        model.learn(cfg.ppo.n_steps * n_envs)  # warm-up: workers started, first rollout
        start = time.perf_counter()
        model.learn(timesteps, reset_num_timesteps=False)
        return timesteps / (time.perf_counter() - start)
    finally:
        venv.close()


def measure(config: Path = DEFAULT_CONFIG, timesteps: int = 8192, seed: int = 0) -> dict[str, Any]:
    """The bench's figures (module docstring)."""
    from training.ppo import _EnvFactory

    cfg = TrainConfig.load(config)
    rollout = cfg.ppo.n_steps * cfg.n_envs
    timesteps = max(rollout, timesteps // rollout * rollout)
    biped = _EnvFactory(cfg.env_fields(), cfg.torch_threads)
    start = time.perf_counter()
    biped_rate = _steps_per_s(cfg, biped, cfg.n_envs, timesteps, seed)
    walker_rate = _steps_per_s(cfg, _Walker(), cfg.n_envs, timesteps, seed)
    single_cfg = cfg.model_copy(update={"n_envs": 1})
    one_rate = _steps_per_s(single_cfg, biped, 1, timesteps // cfg.n_envs, seed)
    return {
        "target": "train",
        "config": str(config),
        "n_envs": cfg.n_envs,
        "timesteps": timesteps,
        "biped_steps_per_s": biped_rate,
        "walker2d_steps_per_s": walker_rate,
        "ratio": biped_rate / walker_rate,
        "ratio_goal_met": biped_rate / walker_rate >= RATIO_GOAL,
        "biped_one_worker_steps_per_s": one_rate,
        "worker_gain": biped_rate / one_rate,
        "worker_gain_goal_met": biped_rate / one_rate >= WORKER_GAIN_GOAL,
        "wall_s": time.perf_counter() - start,
    }


def report_rows(result: dict[str, Any]) -> list[dict[str, str]]:
    n = result["n_envs"]
    return [
        {"figure": f"biped PPO steps/s ({n} workers)",
         "value": f"{result['biped_steps_per_s']:.0f}"},
        {"figure": f"Walker2d-v5 PPO steps/s ({n} workers)",
         "value": f"{result['walker2d_steps_per_s']:.0f}"},
        {"figure": f"ratio (goal ≥ {RATIO_GOAL})", "value": f"{result['ratio']:.2f}"},
        {"figure": "biped PPO steps/s, 1 worker",
         "value": f"{result['biped_one_worker_steps_per_s']:.0f}"},
        {"figure": f"{n} workers / 1 (goal ≥ {WORKER_GAIN_GOAL})",
         "value": f"{result['worker_gain']:.2f}"},
    ]  # fmt: skip
