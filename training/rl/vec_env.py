"""``BatchedSubprocVecEnv``: several robots per worker process, stepped as one call.

stable-baselines3's ``SubprocVecEnv`` gives every env its own process: each vectorised step
is one pipe round trip per env, and the main process's own work per step (the policy's
forward pass, ``VecNormalize``, the rollout buffer) runs while every worker waits. On two
cores that serial part is about as long as a control tick of the biped, so a second worker
gained nothing (``biped bench train``). Here ``n`` envs are spread over ``workers``
processes, each holding a contiguous block of them (worker 0 the first ``ceil(n / w)``,
...): one round trip per worker steps its whole block, and the main process's per-step
cost is paid once per ``n`` env steps rather than once per ``workers``.

What the envs see is exactly what SB3's vectorised envs give them: env ``i`` is reset
with ``seed(s)``'s ``s + i`` and its options, stepped with row ``i`` of the actions, and
reset automatically at the end of an episode, the final observation in
``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` set as SB3 sets it; the
observations, rewards, dones and infos are those of ``DummyVecEnv`` over the same envs, bit
for bit (``tests/test_vec_env.py``). An exception inside a worker is sent back and raised in
the main process as :class:`WorkerError` with the worker's traceback (the worker stays up, so
``close`` still works); a worker that died is reported with its exit code. A Ctrl-C is held
until the exchange under way ends (``training/rl/ctrl_c.py``), so the pipes stay in step.

Resets in the idle time: an env with a ``prepare_next_episode()`` method (the biped's:
building an episode is its whole reset, about 0.12 s) has its next episode built by its
worker whenever no command has come for ``IDLE_S`` after an answer: while the main process
runs the PPO update, or validates, or writes a checkpoint. An episode end then swaps the
built episode in instead of stopping its worker's robots, and the other worker's with them,
for a reset. The episodes are the ones the resets would have built (same seeds, bit for
bit), so this changes when the work is done, never what the envs give
(``prepare_resets=False`` turns it off). It pays when the update outlasts a build (8 or 16
robots, ``biped bench train``); with 2 robots and 1,024-step rollouts it gains nothing.
"""

from __future__ import annotations

import itertools
import multiprocessing as mp
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import (
    CloudpickleWrapper,
    VecEnv,
    VecEnvIndices,
    VecEnvObs,
    VecEnvStepReturn,
)

from training.rl.ctrl_c import holding_ctrl_c

EnvFactory = Callable[[], gym.Env]
# A pause longer than a rollout step's own (the policy's forward pass, VecNormalize: about
# 1 ms; the other worker's lag: a few ms): the learner is updating, not waiting.
IDLE_S = 0.02


class WorkerError(RuntimeError):
    """An exception raised inside a worker process (its traceback in the message)."""


def blocks(n_envs: int, workers: int) -> list[range]:
    """The env indices each worker holds: contiguous, sizes differing by at most one."""
    if not 1 <= workers <= n_envs:
        raise ValueError(f"workers must be in [1, n_envs = {n_envs}], got {workers}")
    size, extra = divmod(n_envs, workers)
    edges = [0]
    for w in range(workers):
        edges.append(edges[-1] + size + (w < extra))
    return [range(a, b) for a, b in itertools.pairwise(edges)]


def _stack(observations: Sequence[Any], space: spaces.Space) -> Any:
    """Observations of single envs stacked along a new first axis (SB3's ``_stack_obs``)."""
    if isinstance(space, spaces.Dict):
        return {key: np.stack([o[key] for o in observations]) for key in space.spaces}
    if isinstance(space, spaces.Tuple):
        return tuple(np.stack([o[i] for o in observations]) for i in range(len(space.spaces)))
    return np.stack(observations)


def _concatenate(batches: Sequence[Any], space: spaces.Space) -> Any:
    """The workers' stacked observations joined along the env axis."""
    if isinstance(space, spaces.Dict):
        return {key: np.concatenate([b[key] for b in batches]) for key in space.spaces}
    if isinstance(space, spaces.Tuple):
        return tuple(np.concatenate([b[i] for b in batches]) for i in range(len(space.spaces)))
    return np.concatenate(batches)


