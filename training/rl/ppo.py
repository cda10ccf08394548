"""``train(cfg, seed, out)``: one PPO run of a residual (hybrid) or learned-only policy.

A reader can follow one run top to bottom here (CleanRL's habit), on stable-baselines3:

1. ``n_envs`` :class:`envs.walk_env.BipedWalkEnv` envs in worker processes (one
   ``SubprocVecEnv`` process each, or ``workers`` processes stepping several robots in one
   call each, :mod:`training.rl.vec_env`; an explicit start method; torch and BLAS at
   ``torch_threads`` per process), env ``i`` seeded ``seed + i``, under ``VecNormalize``;
2. PPO with the residual starting at exactly zero: the action net's last layer is zeroed
   (SB3's default init only makes it small), and the exploration noise starts at
   ``exp(log_std_init)`` (about 0.14 action units at -2, not SB3's 1), so a fresh hybrid
   policy *is* the paper's corrector and its deterministic episode equals paper-only bit
   for bit (test);
3. callbacks: atomic checkpoints (model, optimizer, normalisation statistics and the step
   count written to a temporary directory and renamed into place: a half-written checkpoint
   is never taken for a good one), ``metrics.csv`` (one row per rollout), periodic
   validation on the validation suite with fixed per-episode seeds (normalisation frozen,
   the current statistics) and best-model saving, TensorBoard logs, a progress line once a
   rollout;
4. the run card (``run_card.json``): resolved config, seed, package versions, commit, wall
   time, steps/s.

``train(..., resume=True)`` continues a killed run from its last checkpoint to the same
total step count; a run killed before its first checkpoint starts again from scratch, its
``metrics.csv`` and ``validation.csv`` rows and ``best/`` dropped (rows after a checkpoint's
step count are dropped on every resume: they are collected again). Ctrl-C
(``KeyboardInterrupt``) saves a checkpoint counted at the last rollout the policy finished
learning from, marks the run card ``interrupted`` and raises :class:`TrainingInterrupted`,
whose message names the command that resumes the run. The card's ``steps_per_s`` is the
run's steps over its wall time, every resume included.

What is and is not identical to an uninterrupted run: the policy, optimizer, normalisation
statistics and step count are restored exactly; the envs restart from fresh resets (SB3 does
not save them), the rollout buffer of the interrupted rollout is lost (that rollout is
collected again), and the random streams (torch's, the envs') are not restored, so the
continued run is a valid run of the same config, not the same bits.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from training.rl.run_files import (
    BEST,
    CHECKPOINT,
    FINAL,
    MODEL_FILE,
    NORMALISATION_FILE,
    STATE_FILE,
    complete_checkpoint,
    load_model,
    recover_interrupted_saves,
    save_atomically,
)
from training.rl.train_config import TrainConfig

if TYPE_CHECKING:
    from collections.abc import Callable

    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import VecEnv, VecNormalize

    from envs.walk_env import BipedWalkEnv


@dataclass(frozen=True)
class TrainResult:
    """Where a run put its outputs, and how it went."""

    out: Path
    timesteps: int
    wall_s: float
    steps_per_s: float
    best_score: float | None

    @property
    def final_model(self) -> Path:
        return self.out / FINAL


def limit_threads(threads: int) -> None:
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = str(threads)
    import torch

    torch.set_num_threads(threads)


class EnvFactory:
    """Picklable env constructor for the workers (a lambda over a loop variable would give
    every worker the same arguments)."""

    def __init__(
        self, fields: dict[str, Any], threads: int, truncate_after_push_s: float | None = None
    ) -> None:
        self.fields = fields
        self.threads = threads
        self.truncate_after_push_s = truncate_after_push_s

    def __call__(self) -> Monitor:
        if multiprocessing.parent_process() is not None:
            # Ctrl-C reaches the whole process group: it is the main process's to handle
            # (it saves a checkpoint, then closes these workers); a worker it killed would
            # print its own traceback and leave the main process unable to close it
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        limit_threads(self.threads)
        from stable_baselines3.common.monitor import Monitor

        env: gym.Env[Any, Any] = self.build()
        if self.truncate_after_push_s is not None:
            from training.rl.push_horizon import PushHorizon

            env = PushHorizon(env, self.truncate_after_push_s)
        return Monitor(env)

    def build(self) -> BipedWalkEnv:
        """The env itself (before ``Monitor``)."""
        from envs.walk_env import BipedWalkEnv

        return BipedWalkEnv(**self.fields)


def worker_seed(seed: int, n_envs: int, timesteps: int = 0) -> int:
    """The first worker's reset seed (worker i takes it + i): ``seed · n_envs`` from the
    start, so runs of neighbouring seeds never share a worker's episode stream; a resume
    at ``timesteps`` takes a fresh block of its own rather than replaying the first."""
    if timesteps == 0:
        return seed * n_envs
    state = np.random.SeedSequence([seed, timesteps]).generate_state(1, dtype=np.uint32)
    return int(state[0]) * n_envs


def vectorise(
    factories: list[Callable[[], gym.Env[Any, Any]]],
    workers: int | None,
    start_method: str,
    *,
    prepare_resets: bool = True,
) -> VecEnv:
    """The envs ``factories`` build, vectorised as ``workers`` says (``TrainConfig.workers``):
    ``None`` one ``SubprocVecEnv`` process per env (in the main process for one env), 0 all in
    the main process (``DummyVecEnv``), ``w`` spread over ``w`` processes that step their
    envs in one call each (:class:`training.rl.vec_env.BatchedSubprocVecEnv`, building the next
    episodes while idle unless ``prepare_resets`` is False). The subprocess
    layouts give the same bits for the same envs; ``DummyVecEnv`` keeps rewards in float32,
    so the reward normalisation differs from theirs in the last bits. Both subprocess
    layouts hold a Ctrl-C until the pipe exchange under way ends (``training/rl/ctrl_c.py``)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ctrl_c import CtrlCSafeSubprocVecEnv
    from training.rl.vec_env import BatchedSubprocVecEnv

    if workers == 0 or (workers is None and len(factories) == 1):
        return DummyVecEnv(factories)
    if workers is None:
        return CtrlCSafeSubprocVecEnv(factories, start_method=start_method)
    return BatchedSubprocVecEnv(
        factories, workers, start_method=start_method, prepare_resets=prepare_resets
    )


