"""Ctrl-C held through a pipe exchange with the env workers.

A ``KeyboardInterrupt`` raised while the main process reads the workers' answers to a step
(worker 0's read, worker 1's not yet) leaves the pipes out of step: the vectorised env still
counts the step as pending, and closing it reads a second answer from worker 0, which never
comes. stable-baselines3's ``SubprocVecEnv.close`` then waits forever; that is how a Ctrl-C of
``biped train`` hung after its checkpoint was saved. Held here, the key press is raised as
the exchange ends, every answer read: the interrupted run closes its workers at once.
"""

from __future__ import annotations

import functools
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, TypeVar

from stable_baselines3.common.vec_env import SubprocVecEnv

Method = TypeVar("Method", bound=Callable[..., Any])


@contextmanager
def ctrl_c_held() -> Iterator[None]:
    """Within the block a Ctrl-C (SIGINT) is recorded, and raised as ``KeyboardInterrupt``
    when the block ends. Only where Python's own handler is installed, in the main thread:
    a handler someone else set (or ``SIG_IGN``, as in the workers) is left alone, and a
    nested block is part of the outer one."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return
    pressed: list[int] = []
    signal.signal(signal.SIGINT, lambda signum, _frame: pressed.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        if pressed:
            raise KeyboardInterrupt


def holding_ctrl_c(method: Method) -> Method:
    """``method`` run inside :func:`ctrl_c_held`."""

    @functools.wraps(method)
    def held(*args: Any, **kwargs: Any) -> Any:
        with ctrl_c_held():
            return method(*args, **kwargs)

    return held  # type: ignore[return-value]


class CtrlCSafeSubprocVecEnv(SubprocVecEnv):
    """SB3's ``SubprocVecEnv`` (one process per env) with Ctrl-C held through each of its
    pipe exchanges (module docstring); otherwise the same, bit for bit."""

    step_wait = holding_ctrl_c(SubprocVecEnv.step_wait)
    reset = holding_ctrl_c(SubprocVecEnv.reset)
    close = holding_ctrl_c(SubprocVecEnv.close)
    get_images = holding_ctrl_c(SubprocVecEnv.get_images)
    has_attr = holding_ctrl_c(SubprocVecEnv.has_attr)
    get_attr = holding_ctrl_c(SubprocVecEnv.get_attr)
    set_attr = holding_ctrl_c(SubprocVecEnv.set_attr)
    env_method = holding_ctrl_c(SubprocVecEnv.env_method)
    env_is_wrapped = holding_ctrl_c(SubprocVecEnv.env_is_wrapped)
