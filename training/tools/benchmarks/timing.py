"""A timer of a controller's physics alone, for the benches' overhead figures."""

from __future__ import annotations

import time
from collections.abc import Iterator
from contextlib import contextmanager

from envs.controller import Controller


@contextmanager
def physics_timed(controller: Controller) -> Iterator[list[float]]:
    """Only ``PhysicsStage.step`` timed on this controller (its seconds accumulate in the
    yielded list): the ticks' own physics, for an overhead measured on the same ticks."""
    physics = controller.physics
    step = physics.step
    seconds = [0.0]
    clock = time.perf_counter

    def timed() -> None:
        start = clock()
        step()
        seconds[0] += clock() - start

    physics.step = timed  # type: ignore[method-assign]
    try:
        yield seconds
    finally:
        del physics.step