def make_vec_env(cfg: TrainConfig, seed: int) -> VecNormalize:
    """The ``n_envs`` envs (``workers`` processes) under a fresh ``VecNormalize`` (seeded by
    the caller)."""
    from stable_baselines3.common.vec_env import VecNormalize

    factories: list[Callable[[], gym.Env[Any, Any]]] = [
        EnvFactory(cfg.env_fields(), cfg.torch_threads, cfg.truncate_after_push_s)
        for _ in range(cfg.n_envs)
    ]
    venv = vectorise(factories, cfg.workers, cfg.start_method)
    venv.seed(worker_seed(seed, cfg.n_envs))
    return VecNormalize(
        venv,
        norm_obs=cfg.normalize.obs,
        norm_reward=cfg.normalize.reward,
        clip_obs=cfg.normalize.clip_obs,
        gamma=cfg.ppo.gamma,
    )


def build_model(cfg: TrainConfig, venv: VecEnv, seed: int, tensorboard: Path | None) -> PPO:
    """PPO on ``venv`` with the residual at exactly zero (module docstring, item 2); with
    ``policy.recurrent``, sb3-contrib's ``RecurrentPPO`` (``training/rl/recurrent.py``)."""
    import torch
    from stable_baselines3 import PPO

    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.policy.activation]
    policy_kwargs: dict[str, Any] = {
        "net_arch": {"pi": list(cfg.policy.pi), "vf": list(cfg.policy.vf)},
        "activation_fn": activation,
        "log_std_init": cfg.policy.log_std_init,
        "ortho_init": cfg.policy.ortho_init,
    }
    # the env's privileged groups (after the actor's) go to the critic alone
    privileged = privileged_size(cfg)
    shape = venv.observation_space.shape
    if shape is None or len(shape) != 1:
        raise ValueError(f"PPO's observations must be a vector, got shape {shape}")
    actor_size = int(shape[0]) - privileged
    algorithm: Any = PPO
    policy: Any = "MlpPolicy"
    if cfg.policy.recurrent is not None:
        from sb3_contrib import RecurrentPPO

        algorithm, policy = RecurrentPPO, "MlpLstmPolicy"
        policy_kwargs.update(
            lstm_hidden_size=cfg.policy.recurrent.hidden_size,
            n_lstm_layers=cfg.policy.recurrent.layers,
            shared_lstm=False,
            enable_critic_lstm=True,
        )
        if privileged:
            from training.rl.recurrent import RecurrentAsymmetricPolicy

            policy, policy_kwargs["actor_size"] = RecurrentAsymmetricPolicy, actor_size
    elif privileged:
        from training.rl.asymmetric import AsymmetricActorCriticPolicy

        policy, policy_kwargs["actor_size"] = AsymmetricActorCriticPolicy, actor_size
    ppo = cfg.ppo.to_dict()
    if ppo.pop("lr_schedule") == "linear":  # over the whole run, resumes included (SB3)
        from stable_baselines3.common.utils import LinearSchedule

        ppo["learning_rate"] = LinearSchedule(ppo["learning_rate"], 0.0, 1.0)
    model = algorithm(
        policy,
        venv,
        seed=seed,
        device="cpu",
        verbose=0,
        tensorboard_log=str(tensorboard) if tensorboard is not None else None,
        policy_kwargs=policy_kwargs,
        **ppo,
    )
    if cfg.policy.zero_init_action:
        action_net: Any = model.policy.action_net
        with torch.no_grad():
            action_net.weight.zero_()
            action_net.bias.zero_()
    if cfg.policy.log_std_init_by_group:  # each entry's column (gSDE: a matrix's)
        from envs.env_config import EnvConfig

        groups = EnvConfig.resolve(None, cfg.env_fields()).action.groups
        initial = torch.as_tensor(cfg.initial_log_std(groups), dtype=torch.float32)
        log_std: Any = model.policy.log_std
        with torch.no_grad():
            log_std.copy_(initial.expand_as(log_std))
    return model