class _Block:
    """A worker's envs and the commands it answers (run inside the worker process)."""

    def __init__(self, factories: Sequence[EnvFactory]) -> None:
        from stable_baselines3.common.vec_env.patch_gym import _patch_env

        self.envs = [_patch_env(factory()) for factory in factories]
        self.space = self.envs[0].observation_space
        # SubprocVecEnv's workers hand back the last reset's info with every step
        self.reset_infos: list[dict[str, Any]] = [{} for _ in self.envs]
        self.preparers = [
            env.get_wrapper_attr("prepare_next_episode")
            for env in self.envs
            if _has_wrapper_attr(env, "prepare_next_episode")
        ]

    def prepare_one(self) -> bool:
        """Build one env's next episode ahead; False if every env has its own built."""
        return any(prepare() for prepare in self.preparers)

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        observations, rewards, dones, infos = [], [], [], []
        for k, (env, action) in enumerate(zip(self.envs, actions, strict=True)):
            observation, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            info["TimeLimit.truncated"] = truncated and not terminated
            if done:
                info["terminal_observation"] = observation
                observation, self.reset_infos[k] = env.reset()
            observations.append(observation)
            rewards.append(reward)
            dones.append(done)
            infos.append(info)
        return _stack(observations, self.space), rewards, dones, infos, list(self.reset_infos)

    def reset(self, seeds: Sequence[int | None], options: Sequence[dict[str, Any]]) -> Any:
        observations = []
        for k, (env, seed, option) in enumerate(zip(self.envs, seeds, options, strict=True)):
            extra = {"options": option} if option else {}
            observation, self.reset_infos[k] = env.reset(seed=seed, **extra)
            observations.append(observation)
        return _stack(observations, self.space), list(self.reset_infos)

    def answer(self, command: str, data: Any) -> Any:
        if command == "step":
            return self.step(data)
        if command == "reset":
            return self.reset(*data)
        if command == "env_method":
            local, name, args, kwargs = data
            return [self.envs[k].get_wrapper_attr(name)(*args, **kwargs) for k in local]
        if command == "get_attr":
            local, name = data
            return [self.envs[k].get_wrapper_attr(name) for k in local]
        if command == "set_attr":
            local, name, value = data
            for k in local:
                setattr(self.envs[k], name, value)
            return None
        if command == "has_attr":
            return all(_has_wrapper_attr(env, data) for env in self.envs)
        if command == "is_wrapped":
            from stable_baselines3.common.env_util import is_wrapped

            local, wrapper = data
            return [is_wrapped(self.envs[k], wrapper) for k in local]
        if command == "render":
            return [self.envs[k].render() for k in data]
        if command == "get_spaces":
            return self.envs[0].observation_space, self.envs[0].action_space
        raise NotImplementedError(f"unknown command {command!r}")

    def close(self) -> None:
        for env in self.envs:
            env.close()


def _has_wrapper_attr(env: gym.Env, name: str) -> bool:
    try:
        env.get_wrapper_attr(name)
    except AttributeError:
        return False
    return True


def _worker(
    remote: Connection, parent: Connection, wrapped: CloudpickleWrapper, prepare_resets: bool
) -> None:
    """A worker's loop: build its block, then answer ``(command, data)`` until ``close``;
    between commands, with ``prepare_resets``, build episodes ahead when idle (module doc).

    Every answer is ``(True, result)`` or ``(False, traceback)``: an exception is the main
    process's to raise, and the worker keeps serving (``close`` must still get through).
    """
    parent.close()
    block: _Block | None = None
    try:
        block = _Block(wrapped.var)
        remote.send((True, None))
    except Exception:
        remote.send((False, traceback.format_exc()))
    while True:
        try:
            if prepare_resets and block is not None:
                prepare_resets = _prepare_while_idle(remote, block)
            command, data = remote.recv()
        except (EOFError, KeyboardInterrupt):
            break
        if command == "close":
            if block is not None:
                block.close()
            remote.send((True, None))
            remote.close()
            break
        try:
            if block is None:
                raise RuntimeError("the worker's envs were never built (see the first error)")
            remote.send((True, block.answer(command, data)))
        except Exception:
            remote.send((False, traceback.format_exc()))


