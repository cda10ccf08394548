"""``biped bench train``: PPO's env steps/s on the biped beside Gymnasium's Walker2d-v5.

One run measures, side by side, stable-baselines3 PPO with the training config's settings
(``n_steps`` per env, ``batch_size``, ``n_epochs``, the MLP, ``VecNormalize``, the start
method, one torch thread a process) on ``BipedWalk-v0`` in ``hybrid`` mode on the training
distribution (the real training loop: rollouts, updates, resets, IPC) and on Gymnasium's
``Walker2d-v5`` (MuJoCo, 6 actuators, frame skip 4), in these env layouts:

1. ``batched``: ``envs`` robots over ``workers`` processes, each stepping its robots in one
   call (``TrainConfig.workers``, :mod:`training.rl.vec_env`), the biped and Walker2d alike:
   ``biped_steps_per_s``, ``walker2d_steps_per_s`` and their ``ratio`` (the same settings,
   env count and worker count on both);
2. ``one_process``: the same ``envs`` biped envs all in the main process (``DummyVecEnv``):
   ``worker_gain`` = batched / this, what the second core adds to the same rollouts;
   ``inline_resets``: the batched biped layout with its resets done at the episode ends, not
   prepared while the workers are idle (``prepare_resets=False``):
   ``prepared_resets_gain`` = batched / this, and each biped layout's
   ``prepared_reset_share``, the episode ends that found their next episode built;
3. ``sb3``: the training config's own layout, ``n_envs`` SB3 ``SubprocVecEnv`` processes
   (one env each; one env in-process), the biped and Walker2d (the issue's reference):
   ``biped_sb3_steps_per_s``, ``walker2d_sb3_steps_per_s``;
4. the limits: ``biped_physics_batched``, the batched layout of
   :class:`envs.physics_replay.PhysicsReplayEnv` (the biped's physics replayed, nothing else:
   the floor of any env of this robot), giving ``physics_share`` = batched biped / this (how
   near the training loop runs to the physics limit) and ``physics_ceiling`` = this /
   Walker2d (the ratio a controller, reward and grading of no cost would reach);
   ``walker2d_one_process``, giving ``walker2d_worker_gain``, what the second worker does for
   Walker2d; ``biped_privileged``, the batched biped with the asymmetric critic's truth
   groups (``envs/privileged.py``, ``training/rl/asymmetric.py``), giving
   ``privileged_critic_speed`` = this / batched biped; ``biped_memory``, the same with the
   actor's body rate, last action and 3 frames of memory (the step pilot's bundle), giving
   ``memory_speed``; ``biped_recurrent``, the privileged critic with an LSTM for the actor
   and one for the critic (``policy.recurrent``, sb3-contrib's RecurrentPPO), giving
   ``recurrent_speed`` (issue 22: what the learning changes cost). Each layout's
   ``env_share`` is the share of its wall time the main process spends in the vectorised
   env's ``step`` (in one process: the envs' own work, ``f``), and
   ``worker_gain_bound`` = ``1 / ((1 - f) + f / workers)`` of the biped's one-process layout
   is Amdahl's bound on ``worker_gain`` (the envs split evenly, for free; what stays serial
   is the learner's: the policy's forward pass, ``VecNormalize``, the buffer, the update;
   resets built in the idle time leave the step, and may lift the gain past it a little).

A rollout is ``n_steps × n_envs`` steps, so layouts with more envs collect longer rollouts
between updates (same update work per step: ``n_epochs`` passes over every step). Every
layout is built once and warmed up by one rollout; then ``repetitions`` rounds run each
layout in turn for about ``timesteps / repetitions`` steps (whole rollouts), so a noisy
machine slows all of them alike; steps/s is each layout's median over the rounds, with the
main process's CPU time over the wall time of its rounds (``main_cpu_share``: near 1, the
main process is the bottleneck). Every ratio is paired: the median over the rounds of the
two layouts' ratio within each round (they ran back to back), and its range over the rounds
(``ranges``), so a drift of the machine's speed between rounds does not enter it.
``--quick`` (the smoke test) runs rollouts of 64 steps an env in one round. Goals (issue
"Training throughput"): biped ≥ 0.6 × Walker2d and ≥ 1,000 steps/s here; two workers ≥ 1.5
× one.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.vec_env import VecEnvWrapper

from envs.privileged import PRIVILEGED_GROUPS
from envs.resources import CONFIG_DIR
from training.rl.ppo import EnvFactory, build_model, limit_threads, vectorise
from training.rl.train_config import TrainConfig

RATIO_GOAL = 0.6
STEPS_GOAL = 1000.0
WORKER_GAIN_GOAL = 1.5
DEFAULT_CONFIG = CONFIG_DIR / "train" / "hybrid.yaml"
DEFAULT_ENVS = 8
DEFAULT_WORKERS = 2


class _Walker:
    """Walker2d-v5 under ``Monitor``, as the biped's envs are."""

    def __call__(self) -> Any:
        import gymnasium as gym
        from stable_baselines3.common.monitor import Monitor

        return Monitor(gym.make("Walker2d-v5"))