def privileged_size(cfg: TrainConfig) -> int:
    """How many observation entries, at the end, are the critic's truth (``envs/privileged.py``)
    in the env the run's fields resolve to (its ``env.yaml`` included)."""
    from envs.env_config import EnvConfig
    from envs.privileged import PRIVILEGED_GROUPS

    groups = EnvConfig.resolve(None, cfg.env_fields()).observation.privileged
    return sum(PRIVILEGED_GROUPS[g].size for g in groups)


def train(
    cfg: TrainConfig, seed: int, out: Path, *, resume: bool = False, within: Path | None = None
) -> TrainResult:
    """Train one PPO policy (module docstring); outputs under ``out``, itself inside
    ``within`` when one experiment writes many runs (changes there are its own output, not
    uncommitted code, to the run card's commit)."""
    from training.rl.callbacks import RunCallbacks
    from training.rl.run_card import write_run_card

    limit_threads(cfg.torch_threads)
    out.mkdir(parents=True, exist_ok=True)
    for name in recover_interrupted_saves(out):
        print(f"{out / name}: put back from a save killed between its renames")
    checkpoint = out / CHECKPOINT
    start = time.perf_counter()
    if resume and complete_checkpoint(checkpoint):
        from stable_baselines3.common.vec_env import VecNormalize

        state = json.loads((checkpoint / STATE_FILE).read_text())
        if state["seed"] != seed:
            raise ValueError(f"--resume: the run in {out} has seed {state['seed']}, not {seed}")
        raw = make_vec_env(cfg, seed).venv
        venv = VecNormalize.load(str(checkpoint / NORMALISATION_FILE), raw)
        model_file = checkpoint / MODEL_FILE
        model = load_model(model_file, env=venv, device="cpu")
        model.tensorboard_log = str(out / "tensorboard")
        done = int(state["timesteps"])
        elapsed = float(state.get("wall_s", 0.0))
        # PPO.load re-seeds torch and the workers with the run's seed: take fresh streams
        # for the rest of the run, not the start's again
        model.set_random_seed(int(np.random.SeedSequence([seed, done]).generate_state(1)[0]))
        venv.seed(worker_seed(seed, cfg.n_envs, done))
    else:
        if resume:
            print(f"--resume: no complete checkpoint in {out}, starting from scratch")
        # a start from scratch is a new run: a killed attempt's rows and best model go
        if (out / BEST).exists():
            shutil.rmtree(out / BEST)
        venv = make_vec_env(cfg, seed)
        model = build_model(cfg, venv, seed, out / "tensorboard")
        venv.seed(worker_seed(seed, cfg.n_envs))  # PPO's set_random_seed gave them seed + i
        done, elapsed = 0, 0.0
    own_output = within or out
    write_run_card(out, cfg, seed, own_output=own_output, begins_at=done, status="running")
    # rows logged after ``done`` (after the checkpoint, or every row at 0) come again
    callbacks = RunCallbacks(cfg, seed, out, venv, elapsed_before=elapsed, resumed_at=done)
    remaining = max(0, cfg.timesteps - done)
    try:
        if remaining:
            model.learn(
                total_timesteps=remaining,
                callback=callbacks,
                reset_num_timesteps=done == 0,
                tb_log_name="ppo",
            )
        else:
            callbacks.finish_without_learning(model)
        wall = elapsed + time.perf_counter() - start
        state = {"timesteps": int(model.num_timesteps), "seed": seed, "wall_s": wall}
        save_atomically(model, venv, checkpoint, state)
        save_atomically(model, venv, out / FINAL, state)
    except KeyboardInterrupt:
        raise _save_interrupted(
            model, venv, callbacks, cfg, seed, out, done, own_output=own_output
        ) from None
    finally:
        venv.close()
    best = callbacks.best_score
    # the run's own rate over its whole life (every resume's steps and wall time)
    steps_per_s = model.num_timesteps / max(1e-9, wall)
    write_run_card(
        out, cfg, seed, own_output=own_output,
        status="finished", wall_s=wall, steps_per_s=steps_per_s, best=best,
    )  # fmt: skip
    return TrainResult(out, int(model.num_timesteps), wall, steps_per_s, best)


