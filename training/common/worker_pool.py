"""Episodes in worker processes that survive a worker's death (issue 24).

``concurrent.futures.ProcessPoolExecutor`` breaks as a whole when one of its workers dies
(the kernel's OOM killer, a segfault in a native library, a ``kill``): every job not yet
finished then fails with ``BrokenProcessPool``, and an evaluation of hours would stop
there. :func:`survive_worker_deaths` runs the jobs in a pool, and the ones a broken pool
did not finish each again alone, in a fresh one-worker pool: a job that finishes there is
given like the others, a job whose worker dies there too is the one that kills its worker,
and is given as lost (with why), so the caller reports it and goes on. Every job that
finished is given as soon as it is known, so a caller that saves each one at once loses
nothing that was finished.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Generic, TypeVar

JobT = TypeVar("JobT")
ResultT = TypeVar("ResultT")


@dataclass(frozen=True)
class Outcome(Generic[JobT, ResultT]):
    """One job's end: its result, or ``None`` with ``lost`` saying why."""

    job: JobT
    result: ResultT | None
    lost: str = ""


def survive_worker_deaths(
    function: Callable[[JobT], ResultT], jobs: Sequence[JobT], workers: int
) -> Iterator[Outcome[JobT, ResultT]]:
    """Every job's :class:`Outcome`: the finished in the order they are collected (the
    jobs' order while the pool holds), then the ones a dead worker interrupted, each rerun
    alone (module docstring). An exception raised by ``function`` itself is raised here, as
    ``ProcessPoolExecutor.map`` raises it."""
    interrupted: list[JobT] = []
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures: list[tuple[JobT, Future[ResultT]]] = [
            (job, pool.submit(function, job)) for job in jobs
        ]
        for job, future in futures:
            try:
                result = future.result()
            except BrokenProcessPool:
                interrupted.append(job)
                continue
            yield Outcome(job, result)
    for job in interrupted:
        with ProcessPoolExecutor(max_workers=1) as alone:
            try:
                result = alone.submit(function, job).result()
            except BrokenProcessPool:
                yield Outcome(job, None, "its worker died twice, the second time running it alone")
                continue
        yield Outcome(job, result)