class _StepClock(VecEnvWrapper):
    """The vectorised env unchanged, the main process's seconds in its ``step`` counted."""

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self.seconds = 0.0

    def reset(self) -> Any:
        return self.venv.reset()

    def step_async(self, actions: Any) -> None:
        start = time.perf_counter()
        self.venv.step_async(actions)
        self.seconds += time.perf_counter() - start

    def step_wait(self) -> Any:
        start = time.perf_counter()
        result = self.venv.step_wait()
        self.seconds += time.perf_counter() - start
        return result


class _PhysicsReplay(EnvFactory):
    """The biped's physics alone, built as the biped's factory builds the biped."""

    def build(self) -> Any:
        from envs.physics_replay import PhysicsReplayEnv

        return PhysicsReplayEnv(**self.fields)


ROBOT_LABELS = {
    "biped": "biped",
    "biped_physics": "biped physics only (replayed)",
    "walker2d": "Walker2d-v5",
}


@dataclass(frozen=True)
class Layout:
    """One measured configuration: which robot, how many envs, how many processes."""

    key: str
    robot: str  # "biped", "biped_physics" (PhysicsReplayEnv) or "walker2d"
    n_envs: int
    workers: int | None  # TrainConfig.workers: None = SB3's one process per env
    prepare_resets: bool = True  # BatchedSubprocVecEnv's: episodes built while idle
    learner: str = "plain"  # a key of LEARNERS: the critic's truth, the actor's memory

    @property
    def label(self) -> str:
        robot = ROBOT_LABELS[self.robot]
        if self.workers is None:
            where = (
                "1 env in-process" if self.n_envs == 1 else f"SubprocVecEnv, {self.n_envs} workers"
            )
        elif self.workers == 0:
            where = f"{self.n_envs} envs in-process"
        else:
            where = f"{self.n_envs} envs over {self.workers} workers"
            if not self.prepare_resets:
                where += ", resets inline"
        if self.learner != "plain":
            where += f", {LEARNER_LABELS[self.learner]}"
        return f"{robot}, {where}"


# the training config's changes of each learner (issue 22): the critic's privileged truth;
# with it the actor's memory as the step pilot's bundle has it (its groups and the body
# rate and last action, 3 frames); or an LSTM for each of them (policy.recurrent)
LEARNERS: dict[str, dict[str, Any]] = {
    "plain": {},
    "privileged": {"observation": {"privileged": list(PRIVILEGED_GROUPS)}},
    "memory": {
        "observation": {"privileged": list(PRIVILEGED_GROUPS), "history": 3},
        "actor_groups": ["body_rate", "last_action"],
    },
    "recurrent": {
        "observation": {"privileged": list(PRIVILEGED_GROUPS)},
        "policy": {"recurrent": {"hidden_size": 64}},
    },
}
LEARNER_LABELS = {
    "privileged": "privileged critic",
    "memory": "privileged critic, body rate, last action, 3 frames",
    "recurrent": "privileged critic, LSTM 64 each",
}