class TrainingInterrupted(KeyboardInterrupt):
    """Ctrl-C in :func:`train`, after it saved what it could; the message says what was
    saved and the command that resumes the run."""

    def __init__(self, out: Path, timesteps: int, saved: str) -> None:
        super().__init__(f"interrupted: {saved}; resume with: biped train --resume {out}")
        self.out, self.timesteps, self.saved = out, timesteps, saved


def _save_interrupted(
    model: Any, venv: Any, callbacks: Any, cfg: TrainConfig, seed: int, out: Path, done: int,
    *, own_output: Path | None = None,
) -> TrainingInterrupted:  # fmt: skip
    """On Ctrl-C: a checkpoint of the policy counted at the last rollout it finished learning
    from, in the state it had then (an update under way is undone: the rollout is collected
    and learned again on resume, as after a kill), when that is past the run's last
    checkpoint; the run card marked ``interrupted``."""
    from training.rl.run_card import write_run_card

    callbacks.close()
    steps, wall = int(callbacks.learned_timesteps), float(callbacks.learned_wall_s)
    if steps > done:
        callbacks.restore_learned_state()  # not part-way through the interrupted update
        model.num_timesteps = steps  # what the saved model counts on resume
        save_atomically(
            model, venv, out / CHECKPOINT, {"timesteps": steps, "seed": seed, "wall_s": wall}
        )
        saved = f"checkpoint at {steps:,} of {cfg.timesteps:,} steps saved in {out / CHECKPOINT}"
    elif complete_checkpoint(out / CHECKPOINT):
        steps = done
        saved = f"no rollout learned since the checkpoint at {done:,} steps, which is kept"
    else:
        steps = 0
        saved = "no rollout learned yet, nothing saved (a resume starts from scratch)"
    write_run_card(
        out, cfg, seed, own_output=own_output,
        status="interrupted", wall_s=wall, steps_per_s=steps / max(wall, 1e-9),
    )  # fmt: skip
    return TrainingInterrupted(out, steps, saved)


def episode_seeds(first: int, count: int) -> list[int]:
    """``first``, ``first + 1``, ... (the suite's convention)."""
    return list(np.arange(first, first + count, dtype=np.int64).tolist())
