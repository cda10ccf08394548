"""The training run's callbacks: checkpoints, ``metrics.csv``, validation and the best model.

Subclasses of stable-baselines3's ``BaseCallback`` (SB3's way of extending a run), combined
in :class:`RunCallbacks`. Validation runs the current deterministic policy on the
validation suite's fixed (scenario, seed) episodes in one in-process env, observations
normalised with the training ``VecNormalize``'s current statistics without updating them
(frozen and synced by construction). Its score is ``mean(stood) + mean(steps on plan /
steps planned)`` in [0, 2]: a task measure, independent of the reward's weights.
``best/`` is saved at every validation whose score is at least the best so far: a tie goes
to the later checkpoint. Each validation prints its progress (episodes) on stderr.

When: validations and periodic checkpoints are taken as a rollout starts, after the last
rollout's update, so the policy validated or saved "at S steps" has learned from all S;
the checkpoint first, then the validation, and in it ``best/`` before its row: a run killed
during a validation, or before its row is written, resumes from that validation's step and
validates again, and a ``best/`` is never newer than the checkpoint a resume starts from.
A validation is due at each multiple of ``every_steps`` (the first rollout start at or past
it) and at the end of training, unless the last row is already at that step; a resumed
run's schedule continues from its last kept row. So a run killed anywhere (during a
rollout, an update, a validation, a checkpoint) and resumed has one metrics row per
rollout and one validation row per due step, none repeated and none missing (issue 27).
"""

from __future__ import annotations

import copy
import csv
import json
import math
import shutil
import time
from pathlib import Path
from typing import Any, TextIO

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList

from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, load_suite
from training.common.progress import Progress
from training.rl.critic_warmup import set_actor_trainable
from training.rl.policy import PolicyActor, policy_episode
from training.rl.run_files import BEST, CHECKPOINT, STATE_FILE, read_validation, save_atomically
from training.rl.train_config import TrainConfig

# action_std: the exploration noise's mean std (action units) while the rollout was collected
METRICS = ("timesteps", "wall_s", "episodes", "ep_rew_mean", "ep_len_mean", "fps", "action_std")
# score_low, score_high: the score's 95 % bootstrap interval over the validation episodes
VALIDATION = (
    "timesteps", "wall_s", "score", "fall_rate", "steps_on_plan", "mutual_force_l_rms",
    "score_low", "score_high",
)  # fmt: skip


def validation_score(records: list[dict[str, Any]]) -> float:
    """``mean(stood) + mean(steps on plan / planned)`` over the records (module docstring)."""
    stood = np.mean([not r["fell"] for r in records])
    steps = np.mean([r["steps_on_plan"] / r["steps_planned"] for r in records])
    return float(stood + steps)


def validation_interval(records: list[dict[str, Any]], reps: int = 1000) -> tuple[float, float]:
    """The 95 % percentile-bootstrap interval of :func:`validation_score` over the episodes
    (resampled with replacement; a fixed stream, so a rerun gives the same bounds)."""
    from training.common.intervals import stratified_bootstrap_ci

    per_episode = [float(not r["fell"]) + r["steps_on_plan"] / r["steps_planned"] for r in records]
    if len(per_episode) < 2:
        return math.nan, math.nan
    estimate = stratified_bootstrap_ci(
        np.array(per_episode)[:, None], statistic=np.mean, reps=reps, rng=np.random.default_rng(0)
    )
    return estimate.low, estimate.high


def validation_episodes(cfg: TrainConfig) -> list[tuple[Scenario, int]]:
    """The validation suite's (scenario, seed) pairs, as configured."""
    env_dir = cfg.env.get("config_dir")
    suite_file = cfg.validation_file(Path(env_dir) if env_dir else CONFIG_DIR)
    if suite_file is None or cfg.validation is None:
        return []
    suite = load_suite(suite_file)
    scenarios = suite.scenarios
    if cfg.validation.only is not None:
        scenarios = [suite.scenario(name) for name in cfg.validation.only]
    count = cfg.validation.episodes
    return [(s, seed) for s in scenarios for seed in s.seeds[: count or s.episodes]]