def learner_config(cfg: TrainConfig, learner: str) -> TrainConfig:
    """``cfg`` with ``learner``'s observation and policy changes (:data:`LEARNERS`)."""
    from envs.env_config import EnvConfig

    change = LEARNERS[learner]
    observation = {**cfg.env.get("observation", {}), **change.get("observation", {})}
    if change.get("actor_groups"):
        groups = EnvConfig.resolve(None, cfg.env_fields()).observation.groups
        observation["groups"] = [*groups, *change["actor_groups"]]
    env = {**cfg.env, "observation": observation} if observation else cfg.env
    policy = {**cfg.policy.to_dict(), **change.get("policy", {})}
    return TrainConfig.from_mapping({**cfg.to_dict(), "env": env, "policy": policy})


def layouts(cfg: TrainConfig, envs: int, workers: int) -> list[Layout]:
    """The bench's layouts (module docstring), batched first."""
    return [
        Layout("biped_batched", "biped", envs, workers),
        Layout("walker2d_batched", "walker2d", envs, workers),
        Layout("biped_one_process", "biped", envs, 0),
        Layout("biped_inline_resets", "biped", envs, workers, prepare_resets=False),
        Layout("biped_sb3", "biped", cfg.n_envs, None),
        Layout("walker2d_sb3", "walker2d", cfg.n_envs, None),
        Layout("biped_physics_batched", "biped_physics", envs, workers),
        Layout("walker2d_one_process", "walker2d", envs, 0),
        Layout("biped_privileged", "biped", envs, workers, learner="privileged"),
        Layout("biped_memory", "biped", envs, workers, learner="memory"),
        Layout("biped_recurrent", "biped", envs, workers, learner="recurrent"),
    ]


class _Run:
    """A layout's vectorised envs and PPO model, kept alive across the rounds."""

    def __init__(self, layout: Layout, cfg: TrainConfig, seed: int) -> None:
        from stable_baselines3.common.vec_env import VecNormalize

        self.layout = layout
        if layout.learner != "plain":
            cfg = learner_config(cfg, layout.learner)
        factory: Any = (
            _Walker()
            if layout.robot == "walker2d"
            else {"biped": EnvFactory, "biped_physics": _PhysicsReplay}[layout.robot](
                cfg.env_fields(), cfg.torch_threads
            )
        )
        raw = vectorise(
            [factory] * layout.n_envs,
            layout.workers,
            cfg.start_method,
            prepare_resets=layout.prepare_resets,
        )
        raw.seed(seed)
        self.clock = _StepClock(raw)
        self.venv = VecNormalize(
            self.clock,
            norm_obs=cfg.normalize.obs,
            norm_reward=cfg.normalize.reward,
            clip_obs=cfg.normalize.clip_obs,
            gamma=cfg.ppo.gamma,
        )
        run_cfg = cfg.model_copy(update={"n_envs": layout.n_envs, "workers": layout.workers})
        self.model = build_model(run_cfg, self.venv, seed, tensorboard=None)
        self.rollout = cfg.ppo.n_steps * layout.n_envs
        self.rates: list[float] = []
        self.wall_s = 0.0
        self.cpu_s = 0.0
        self.env_s = 0.0

    def learn(self, timesteps: int) -> None:
        """Whole rollouts adding up to at least ``timesteps``; the first call is the warm-up
        (workers' first resets, torch's first passes) and is not recorded."""
        steps = max(1, math.ceil(timesteps / self.rollout)) * self.rollout
        warm_up = self.model.num_timesteps == 0
        start, cpu, env = time.perf_counter(), time.process_time(), self.clock.seconds
        self.model.learn(steps, reset_num_timesteps=warm_up)
        wall = time.perf_counter() - start
        if not warm_up:
            self.rates.append(steps / wall)
            self.wall_s += wall
            self.cpu_s += time.process_time() - cpu
            self.env_s += self.clock.seconds - env

    def prepared_share(self) -> float | None:
        """The biped's episode ends (warm-up included) whose next episode was built ahead."""
        if self.layout.robot != "biped":
            return None
        prepared = sum(self.venv.get_attr("prepared_resets"))
        ends = sum(len(rewards) for rewards in self.venv.env_method("get_episode_rewards"))
        return prepared / ends if ends else None  # no episode ended

    def close(self) -> None:
        self.venv.close()


