"""``BatchedSubprocVecEnv`` against stable-baselines3's own vectorised envs.

The reference is SB3's ``DummyVecEnv`` (and ``SubprocVecEnv``, what training used) over the
same envs and seeds: the same observations, rewards, dones and infos bit for bit, episode
ends included (auto-reset, ``terminal_observation``, ``TimeLimit.truncated``); PPO on it
learns the same weights as on ``SubprocVecEnv``; per-env calls reach the env they name; a
worker's exception is raised in the main process with its traceback, and ``close`` returns.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from training.rl.ctrl_c import CtrlCSafeSubprocVecEnv
from training.rl.vec_env import IDLE_S, BatchedSubprocVecEnv, WorkerError, blocks

START = "forkserver"


class Toy(gym.Env[np.ndarray, np.ndarray]):
    """Seeded random observations and rewards, episodes that end by falling (terminated,
    at random) or by the time limit (truncated), an info dict per step."""

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012

    def __init__(
        self,
        limit: int = 7,
        fail_at: int | None = None,
        hang_at: int | None = None,
        step_s: float = 0.0,
    ) -> None:
        self.observation_space = spaces.Box(-5.0, 5.0, (3,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.render_mode = "rgb_array"
        self.limit, self.fail_at, self.hang_at = limit, fail_at, hang_at
        self.step_s = step_s
        self.t = 0
        self.ticks = 0  # over every episode
        self.episodes = 0
        self.magnitude = 1.0

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self.t = 0
        self.episodes += 1
        offset = float((options or {}).get("offset", 0.0))
        observation = self.np_random.standard_normal(3).astype(np.float32) + offset
        return observation, {"episode": self.episodes, "offset": offset}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self.t += 1
        self.ticks += 1
        if self.fail_at is not None and self.ticks >= self.fail_at:
            raise ValueError(f"toy failure at tick {self.ticks}")
        if self.hang_at is not None and self.ticks >= self.hang_at:
            time.sleep(3600)
        time.sleep(self.step_s)
        observation = self.np_random.standard_normal(3).astype(np.float32)
        # the action enters the reward, so row i must reach env i; rewards of a few bits,
        # exact in float32 (DummyVecEnv keeps rewards in float32, SubprocVecEnv in float64)
        reward = float(np.round(8 * (float(action[0]) + observation[0])) / 8)
        terminated = bool(self.np_random.random() < 0.1)
        truncated = self.t >= self.limit
        return observation, reward, terminated, truncated, {"t": self.t, "a": action.copy()}

    def render(self) -> np.ndarray:
        return np.full((2, 2, 3), self.limit, np.uint8)

    def set_magnitude(self, value: float) -> float:
        self.magnitude = float(value)
        return self.magnitude * 10


class PreparingToy(Toy):
    """A Toy whose resets can be prepared ahead, counting the resets that found one."""

    def __init__(self, limit: int = 7, fail_to_prepare: bool = False) -> None:
        super().__init__(limit)
        self.prepared = False
        self.prepared_resets = 0
        self.fail_to_prepare = fail_to_prepare

    def prepare_next_episode(self) -> bool:
        if self.prepared or self.episodes == 0:
            return False
        if self.fail_to_prepare:
            raise RuntimeError("cannot build ahead")
        self.prepared = True
        return True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self.prepared_resets += self.prepared
        self.prepared = False
        return super().reset(seed=seed, options=options)


class ToyFactory:
    """Picklable, as the workers need (``Monitor``-wrapped as training's envs are)."""

    def __init__(self, **fields: Any) -> None:
        self.fields = fields

    def __call__(self) -> gym.Env:
        fields = dict(self.fields)
        toy = PreparingToy if fields.pop("preparing", False) else Toy
        return Monitor(toy(**fields))


class BipedFactory:
    def __init__(self, **fields: Any) -> None:
        self.fields = fields

    def __call__(self) -> gym.Env:
        from envs.walk_env import BipedWalkEnv

        return Monitor(BipedWalkEnv(**self.fields))


class Broken:
    def __call__(self) -> gym.Env:
        raise RuntimeError("no robot today")


def _same(a: Any, b: Any) -> None:
    """Equal, arrays bit for bit (dicts and lists recursively)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _same(a[key], b[key])
    elif isinstance(a, list | tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _same(x, y)
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def _run(venv: Any, steps: int, seed: int) -> list[Any]:
    """Reset with ``seed`` (per-env options), then seeded random actions; every output."""
    venv.seed(seed)
    venv.set_options([{"offset": float(i)} for i in range(venv.num_envs)])
    record: list[Any] = [venv.reset(), list(venv.reset_infos)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (venv.num_envs, 2)).astype(np.float32)
        observations, rewards, dones, infos = venv.step(actions)
        record.append((observations, rewards.astype(np.float32), dones, list(infos)))
    return record


def test_blocks_are_contiguous_and_balanced() -> None:
    assert blocks(5, 2) == [range(0, 3), range(3, 5)]
    assert blocks(8, 2) == [range(0, 4), range(4, 8)]
    assert blocks(3, 3) == [range(0, 1), range(1, 2), range(2, 3)]
    for bad in (0, 4):
        with pytest.raises(ValueError, match="workers"):
            blocks(3, bad)


@pytest.mark.parametrize(("n_envs", "workers"), [(1, 1), (4, 2), (5, 2), (3, 3)])
def test_outputs_equal_dummy_vec_env_bit_for_bit(n_envs: int, workers: int) -> None:
    """Over 40 steps (several episode ends of both kinds per env): every observation,
    reward, done, info (``terminal_observation``, ``TimeLimit.truncated`` and the
    Monitor's ``episode``) and reset info is DummyVecEnv's."""
    factories = [ToyFactory(limit=5 + i) for i in range(n_envs)]
    reference = DummyVecEnv(factories)  # type: ignore[arg-type]
    batched = BatchedSubprocVecEnv(factories, workers, start_method=START)
    try:
        expected, got = _run(reference, 40, seed=11), _run(batched, 40, seed=11)
    finally:
        reference.close()
        batched.close()
    # Monitor's episode record carries a wall-clock time: drop it before comparing
    for record in (expected, got):
        for step in record[2:]:
            for info in step[3]:
                if "episode" in info:
                    info["episode"].pop("t")
    ends = sum(int(step[2].sum()) for step in expected[2:])
    truncations = sum(
        info.get("TimeLimit.truncated", False) for step in expected[2:] for info in step[3]
    )
    assert ends > 2 * n_envs and 0 < truncations < ends  # both kinds of episode end seen
    _same(expected, got)


def test_rewards_and_reset_infos_as_subproc_vec_env() -> None:
    """What training used for several envs: rewards in the same dtype (float64), and the
    per-step reset infos SubprocVecEnv hands back."""
    factories = [ToyFactory(limit=4), ToyFactory(limit=6), ToyFactory(limit=5)]
    reference = SubprocVecEnv(factories, start_method=START)  # type: ignore[arg-type]
    batched = BatchedSubprocVecEnv(factories, 2, start_method=START)
    try:
        for venv in (reference, batched):
            venv.seed(3)
            venv.reset()
        rng = np.random.default_rng(0)
        for _ in range(20):
            actions = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
            expected, got = reference.step(actions), batched.step(actions)
            assert got[1].dtype == expected[1].dtype
            _same(list(expected[:3]), list(got[:3]))
            _same(list(reference.reset_infos), list(batched.reset_infos))
    finally:
        reference.close()
        batched.close()


def test_per_env_calls_reach_the_env_they_name() -> None:
    venv = BatchedSubprocVecEnv([ToyFactory(limit=3 + i) for i in range(5)], 2, START)
    try:
        assert venv.get_attr("limit") == [3, 4, 5, 6, 7]
        assert venv.get_attr("limit", indices=[4, 0, 3]) == [7, 3, 6]
        assert venv.env_method("set_magnitude", 0.5, indices=[3, 1]) == [5.0, 5.0]
        assert venv.get_attr("magnitude") == [1.0, 0.5, 1.0, 0.5, 1.0]
        assert venv.env_method("set_magnitude", value=0.25) == [2.5] * 5
        venv.set_attr("fail_at", 99, indices=2)
        assert venv.get_attr("fail_at") == [None, None, 99, None, None]
        assert venv.has_attr("magnitude") and not venv.has_attr("no_such_thing")
        assert venv.env_is_wrapped(Monitor) == [True] * 5
        venv.reset()
        assert [int(image[0, 0, 0]) for image in venv.get_images()] == [3, 4, 5, 6, 7]
        assert venv.render_mode == "rgb_array"
    finally:
        venv.close()


def test_a_worker_error_is_raised_with_its_traceback_and_close_returns() -> None:
    factories = [ToyFactory(), ToyFactory(), ToyFactory(fail_at=2), ToyFactory()]
    venv = BatchedSubprocVecEnv(factories, 2, START)
    venv.reset()
    venv.step(np.zeros((4, 2), np.float32))
    with pytest.raises(WorkerError, match=r"worker 1 \(envs 2-3\)[\s\S]*toy failure at tick 2"):
        venv.step(np.zeros((4, 2), np.float32))
    with pytest.raises(WorkerError, match="AttributeError"):  # the pipes are still in step
        venv.get_attr("no_such_thing")
    assert venv.get_attr("limit") == [7] * 4
    start = time.monotonic()
    venv.close()
    venv.close()  # twice is fine
    assert time.monotonic() - start < 30 and not any(p.is_alive() for p in venv.processes)


def test_an_env_that_cannot_be_built_is_an_error_not_a_hang() -> None:
    with pytest.raises(WorkerError, match="no robot today"):
        BatchedSubprocVecEnv([ToyFactory(), Broken(), ToyFactory()], 3, START)  # type: ignore[list-item]


def test_a_dead_worker_is_reported_and_close_returns() -> None:
    venv = BatchedSubprocVecEnv([ToyFactory() for _ in range(4)], 2, START)
    venv.reset()
    os.kill(venv.processes[0].pid, signal.SIGKILL)
    venv.processes[0].join(timeout=10)
    with pytest.raises(WorkerError, match=r"worker 0 \(envs 0-1\) exited.*exit code -9"):
        venv.step(np.zeros((4, 2), np.float32))
    venv.close()
    assert not any(p.is_alive() for p in venv.processes)


def test_close_while_a_step_is_pending_returns() -> None:
    venv = BatchedSubprocVecEnv([ToyFactory() for _ in range(3)], 2, START)
    venv.reset()
    venv.step_async(np.zeros((3, 2), np.float32))
    venv.close()
    assert venv.closed and not any(p.is_alive() for p in venv.processes)


def test_close_returns_when_a_worker_hangs_in_a_step() -> None:
    factories = [ToyFactory(), ToyFactory(hang_at=1)]
    venv = BatchedSubprocVecEnv(factories, 2, START, close_timeout_s=1.0)
    venv.reset()
    venv.step_async(np.zeros((2, 2), np.float32))
    start = time.monotonic()
    venv.close()
    assert time.monotonic() - start < 10 and not any(p.is_alive() for p in venv.processes)


@pytest.mark.parametrize("layout", ["one process per env", "batched"])
def test_a_ctrl_c_between_two_workers_answers_is_held_and_close_returns(layout: str) -> None:
    """A Ctrl-C that lands after worker 0 answered a step and before worker 1 (its env takes
    1 s a step) is raised when ``step_wait`` has read both answers, so ``close`` finds the
    pipes in step and returns at once. Raised where it landed, SB3's ``SubprocVecEnv.close``
    waits forever for a second answer from worker 0 (``training/rl/ctrl_c.py``)."""
    factories = [ToyFactory(), ToyFactory(step_s=1.0)]
    venv: Any
    if layout == "batched":
        venv = BatchedSubprocVecEnv(factories, 2, START, prepare_resets=False)
    else:
        venv = CtrlCSafeSubprocVecEnv(factories, start_method=START)
    venv.reset()
    # Python's own handler, as in a terminal (a shell without job control starts a
    # background command with SIGINT ignored, and pytest keeps that)
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        venv.step_async(np.zeros((2, 2), np.float32))
        threading.Timer(0.3, os.kill, (os.getpid(), signal.SIGINT)).start()
        start = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            venv.step_wait()
        assert time.monotonic() - start > 0.9, "raised before worker 1 answered"
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)
    closing = threading.Thread(target=venv.close, daemon=True)
    start = time.monotonic()
    closing.start()
    closing.join(timeout=30)
    assert not closing.is_alive(), "close waits for an answer that will not come"
    assert time.monotonic() - start < 5 and not any(p.is_alive() for p in venv.processes)


def test_ppo_learns_the_same_weights_as_on_subproc_vec_env(tmp_path: Path) -> None:
    """Two rollouts and updates of PPO under VecNormalize: the same weights bit for bit
    whether two envs run one per SubprocVecEnv process or as one batched pair."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    weights = []
    for make in (
        lambda f: SubprocVecEnv(f, start_method=START),
        lambda f: BatchedSubprocVecEnv(f, 1, start_method=START),
    ):
        venv = VecNormalize(make([ToyFactory(limit=9), ToyFactory(limit=6)]))
        venv.seed(5)
        model = PPO("MlpPolicy", venv, n_steps=32, batch_size=16, n_epochs=2, seed=5)
        model.learn(128)
        weights.append({k: v.detach().numpy().copy() for k, v in model.policy.state_dict().items()})
        venv.close()
    _same(weights[0], weights[1])


@pytest.mark.parametrize(
    ("prepare_resets", "fail_to_prepare"), [(True, False), (False, False), (True, True)]
)
def test_idle_workers_prepare_resets_without_changing_the_outputs(
    prepare_resets: bool, fail_to_prepare: bool
) -> None:
    """A pause longer than ``IDLE_S`` between steps (the learner updating) is when a worker
    builds its envs' next episodes: with a pause before every step, every episode end finds
    its reset prepared (none with ``prepare_resets=False``), and the outputs stay
    DummyVecEnv's. A build that fails in the idle time stops the preparing, not the
    worker."""
    preparing = prepare_resets and not fail_to_prepare
    factories = [
        ToyFactory(limit=3, preparing=True, fail_to_prepare=fail_to_prepare) for _ in range(3)
    ]
    reference = DummyVecEnv(factories)  # type: ignore[arg-type]
    batched = BatchedSubprocVecEnv(factories, 2, start_method=START, prepare_resets=prepare_resets)
    try:
        records = []
        for venv in (reference, batched):
            venv.seed(4)
            record: list[Any] = [venv.reset()]
            rng = np.random.default_rng(4)
            for _ in range(24):
                if venv is batched:  # idle: wait for every env's next episode to be built
                    deadline = time.monotonic() + 30.0
                    time.sleep(3 * IDLE_S)
                    while preparing and not all(venv.get_attr("prepared")):
                        assert time.monotonic() < deadline, "the idle workers prepared nothing"
                        time.sleep(IDLE_S)
                actions = rng.uniform(-1, 1, (3, 2)).astype(np.float32)
                observations, rewards, dones, infos = venv.step(actions)
                for info in infos:
                    info.get("episode", {}).pop("t", None)
                record.append((observations, rewards.astype(np.float32), dones, infos))
            records.append(record)
        _same(records[0], records[1])
        assert sum(reference.get_attr("prepared_resets")) == 0
        ends = sum(int(step[2].sum()) for step in records[0][1:])
        assert ends > 6
        assert sum(batched.get_attr("prepared_resets")) == (ends if preparing else 0)
    finally:
        reference.close()
        batched.close()


def test_biped_episodes_prepared_by_idle_workers_are_bit_for_bit_the_resets(
    short_configs: Path,
) -> None:
    """The biped's resets prepared in a worker's idle time: through an episode end, every
    observation, reward and done is DummyVecEnv's over the same envs and seeds."""
    factories = [BipedFactory(config_dir=str(short_configs), mode="hybrid")] * 2
    reference = DummyVecEnv(factories)  # type: ignore[arg-type]
    batched = BatchedSubprocVecEnv(factories, 2, start_method=START)
    try:
        records = []
        for venv in (reference, batched):
            venv.seed(9)
            record: list[Any] = [venv.reset()]
            if venv is batched:  # the workers build both next episodes meanwhile
                deadline = time.monotonic() + 60.0
                while not all(venv.get_attr("next_episode_prepared")):
                    assert time.monotonic() < deadline, "the idle workers prepared nothing"
                    time.sleep(0.2)
            ends, after = 0, 0
            rng = np.random.default_rng(9)
            while after < 20:  # into both next episodes
                actions = rng.uniform(-0.5, 0.5, (2, 12)).astype(np.float32)
                observations, rewards, dones, _ = venv.step(actions)
                ends += int(dones.sum())
                after += ends >= 2
                record.append((observations, rewards.astype(np.float32), dones))
            records.append(record)
        _same(records[0], records[1])
        assert batched.get_attr("prepared_resets") == [1, 1]
    finally:
        reference.close()
        batched.close()
