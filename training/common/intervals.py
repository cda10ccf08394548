"""Across-seed aggregate statistics for the comparison report, as the field reports them.

Agarwal et al. 2021, "Deep Reinforcement Learning at the Edge of the Statistical
Precipice" (NeurIPS; its library is ``rliable``), argue that with the usual 3-10 runs per
configuration a mean or a median over runs hides the uncertainty, and recommend instead:

- the interquartile mean (IQM) over all runs x tasks (scenarios), robust to the outlier
  runs that a mean follows and less noisy than the median (:func:`iqm`);
- stratified-bootstrap confidence intervals: runs resampled with replacement *within each
  task*, the tasks themselves kept fixed (:func:`stratified_bootstrap_ci`);
- the average probability of improvement P(X > Y), one Mann-Whitney U statistic per task
  (:func:`probability_of_improvement`, :func:`probability_of_improvement_ci`);
- scores normalised per task before aggregating, so that scenarios of different scales
  weigh alike (:func:`normalise`, e.g. open loop as 0 and the paper's corrector as 1).

The definitions follow ``rliable`` (``metrics.aggregate_iqm``,
``metrics.probability_of_improvement``, ``library.StratifiedBootstrap`` with the
``percentile`` interval of ``arch``) so that numbers here and there agree; the project does
not depend on ``rliable``. A fall rate over episodes gets :func:`binomial_ci`, the Wilson
score interval.

Score arrays are ``(runs, tasks)``: row ``n`` is seed ``n``, column ``m`` scenario ``m``.
All functions are pure; randomness only through a ``numpy.random.Generator`` handed in.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import stats as _scipy_stats

from estimation.checks import finite_array

IQM_PROPORTION = 0.25
"""Fraction cut from each end before averaging: the interquartile mean (rliable's 0.25)."""

Statistic = Callable[[NDArray[np.float64]], float]
"""An aggregate of a ``(runs, tasks)`` score array to one number (e.g. :func:`iqm`)."""


class Estimate(NamedTuple):
    """A point estimate with its confidence interval ``[low, high]``; unpacks as a tuple."""

    point: float
    low: float
    high: float


# ---------------------------------------------------------------------------------------
# validation helpers


def _scores(value: ArrayLike, name: str, ndims: tuple[int, ...]) -> NDArray[np.float64]:
    """``value`` as a non-empty finite float array with one of ``ndims`` dimensions."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim not in ndims:
        wanted = " or ".join(f"{d}-D" for d in ndims)
        raise ValueError(f"{name} must be {wanted}, got shape {array.shape}")
    array = finite_array(array, name, (-1,) * array.ndim)
    if array.size == 0:
        raise ValueError(f"{name} must not be empty, got shape {array.shape}")
    return array


def _runs_by_tasks(value: ArrayLike, name: str, min_runs: int = 1) -> NDArray[np.float64]:
    """``value`` as a finite ``(runs, tasks)`` array with at least ``min_runs`` rows."""
    array = _scores(value, name, (2,))
    if array.shape[0] < min_runs:
        raise ValueError(
            f"{name} needs at least {min_runs} runs (rows) per task, got shape {array.shape}"
        )
    return array


def _reps(reps: int) -> int:
    try:
        count = operator.index(reps)
    except TypeError:
        raise ValueError(f"reps must be an integer, got {reps!r}") from None
    if isinstance(reps, bool) or count < 1:
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")
    return count


def _confidence(confidence: float) -> float:
    level = float(confidence)
    if not 0.0 < level < 1.0:  # also rejects NaN
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return level


def _generator(rng: np.random.Generator) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return rng


def _percentile_interval(replicates: NDArray[np.float64], confidence: float) -> tuple[float, float]:
    """The percentile interval of bootstrap replicates (arch's ``method='percentile'``)."""
    tail = 100.0 * (1.0 - confidence) / 2.0
    low, high = np.percentile(replicates, [tail, 100.0 - tail])
    return float(low), float(high)


def _resample_within_tasks(
    scores: NDArray[np.float64], reps: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """``reps`` stratified resamples of ``(runs, tasks)`` scores: ``(reps, runs, tasks)``.

    Each column (task) is resampled on its own: ``runs`` rows drawn with replacement.
    """
    runs, tasks = scores.shape
    rows = rng.integers(0, runs, size=(reps, runs, tasks))
    return scores[rows, np.arange(tasks)]


# ---------------------------------------------------------------------------------------
# point estimates


def iqm(scores: ArrayLike) -> float:
    """Interquartile mean of all scores: the mean of the middle half after sorting.

    Agarwal et al. 2021, section 4 ("IQM"), as ``rliable.metrics.aggregate_iqm``:
    ``scipy.stats.trim_mean(scores, 0.25, axis=None)``, the scores of all runs and tasks
    pooled. ``trim_mean`` cuts ``floor(0.25 N)`` of the ``N`` scores from each end, so
    ``N < 4`` gives the plain mean and ``N = 10`` averages the 6 middle scores.

    Parameters
    ----------
    scores : array_like
        1-D (runs) or 2-D ``(runs, tasks)``; finite, not empty.

    Returns
    -------
    float
        The interquartile mean.

    Raises
    ------
    ValueError
        If ``scores`` is not 1-D or 2-D, is empty, or has a NaN or an inf.
    """
    array = _scores(scores, "scores", (1, 2))
    return float(_scipy_stats.trim_mean(array, IQM_PROPORTION, axis=None))


def probability_of_improvement(x: ArrayLike, y: ArrayLike) -> float:
    """Average probability of improvement P(X > Y) over tasks.

    Agarwal et al. 2021, section 4 ("probability of improvement"), as
    ``rliable.metrics.probability_of_improvement``: for each task ``m``,
    ``P(X_m > Y_m) = U_m / (n_x n_y)`` with the Mann-Whitney statistic
    ``U_m = sum_ij [x_im > y_jm] + 1/2 [x_im = y_jm]`` (ties count one half), and the
    result is the mean over tasks. 0.5 means neither is better; P(X > Y) + P(Y > X) = 1.
    The pairs are counted directly, so identical columns give 0.5 by the formula (rliable
    special-cases them, as ``scipy.stats.mannwhitneyu`` once failed on them).

    Parameters
    ----------
    x : array_like
        ``(runs_x, tasks)`` scores of configuration X; finite, not empty.
    y : array_like
        ``(runs_y, tasks)`` scores of configuration Y, same tasks in the same order
        (``runs_y`` may differ from ``runs_x``).

    Returns
    -------
    float
        P(X > Y) averaged over tasks, in [0, 1].

    Raises
    ------
    ValueError
        If ``x`` or ``y`` is not 2-D, is empty, has a NaN or an inf, or if their numbers of
        tasks differ.
    """
    xs = _runs_by_tasks(x, "x")
    ys = _runs_by_tasks(y, "y")
    _same_tasks(xs, ys)
    return float(np.mean(_improvement_by_task(xs, ys)))


def _same_tasks(xs: NDArray[np.float64], ys: NDArray[np.float64]) -> None:
    if xs.shape[1] != ys.shape[1]:
        raise ValueError(
            f"x and y must have the same number of tasks (columns), "
            f"got x {xs.shape} and y {ys.shape}"
        )


def _improvement_by_task(xs: NDArray[np.float64], ys: NDArray[np.float64]) -> NDArray[np.float64]:
    """U / (n_x n_y) per task, for arrays ``(..., runs_x, tasks)`` and ``(..., runs_y, tasks)``."""
    left = xs[..., :, np.newaxis, :]
    right = ys[..., np.newaxis, :, :]
    wins = (left > right).astype(np.float64) + 0.5 * (left == right)
    result: NDArray[np.float64] = wins.mean(axis=(-3, -2))
    return result


def normalise(scores: ArrayLike, low: ArrayLike, high: ArrayLike) -> NDArray[np.float64]:
    """Per-task min-max normalisation: ``(scores - low) / (high - low)``, task by task.

    Agarwal et al. 2021 aggregate normalised scores (as Atari's human-normalised score,
    random play 0 and a human 1) so that tasks of different scales weigh alike. Here, for
    instance, open loop is 0 and the paper's corrector is 1 in every scenario. ``high``
    may be below ``low`` for a score where lower is better: 1 still means "as good as the
    reference" and 0 "as the baseline". Scores outside ``[low, high]`` map outside [0, 1].

    Parameters
    ----------
    scores : array_like
        ``(runs, tasks)``, or 1-D ``(tasks,)``: the last axis is the task.
    low : array_like
        The score that maps to 0: a scalar (every task) or one per task, ``(tasks,)``.
    high : array_like
        The score that maps to 1: a scalar or ``(tasks,)``.

    Returns
    -------
    numpy.ndarray
        The normalised scores, the shape of ``scores``.

    Raises
    ------
    ValueError
        If any array is empty or has a NaN or an inf, if ``low`` or ``high`` is neither a
        scalar nor one value per task, or if ``high == low`` for some task (no scale).
    """
    array = _scores(scores, "scores", (1, 2))
    tasks = array.shape[-1]
    lows = _per_task(low, "low", tasks)
    highs = _per_task(high, "high", tasks)
    span = highs - lows
    flat = np.flatnonzero(span == 0.0)
    if flat.size:
        raise ValueError(
            f"high equals low for task(s) {flat.tolist()} (low {lows[flat].tolist()}): "
            "a zero range cannot normalise; choose a reference that differs from the baseline"
        )
    result: NDArray[np.float64] = (array - lows) / span
    return result


def _per_task(value: ArrayLike, name: str, tasks: int) -> NDArray[np.float64]:
    """``value`` broadcast to ``(tasks,)``: a finite scalar, or one finite value per task."""
    array = np.asarray(value, dtype=np.float64)
    if array.ndim == 0:
        array = finite_array(array, name, ())
        return np.full(tasks, float(array))
    return finite_array(array, name, (tasks,))


# ---------------------------------------------------------------------------------------
# interval estimates


def stratified_bootstrap_ci(
    scores_by_task: ArrayLike,
    statistic: Statistic = iqm,
    *,
    reps: int = 2000,
    confidence: float = 0.95,
    rng: np.random.Generator,
) -> Estimate:
    """A statistic of ``(runs, tasks)`` scores with its stratified-bootstrap interval.

    Agarwal et al. 2021, section 4, as ``rliable.library``
    (``StratifiedBootstrap``, ``get_interval_estimates(method='percentile')``): each of
    ``reps`` replicates resamples the runs of every task independently, with replacement
    (the tasks are kept, not resampled); the interval is the ``(1 - confidence) / 2`` and
    ``(1 + confidence) / 2`` percentiles of the replicates' statistic (linear
    interpolation, as ``arch`` takes them). The point estimate is the statistic of the
    scores themselves. rliable defaults to 50 000 replicates; with 2000 the Monte Carlo
    standard error of a 95 % limit is about 1.5 % of the interval's width (normal
    replicates).

    Parameters
    ----------
    scores_by_task : array_like
        ``(runs, tasks)`` scores, at least 2 runs (one run resamples to itself and gives
        no interval); finite.
    statistic : callable, optional
        ``(runs, tasks)`` array to one number; :func:`iqm` by default.
    reps : int, optional
        Number of bootstrap replicates, >= 1.
    confidence : float, optional
        Coverage of the interval, in (0, 1).
    rng : numpy.random.Generator
        The only source of randomness: same seed, same interval.

    Returns
    -------
    Estimate
        ``(point, low, high)``.

    Raises
    ------
    ValueError
        If ``scores_by_task`` is not 2-D, has fewer than 2 runs, or has a NaN or an inf; if
        ``reps < 1``; if ``confidence`` is not in (0, 1); if ``rng`` is not a Generator; if
        ``statistic`` does not give a finite number.
    """
    scores = _runs_by_tasks(scores_by_task, "scores_by_task", min_runs=2)
    count = _reps(reps)
    level = _confidence(confidence)
    generator = _generator(rng)
    point = _statistic_value(statistic, scores)
    parts = []
    for size in _chunks(count, scores.size):
        resamples = _resample_within_tasks(scores, size, generator)
        if statistic is iqm:  # the same trim_mean, one call for the whole chunk
            flat = resamples.reshape(size, -1)
            parts.append(np.asarray(_scipy_stats.trim_mean(flat, IQM_PROPORTION, axis=1)))
        else:
            parts.append(np.array([_statistic_value(statistic, sample) for sample in resamples]))
    low, high = _percentile_interval(np.concatenate(parts), level)
    return Estimate(point, low, high)


def _chunks(reps: int, per_rep: int, budget: int = 2_000_000) -> list[int]:
    """``reps`` split into chunks of about ``budget`` values at ``per_rep`` values each."""
    chunk = max(1, budget // max(1, per_rep))
    return [min(chunk, reps - start) for start in range(0, reps, chunk)]


def _statistic_value(statistic: Statistic, scores: NDArray[np.float64]) -> float:
    value = np.asarray(statistic(scores), dtype=np.float64)
    if value.shape != () or not math.isfinite(float(value)):
        raise ValueError(f"statistic must return one finite number, got {value!r}")
    return float(value)


def probability_of_improvement_ci(
    x: ArrayLike,
    y: ArrayLike,
    *,
    reps: int = 2000,
    confidence: float = 0.95,
    rng: np.random.Generator,
) -> Estimate:
    """:func:`probability_of_improvement` with its stratified-bootstrap interval.

    As ``rliable`` (``StratifiedIndependentBootstrap``): each replicate resamples the runs
    of ``x`` and, independently, those of ``y``, each within every task, with
    replacement; the interval is the percentile interval of the replicates (see
    :func:`stratified_bootstrap_ci`), the point estimate that of the scores themselves.

    Parameters
    ----------
    x : array_like
        ``(runs_x, tasks)`` scores of configuration X, at least 2 runs; finite.
    y : array_like
        ``(runs_y, tasks)`` scores of configuration Y, at least 2 runs, the same tasks.
    reps : int, optional
        Number of bootstrap replicates, >= 1.
    confidence : float, optional
        Coverage of the interval, in (0, 1).
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    Estimate
        ``(point, low, high)`` of P(X > Y), all in [0, 1].

    Raises
    ------
    ValueError
        As :func:`probability_of_improvement`; also if either has fewer than 2 runs, if
        ``reps < 1``, if ``confidence`` is not in (0, 1) or if ``rng`` is not a Generator.
    """
    xs = _runs_by_tasks(x, "x", min_runs=2)
    ys = _runs_by_tasks(y, "y", min_runs=2)
    _same_tasks(xs, ys)
    count = _reps(reps)
    level = _confidence(confidence)
    generator = _generator(rng)
    point = float(np.mean(_improvement_by_task(xs, ys)))
    # in chunks: the pairwise comparison holds reps x runs_x x runs_y x tasks values
    parts = []
    for size in _chunks(count, xs.shape[0] * ys.shape[0] * xs.shape[1]):
        x_samples = _resample_within_tasks(xs, size, generator)
        y_samples = _resample_within_tasks(ys, size, generator)
        parts.append(_improvement_by_task(x_samples, y_samples).mean(axis=-1))
    low, high = _percentile_interval(np.concatenate(parts), level)
    return Estimate(point, low, high)


def binomial_ci(successes: int, trials: int, confidence: float = 0.95) -> Estimate:
    """A rate (e.g. falls per episode) with its Wilson score interval.

    Wilson 1927, "Probable inference, the law of succession, and statistical inference"
    (JASA 22): with ``p = k / n`` and ``z`` the standard normal ``(1 + confidence) / 2``
    quantile, the limits are

        (p + z^2 / (2n) -+ z sqrt(p (1 - p) / n + z^2 / (4 n^2))) / (1 + z^2 / n),

    the same as ``scipy.stats.binomtest(k, n).proportion_ci(method='wilson')``.

    Why Wilson: a fall rate is often 0/n or n/n (a corrector that never falls, open loop
    that always does), where the normal (Wald) interval ``p -+ z sqrt(p (1 - p) / n)``
    collapses to a point and claims certainty, and at the few dozen episodes of a
    scenario it covers less than it says. Wilson's interval, the inverted score test,
    stays inside [0, 1], is not empty at 0/n and n/n, and covers close to the nominal
    level for small n; Clopper-Pearson's exact interval is conservative (wider) instead
    (Brown, Cai and DasGupta 2001, "Interval estimation for a binomial proportion",
    Statistical Science 16, recommend Wilson or Jeffreys for n <= 40).

    Parameters
    ----------
    successes : int
        Number of events counted (e.g. falls), ``0 <= successes <= trials``.
    trials : int
        Number of trials (episodes), >= 1.
    confidence : float, optional
        Coverage of the interval, in (0, 1).

    Returns
    -------
    Estimate
        ``(successes / trials, low, high)``; ``low`` is exactly 0 at 0 successes and
        ``high`` exactly 1 at ``trials`` successes.

    Raises
    ------
    ValueError
        If ``successes`` or ``trials`` is not an integer, ``trials < 1``, ``successes`` is
        outside ``[0, trials]``, or ``confidence`` is not in (0, 1).
    """
    k = _count(successes, "successes")
    n = _count(trials, "trials")
    if n < 1:
        raise ValueError(f"trials must be >= 1, got {trials!r}")
    if not 0 <= k <= n:
        raise ValueError(f"successes must be in [0, trials={n}], got {successes!r}")
    level = _confidence(confidence)
    z = float(_scipy_stats.norm.ppf(0.5 + level / 2.0))
    p = k / n
    z2n = z * z / n
    centre = (p + z2n / 2.0) / (1.0 + z2n)
    half = z / (1.0 + z2n) * math.sqrt(p * (1.0 - p) / n + z2n / (4.0 * n))
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return Estimate(p, low, high)


def _count(value: int, name: str) -> int:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer count, got {value!r}")
    try:
        return operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer count, got {value!r}") from None