def measure(
    config: Path = DEFAULT_CONFIG,
    timesteps: int = 16384,
    seed: int = 0,
    *,
    envs: int = DEFAULT_ENVS,
    workers: int = DEFAULT_WORKERS,
    repetitions: int = 3,
    n_steps: int | None = None,
) -> dict[str, Any]:
    """The bench's figures (module docstring); ``n_steps`` replaces the config's rollout
    length per env (``--quick``: short rollouts, a smoke run)."""
    if not 1 <= workers <= envs:
        raise ValueError(f"--workers must be in [1, --envs = {envs}], got {workers}")
    if repetitions < 1:
        raise ValueError(f"--repetitions must be >= 1, got {repetitions}")
    cfg = TrainConfig.load(config)
    if n_steps is not None:
        ppo = {"n_steps": n_steps, "batch_size": min(cfg.ppo.batch_size, n_steps)}
        cfg = TrainConfig.from_mapping({**cfg.to_dict(), "ppo": {**cfg.ppo.to_dict(), **ppo}})
    limit_threads(cfg.torch_threads)
    start = time.perf_counter()
    runs: list[_Run] = []
    try:
        for layout in layouts(cfg, envs, workers):
            runs.append(_Run(layout, cfg, seed))
            runs[-1].learn(0)  # warm-up: one rollout
        for _ in range(repetitions):
            for run in runs:
                run.learn(timesteps // repetitions)
        shares = {run.layout.key: run.prepared_share() for run in runs}
    finally:
        for run in runs:
            run.close()
    figures: dict[str, dict[str, Any]] = {
        run.layout.key: {
            "label": run.layout.label,
            "n_envs": run.layout.n_envs,
            "workers": run.layout.workers,
            "rollout_steps": run.rollout,
            "steps_per_s": statistics.median(run.rates),
            "main_cpu_share": run.cpu_s / run.wall_s,
            "env_share": run.env_s / run.wall_s,
            "prepared_reset_share": shares[run.layout.key],
        }
        for run in runs
    }
    rate: dict[str, float] = {key: value["steps_per_s"] for key, value in figures.items()}
    rounds = {run.layout.key: run.rates for run in runs}
    ratios = {name: _paired(rounds[top], rounds[bottom]) for name, (top, bottom) in RATIOS.items()}
    ratio, gain = ratios["ratio"][0], ratios["worker_gain"][0]
    biped = rate["biped_batched"]
    serial = 1.0 - figures["biped_one_process"]["env_share"]
    return {
        "target": "train",
        "config": str(config),
        "n_envs": envs,
        "workers": workers,
        "timesteps": timesteps,
        "repetitions": repetitions,
        "n_steps": cfg.ppo.n_steps,
        "layouts": figures,
        "biped_steps_per_s": biped,
        "walker2d_steps_per_s": rate["walker2d_batched"],
        **{name: value for name, (value, _) in ratios.items()},
        "ranges": {name: list(low_high) for name, (_, low_high) in ratios.items()},
        "ratio_goal_met": ratio >= RATIO_GOAL,
        "steps_goal_met": biped >= STEPS_GOAL,
        "biped_one_worker_steps_per_s": rate["biped_one_process"],
        "worker_gain_goal_met": gain >= WORKER_GAIN_GOAL,
        "worker_gain_bound": 1.0 / (serial + (1.0 - serial) / workers),
        "biped_sb3_steps_per_s": rate["biped_sb3"],
        "walker2d_sb3_steps_per_s": rate["walker2d_sb3"],
        "wall_s": time.perf_counter() - start,
    }


# each paired ratio: one layout's rate over another's, round by round
RATIOS = {
    "ratio": ("biped_batched", "walker2d_batched"),
    "worker_gain": ("biped_batched", "biped_one_process"),
    "prepared_resets_gain": ("biped_batched", "biped_inline_resets"),
    "ratio_to_walker2d_sb3": ("biped_batched", "walker2d_sb3"),
    "speedup_over_sb3": ("biped_batched", "biped_sb3"),
    "physics_share": ("biped_batched", "biped_physics_batched"),
    "physics_ceiling": ("biped_physics_batched", "walker2d_batched"),
    "walker2d_worker_gain": ("walker2d_batched", "walker2d_one_process"),
    "privileged_critic_speed": ("biped_privileged", "biped_batched"),
    "memory_speed": ("biped_memory", "biped_batched"),
    "recurrent_speed": ("biped_recurrent", "biped_batched"),
}


def _paired(rates: list[float], others: list[float]) -> tuple[float, tuple[float, float]]:
    """The median over the rounds of ``rates[r] / others[r]``, and its (min, max)."""
    per_round = [a / b for a, b in zip(rates, others, strict=True)]
    return statistics.median(per_round), (min(per_round), max(per_round))


def report_rows(result: dict[str, Any]) -> list[dict[str, str]]:
    """The figures as (figure, value) rows for ``print_table``: every layout, then ratios."""
    rows = [
        {
            "figure": f"{layout['label']}: PPO steps/s (main process CPU, in env step)",
            "value": f"{layout['steps_per_s']:.0f} ({layout['main_cpu_share']:.0%}, "
            f"{layout['env_share']:.0%})",
        }
        for layout in result["layouts"].values()
    ]
    n, w = result["n_envs"], result["workers"]

    def paired(name: str) -> str:
        low, high = result["ranges"][name]
        return f"{result[name]:.2f} ({low:.2f}-{high:.2f})"

    return [
        *rows,
        {"figure": f"biped / Walker2d-v5, {n} envs over {w} workers (goal ≥ {RATIO_GOAL})",
         "value": paired("ratio")},
        {"figure": f"biped, {n} over {w} / Walker2d-v5, SubprocVecEnv",
         "value": paired("ratio_to_walker2d_sb3")},
        {"figure": f"{w} workers / 1 process, {n} biped envs (goal ≥ {WORKER_GAIN_GOAL})",
         "value": paired("worker_gain")},
        {"figure": f"  its bound: one process's env share split over {w} workers for free",
         "value": f"{result['worker_gain_bound']:.2f}"},
        {"figure": f"{w} workers / 1 process, {n} Walker2d-v5 envs",
         "value": paired("walker2d_worker_gain")},
        {"figure": "biped / its physics only, the same layout (how near the physics limit)",
         "value": paired("physics_share")},
        {"figure": "biped physics only / Walker2d-v5 (the ratio's ceiling on this robot)",
         "value": paired("physics_ceiling")},
        {"figure": f"biped, {n} over {w} / the config's SubprocVecEnv",
         "value": paired("speedup_over_sb3")},
        {"figure": "resets prepared while idle / inline, the same layout",
         "value": paired("prepared_resets_gain")},
        {"figure": "with the privileged critic / plain hybrid, the same layout",
         "value": paired("privileged_critic_speed")},
        {"figure": "  and the actor's body rate, last action, 3 frames / plain hybrid",
         "value": paired("memory_speed")},
        {"figure": "privileged critic, an LSTM each (RecurrentPPO) / plain hybrid",
         "value": paired("recurrent_speed")},
        {"figure": "ratios: median over the rounds of each round's ratio (range)",
         "value": f"{result['repetitions']} rounds"},
    ]  # fmt: skip