class _Csv:
    """Rows appended to ``path``; a file begun with other columns (a run from before a
    column was added) keeps its own header, and its rows the columns it has."""

    def __init__(self, path: Path, columns: tuple[str, ...]) -> None:
        new = not path.exists() or path.stat().st_size == 0  # killed before its header
        if not new:
            with path.open(newline="") as handle:
                columns = tuple(next(csv.reader(handle), columns))
        self._handle: TextIO = path.open("a", newline="")
        self._writer = csv.DictWriter(self._handle, fieldnames=columns, extrasaction="ignore")
        if new:
            self._writer.writeheader()
            self._handle.flush()

    def write(self, row: dict[str, float]) -> None:
        self._writer.writerow(row)
        self._handle.flush()

    def close(self) -> None:
        self._handle.close()


class RunCallbacks(BaseCallback):
    """Metrics rows each rollout, checkpoints and validation on their step schedules, and a
    progress line on stderr once a rollout (``training/common/progress.py``: rewritten in place on
    a terminal, a line a quarter in a log). SB3's own bar redrew every env step, about 8 %
    of the main process's work per step, which is the part the workers wait for."""

    def __init__(
        self,
        cfg: TrainConfig,
        seed: int,
        out: Path,
        venv: Any,
        elapsed_before: float,
        resumed_at: int | None = None,
    ) -> None:
        super().__init__()
        self.cfg, self.seed, self.out, self.venv = cfg, seed, out, venv
        self.elapsed_before = elapsed_before
        if resumed_at is not None:  # rows logged after the checkpoint are collected again
            for name in ("metrics.csv", "validation.csv"):
                _truncate_after(out / name, resumed_at)
        # the step count and wall time of the last rollout the policy finished learning
        # from (where an interrupted run's checkpoint is counted from)
        self.learned_timesteps = resumed_at or 0
        self.learned_wall_s = elapsed_before
        self._learned_state: dict[str, Any] | None = None  # the policy and statistics then
        if resumed_at is not None:
            _drop_best_past(out / BEST, resumed_at)
        # a resumed run keeps its best so far: the score saved with best/ itself (runs
        # saved before best/ carried it: the best validation row)
        self.best_score: float | None = _best_score(out / BEST)
        if self.best_score is None and (out / BEST).is_dir():
            previous = [row["score"] for row in read_validation(out)]
            self.best_score = max(previous) if previous else None
        self._start = time.perf_counter()
        self._metrics = _Csv(out / "metrics.csv", METRICS)
        self._validation = _Csv(out / "validation.csv", VALIDATION)
        self._next_checkpoint = 0
        self._next_validation: float = 0
        self._episodes = validation_episodes(cfg)
        self._eval_env: Any = None
        self._progress: Progress | None = None

    def _wall(self) -> float:
        return self.elapsed_before + time.perf_counter() - self._start

    def _on_training_start(self) -> None:
        now = self.num_timesteps
        every = self.cfg.checkpoint_every_steps
        self._next_checkpoint = (now // every + 1) * every  # a resumed run's, as unbroken
        self._next_validation = self._validation_due_after(self._last_validated())
        total = max(self.cfg.timesteps, now)
        self._progress = Progress("train", total, "steps", initial=now)

    def _last_validated(self) -> int:
        """The step of the last validation row kept (-1: none)."""
        rows = read_validation(self.out)
        return int(rows[-1]["timesteps"]) if rows else -1

    def _validation_due_after(self, step: int) -> float:
        """The first multiple of ``every_steps`` past ``step`` (inf without validation)."""
        every = self.cfg.validation.every_steps if self.cfg.validation else 0
        if not every or not self._episodes:
            return math.inf
        return (step // every + 1) * every if step >= 0 else every

    def _on_rollout_start(self) -> None:
        # SB3 starts a rollout once the update of the last one is done: the policy has
        # learned from every step so far, the point to validate and save it
        self.learned_timesteps = self.num_timesteps
        self.learned_wall_s = self._wall()
        self._learned_state = _snapshot(self.model, self.venv)
        validating = self.num_timesteps >= self._next_validation
        # the policy a validation scores is saved to resume from first: a kill during or
        # after the validation resumes here and validates again, never past a best/
        if validating or self.num_timesteps >= self._next_checkpoint:
            self._checkpoint(CHECKPOINT)
            every = self.cfg.checkpoint_every_steps
            self._next_checkpoint = (self.num_timesteps // every + 1) * every
        if validating:
            self.validate()
        self._set_disturbance_magnitude()

    def _set_disturbance_magnitude(self) -> None:
        """The curriculum's magnitude for the coming rollout's new episodes. Set again at the
        rollout's end (the step count does not move during the update: the same value), so
        that the episodes the workers build during the update are drawn at it."""
        if self.cfg.curriculum is not None:
            magnitude = self.cfg.curriculum.magnitude(self.num_timesteps, self.cfg.timesteps)
            self.training_env.env_method("set_disturbance_magnitude", magnitude)

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        self._set_disturbance_magnitude()
        if self.cfg.critic_warmup_steps:  # this rollout's update: the critic's alone?
            warm = self.num_timesteps > self.cfg.critic_warmup_steps
            set_actor_trainable(self.model.policy, trainable=warm)
        infos = list(self.model.ep_info_buffer or [])
        wall = self._wall()
        self._metrics.write(
            {
                "timesteps": self.num_timesteps,
                "wall_s": wall,
                "episodes": len(infos),
                "ep_rew_mean": float(np.mean([i["r"] for i in infos])) if infos else math.nan,
                "ep_len_mean": float(np.mean([i["l"] for i in infos])) if infos else math.nan,
                "fps": self.num_timesteps / max(wall, 1e-9),
                "action_std": self._action_std(),
            }
        )
        if self._progress is not None:
            self._progress.update(self.num_timesteps)

    def _action_std(self) -> float:
        """The mean exploration std over the action's components (nan for a policy without
        a state-independent ``log_std``)."""
        log_std = getattr(self.model.policy, "log_std", None)
        if log_std is None:
            return math.nan
        return float(log_std.detach().exp().mean())

    def _on_training_end(self) -> None:
        self.learned_timesteps = self.num_timesteps  # every rollout's update is done
        self.learned_wall_s = self._wall()
        self._learned_state = None  # the model as it is now
        if self._progress is not None:
            self._progress.close()
            self._progress = None
        if self._episodes and self._last_validated() < self.num_timesteps:
            self._checkpoint(CHECKPOINT)  # as before every validation (_on_rollout_start)
            self.validate()
        self.close()

    def close(self) -> None:
        """End the progress line and close the files and the validation env (the end of
        training, or an interrupted run's)."""
        if self._progress is not None:
            self._progress.close()
            self._progress = None
        self._metrics.close()
        self._validation.close()
        if self._eval_env is not None:
            self._eval_env.close()
            self._eval_env = None

    def restore_learned_state(self) -> None:
        """Put the policy, its optimizer and the normalisation statistics back as they were
        when the last rollout began (``learned_timesteps``): an interrupt during an update
        leaves the parameters part-way through it, and during a rollout the statistics
        have taken in some of its steps, which the resume collects again."""
        if self._learned_state is not None:
            _restore(self.model, self.venv, self._learned_state)

    def finish_without_learning(self, model: Any) -> None:
        """End a resumed run that had no steps left to learn (killed after its last
        checkpoint): the end-of-training validation, unless the run already validated at
        its last step, and the files closed, as :meth:`_on_training_end` would have."""
        self.init_callback(model)
        self.num_timesteps = model.num_timesteps
        self._on_training_end()

    def _checkpoint(self, name: str, score: float | None = None) -> None:
        state: dict[str, Any] = {
            "timesteps": int(self.num_timesteps),
            "seed": self.seed,
            "wall_s": self._wall(),
        }
        if score is not None:
            state["score"] = score
        save_atomically(self.model, self.venv, self.out / name, state)

    def validate(self) -> float:
        """Validation episodes of the current policy; saves ``best/`` when its score is at
        least the best so far (a tie: the later checkpoint)."""
        from envs.walk_env import BipedWalkEnv

        if self._eval_env is None:
            self._eval_env = BipedWalkEnv(**{**self.cfg.env_fields(), "episode_figures": True})
        venv = self.venv

        def normalise(obs: np.ndarray) -> np.ndarray:
            return venv.normalize_obs(obs) if self.cfg.normalize.obs else obs

        act = PolicyActor(self.model, normalise)

        # the final validation runs after the training line's 100 %: say what it is doing
        progress = Progress(f"validation at {self.num_timesteps:,} steps", len(self._episodes))
        records = []
        for scenario, seed in self._episodes:
            records.append(policy_episode(self._eval_env, act, scenario, seed))
            progress.update(len(records))
        progress.close()
        score = validation_score(records)
        low, high = validation_interval(records)
        self._next_validation = self._validation_due_after(self.num_timesteps)
        # a tie goes to the later checkpoint: the validation score is coarse (a share of 9
        # or so episodes), ties are common, and of two policies that validate the same the
        # later has learned from more experience (a fresh hybrid's first checkpoints tie
        # paper's own score with a residual that has barely moved). best/ is saved before
        # the row: a kill between them leaves no row, and the resume validates again
        if self.best_score is None or score >= self.best_score:
            self.best_score = score
            self._checkpoint(BEST, score)
        self._validation.write(
            {
                "timesteps": self.num_timesteps,
                "wall_s": self._wall(),
                "score": score,
                "fall_rate": float(np.mean([r["fell"] for r in records])),
                "steps_on_plan": float(np.mean([r["steps_on_plan"] for r in records])),
                "mutual_force_l_rms": float(
                    np.mean([r["quality"]["mutual_force_l_rms"] for r in records])
                ),
                "score_low": low,
                "score_high": high,
            }
        )
        return score


def _snapshot(model: Any, venv: Any) -> dict[str, Any]:
    """The policy's and optimizer's state and the normalisation statistics, copied."""
    return copy.deepcopy(
        {
            "policy": model.policy.state_dict(),
            "optimizer": model.policy.optimizer.state_dict(),
            "obs_rms": getattr(venv, "obs_rms", None),
            "ret_rms": getattr(venv, "ret_rms", None),
            "returns": getattr(venv, "returns", None),
        }
    )


def _restore(model: Any, venv: Any, state: dict[str, Any]) -> None:
    model.policy.load_state_dict(state["policy"])
    model.policy.optimizer.load_state_dict(state["optimizer"])
    for name in ("obs_rms", "ret_rms", "returns"):
        if state[name] is not None:
            setattr(venv, name, copy.deepcopy(state[name]))


def _drop_best_past(best: Path, resumed_at: int) -> None:
    """A ``best/`` saved past the checkpoint a run resumes from belongs to the steps the
    resume discards (their validation rows are dropped too): it goes, said aloud. Runs
    saved since the checkpoint precedes every validation cannot leave one."""
    state = best / STATE_FILE
    if state.is_file() and int(json.loads(state.read_text())["timesteps"]) > resumed_at:
        print(f"{best}: saved past the checkpoint at {resumed_at:,} steps the run resumes "
              "from (by steps a resume trains again): removed")  # fmt: skip
        discarded = best.with_name(best.name + ".discarded")  # gone at once, even if killed
        shutil.rmtree(discarded, ignore_errors=True)
        best.rename(discarded)
        shutil.rmtree(discarded)


def _best_score(best: Path) -> float | None:
    """The validation score saved with ``best/`` (None: no best model yet)."""
    state = best / "state.json"
    if not state.is_file():
        return None
    score = json.loads(state.read_text()).get("score")
    return None if score is None else float(score)


def _truncate_after(path: Path, timesteps: int) -> None:
    """Drop the rows of ``path`` (csv) logged after ``timesteps`` (kept atomically); at 0,
    every row (a run restarted from scratch: the header alone is left)."""
    if not path.is_file():
        return
    with path.open() as handle:
        rows = list(csv.DictReader(handle))
        columns = rows[0].keys() if rows else None
    if columns is None:
        return
    kept = [r for r in rows if float(r["timesteps"]) <= timesteps]
    if len(kept) == len(rows):
        return
    partial = path.with_suffix(".csv.partial")
    with partial.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        writer.writeheader()
        writer.writerows(kept)
    partial.replace(path)


__all__ = ["CallbackList", "RunCallbacks", "validation_score"]