def _prepare_while_idle(remote: Connection, block: _Block) -> bool:
    """Build episodes ahead until a command waits or none is left to build; False if a
    build failed: the worker stops preparing, and the reset that needs the episode builds
    it and reports the error in its answer, as without preparation."""
    try:
        while not remote.poll(IDLE_S) and block.prepare_one():
            pass
    except (EOFError, KeyboardInterrupt):
        raise
    except Exception:
        sys.stderr.write(
            "training.rl.vec_env: building an episode ahead failed; this worker builds its "
            f"episodes at reset from now on:\n{traceback.format_exc()}"
        )
        return False
    return True


class BatchedSubprocVecEnv(VecEnv):
    """``len(env_fns)`` envs over ``workers`` processes, each stepping its block in one call.

    Parameters
    ----------
    env_fns : sequence of callables
        One picklable constructor per env (env ``i`` is built by ``env_fns[i]`` in the
        worker that holds it).
    workers : int
        The number of worker processes, 1 to ``len(env_fns)``; blocks are contiguous and
        differ in size by at most one (:func:`blocks`).
    start_method : str or None
        ``multiprocessing``'s start method (``forkserver``, ``spawn``, ``fork``); ``None`` =
        forkserver where available, as SB3.
    close_timeout_s : float
        How long :meth:`close` waits for the workers (a pending step, the envs' own
        ``close``) before it terminates them.
    prepare_resets : bool
        Build the envs' next episodes while the workers are idle (module docstring); the
        same results either way.
    """

    def __init__(
        self,
        env_fns: Sequence[EnvFactory],
        workers: int,
        start_method: str | None = None,
        close_timeout_s: float = 10.0,
        prepare_resets: bool = True,
    ) -> None:
        self.close_timeout_s = close_timeout_s
        self.waiting = False
        self.closed = False
        self.blocks = blocks(len(env_fns), workers)
        if start_method is None:
            available = mp.get_all_start_methods()
            start_method = "forkserver" if "forkserver" in available else "spawn"
        context = mp.get_context(start_method)
        self.remotes: list[Connection] = []
        self.processes: list[Any] = []
        for block in self.blocks:
            remote, work_remote = context.Pipe()
            factories = CloudpickleWrapper([env_fns[i] for i in block])
            # daemon: a crashed main process must not leave workers behind
            process = context.Process(  # type: ignore[attr-defined]
                target=_worker,
                args=(work_remote, remote, factories, prepare_resets),
                daemon=True,
            )
            process.start()
            work_remote.close()
            self.remotes.append(remote)
            self.processes.append(process)
        try:
            self._gather(range(workers))  # every block built, or the first error raised
            self._send(0, ("get_spaces", None))
            observation_space, action_space = self._receive(0)
        except BaseException:
            self.close()
            raise
        # env index -> (worker, index within its block)
        self._where = [(w, k) for w, block in enumerate(self.blocks) for k in range(len(block))]
        super().__init__(len(env_fns), observation_space, action_space)

    # ------------------------------------------------------------------ transport

    def _send(self, worker: int, message: tuple[str, Any]) -> None:
        try:
            self.remotes[worker].send(message)
        except (BrokenPipeError, ConnectionResetError):
            raise self._gone(worker) from None

    def _gone(self, worker: int) -> WorkerError:
        process = self.processes[worker]
        process.join(timeout=1.0)
        return WorkerError(
            f"worker {worker} (envs {self._span(worker)}) exited without answering "
            f"(exit code {process.exitcode})"
        )

    def _receive(self, worker: int) -> Any:
        ok, result = self._receive_raw(worker)
        if not ok:
            raise self._error(worker, result)
        return result

    def _receive_raw(self, worker: int) -> tuple[bool, Any]:
        try:
            reply: tuple[bool, Any] = self.remotes[worker].recv()
        except (EOFError, ConnectionResetError):
            raise self._gone(worker) from None
        return reply

    def _error(self, worker: int, trace: str) -> WorkerError:
        return WorkerError(f"in worker {worker} (envs {self._span(worker)}):\n{trace}")

    def _span(self, worker: int) -> str:
        block = self.blocks[worker]
        return f"{block.start}-{block.stop - 1}"

    def _gather(self, workers: Sequence[int]) -> list[Any]:
        """Every listed worker's answer (all read, so the pipes stay in step), then the first
        error raised."""
        replies: list[tuple[bool, Any]] = []
        first: WorkerError | None = None
        for w in workers:
            try:
                ok, result = self._receive_raw(w)
            except WorkerError as gone:
                ok, result = False, None
                first = first or gone
            if not ok and first is None:
                first = self._error(w, result)
            replies.append((ok, result))
        if first is not None:
            raise first
        return [result for _, result in replies]

    def _by_worker(self, indices: VecEnvIndices) -> dict[int, list[int]]:
        """Local indices per worker for the envs ``indices`` names, in the given order."""
        grouped: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            worker, local = self._where[i]
            grouped.setdefault(worker, []).append(local)
        return grouped

    @holding_ctrl_c
    def _ask(self, command: str, indices: VecEnvIndices, *data: Any) -> list[Any]:
        """A per-env command on the envs ``indices`` names; results in the order given."""
        order = list(self._get_indices(indices))
        grouped = self._by_worker(order)
        for worker, local in grouped.items():
            self._send(worker, (command, (local, *data)))
        answers = dict(zip(grouped, self._gather(list(grouped)), strict=True))
        taken = dict.fromkeys(grouped, 0)
        results = []
        for i in order:  # the workers answered in their local order: pick them back in ours
            worker, _ = self._where[i]
            results.append(answers[worker][taken[worker]])
            taken[worker] += 1
        return results

    # ------------------------------------------------------------------ VecEnv API

    def step_async(self, actions: np.ndarray) -> None:
        for worker, block in enumerate(self.blocks):
            self._send(worker, ("step", actions[block.start : block.stop]))
        self.waiting = True

    @holding_ctrl_c
    def step_wait(self) -> VecEnvStepReturn:
        try:
            replies = self._gather(range(len(self.remotes)))
        finally:
            self.waiting = False
        observations = _concatenate([r[0] for r in replies], self.observation_space)
        rewards = np.array([x for r in replies for x in r[1]])
        dones = np.array([x for r in replies for x in r[2]])
        infos = [x for r in replies for x in r[3]]
        self.reset_infos = [x for r in replies for x in r[4]]
        return observations, rewards, dones, infos

    @holding_ctrl_c
    def reset(self) -> VecEnvObs:
        for worker, block in enumerate(self.blocks):
            seeds = [self._seeds[i] for i in block]
            options = [self._options[i] for i in block]
            self._send(worker, ("reset", (seeds, options)))
        replies = self._gather(range(len(self.remotes)))
        self.reset_infos = [x for r in replies for x in r[1]]
        # seeds and options are used once (SB3)
        self._reset_seeds()
        self._reset_options()
        return _concatenate([r[0] for r in replies], self.observation_space)

    @holding_ctrl_c
    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        for remote in self.remotes:
            try:
                if self.waiting and remote.poll(self.close_timeout_s):
                    remote.recv()  # the pending step's answer
                remote.send(("close", None))
            except (OSError, EOFError):
                pass  # already gone: nothing to close
        self.waiting = False
        deadline = time.monotonic() + self.close_timeout_s
        for remote, process in zip(self.remotes, self.processes, strict=True):
            try:
                if remote.poll(max(0.0, deadline - time.monotonic())):
                    remote.recv()  # its envs closed
            except (OSError, EOFError):
                pass
            process.join(timeout=max(0.0, deadline - time.monotonic()))
            if process.is_alive():  # stuck in a step or an env's close: ours must not hang
                process.terminate()
                process.join()
            remote.close()

    @holding_ctrl_c
    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        for worker, block in enumerate(self.blocks):
            self._send(worker, ("render", list(range(len(block)))))
        return [image for images in self._gather(range(len(self.remotes))) for image in images]

    @holding_ctrl_c
    def has_attr(self, attr_name: str) -> bool:
        for worker in range(len(self.remotes)):
            self._send(worker, ("has_attr", attr_name))
        return all(self._gather(range(len(self.remotes))))

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._ask("get_attr", indices, attr_name)

    @holding_ctrl_c
    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        grouped = self._by_worker(indices)
        for worker, local in grouped.items():
            self._send(worker, ("set_attr", (local, attr_name, value)))
        self._gather(list(grouped))

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return self._ask("env_method", indices, method_name, method_args, method_kwargs)

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return self._ask("is_wrapped", indices, wrapper_class)
