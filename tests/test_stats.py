"""Across-seed statistics (Agarwal et al. 2021, rliable's definitions) against hand values.

The truth here is computed independently of ``training.common.intervals``: IQMs of small arrays by
hand, Mann-Whitney U by counting pairs and by ``scipy.stats.mannwhitneyu``, Wilson's
interval by its closed formula and by ``scipy.stats.binomtest``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy import stats

from training.common.intervals import (
    Estimate,
    binomial_ci,
    iqm,
    normalise,
    probability_of_improvement,
    probability_of_improvement_ci,
    stratified_bootstrap_ci,
)

# ---------------------------------------------------------------------------------------
# iqm


def test_iqm_of_eight_values_is_the_mean_of_the_middle_four() -> None:
    # sorted: -50, 1, 2, 3, 4, 5, 6, 100 -> the middle half 2, 3, 4, 5
    values = [100.0, 1.0, 3.0, 5.0, 4.0, 6.0, -50.0, 2.0]
    assert iqm(values) == pytest.approx(3.5, abs=1e-12)


def test_iqm_pools_runs_and_tasks() -> None:
    # the same eight values as (4 runs, 2 tasks): the IQM is over all of them together
    scores = np.array([[100.0, 1.0], [3.0, 5.0], [4.0, 6.0], [-50.0, 2.0]])
    assert iqm(scores) == pytest.approx(3.5, abs=1e-12)


def test_iqm_of_ten_values_cuts_two_from_each_end() -> None:
    # floor(0.25 * 10) = 2 cut each end: the mean of 3..8 = 5.5, the outliers ignored
    values = [1e6, 2.0, 7.0, 3.0, 10.0, 5.0, 6.0, -1e6, 8.0, 4.0]
    assert iqm(values) == pytest.approx(5.5, abs=1e-9)


def test_iqm_of_three_values_is_the_mean() -> None:
    assert iqm([1.0, 2.0, 9.0]) == pytest.approx(4.0)


@pytest.mark.parametrize("shape", [(5,), (7, 3), (10, 4), (3, 1)])
def test_iqm_equals_trim_mean_quarter(shape: tuple[int, ...]) -> None:
    scores = np.random.default_rng(sum(shape)).normal(size=shape)
    truth = stats.trim_mean(scores.ravel(), 0.25)
    assert iqm(scores) == pytest.approx(truth, abs=1e-12)


# ---------------------------------------------------------------------------------------
# probability of improvement


def test_poi_all_greater_is_one_and_all_smaller_zero() -> None:
    x = np.array([[5.0, 10.0], [6.0, 11.0], [7.0, 12.0]])
    y = np.array([[1.0, 2.0], [4.9, 9.0]])
    assert probability_of_improvement(x, y) == 1.0
    assert probability_of_improvement(y, x) == 0.0


def test_poi_all_equal_is_one_half() -> None:
    x = np.full((4, 3), 2.0)
    assert probability_of_improvement(x, np.full((2, 3), 2.0)) == 0.5
    y = np.array([[1.0, 4.0], [2.0, 5.0], [3.0, 6.0]])
    assert probability_of_improvement(y, y.copy()) == pytest.approx(0.5)


def test_poi_known_u_by_hand() -> None:
    # task 0: x = 1, 2, 3 against y = 2, 2, 0; counting x > y, ties 1/2:
    #   x=1: 0 + 0 + 1 = 1;  x=2: .5 + .5 + 1 = 2;  x=3: 1 + 1 + 1 = 3  -> U = 6, P = 6/9
    # task 1: every x above every y -> P = 1;  mean over tasks = (2/3 + 1) / 2 = 5/6
    x = np.array([[1.0, 5.0], [2.0, 5.0], [3.0, 5.0]])
    y = np.array([[2.0, 1.0], [2.0, 1.0], [0.0, 1.0]])
    assert probability_of_improvement(x, y) == pytest.approx(5.0 / 6.0, abs=1e-12)
    assert probability_of_improvement(y, x) == pytest.approx(1.0 / 6.0, abs=1e-12)


def test_poi_matches_mann_whitney_u_with_unequal_runs_and_ties() -> None:
    rng = np.random.default_rng(3)
    x = rng.integers(0, 5, size=(6, 4)).astype(float)  # small integers: many ties
    y = rng.integers(0, 5, size=(4, 4)).astype(float)
    truth = np.mean([stats.mannwhitneyu(x[:, m], y[:, m]).statistic / (6 * 4) for m in range(4)])
    assert probability_of_improvement(x, y) == pytest.approx(truth, abs=1e-12)
    assert probability_of_improvement(x, y) + probability_of_improvement(y, x) == (
        pytest.approx(1.0, abs=1e-12)
    )


# ---------------------------------------------------------------------------------------
# stratified bootstrap


def _normal_scores(runs: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.normal(loc=[0.0, 1.0, 2.0], scale=1.0, size=(runs, 3))


def test_bootstrap_interval_contains_the_point_estimate() -> None:
    scores = _normal_scores(8)
    point, low, high = stratified_bootstrap_ci(scores, rng=np.random.default_rng(1))
    assert point == pytest.approx(iqm(scores), abs=1e-12)
    assert low < point < high


def test_bootstrap_interval_shrinks_with_more_runs() -> None:
    few = stratified_bootstrap_ci(_normal_scores(5), rng=np.random.default_rng(2))
    many = stratified_bootstrap_ci(_normal_scores(80), rng=np.random.default_rng(2))
    assert many.high - many.low < 0.5 * (few.high - few.low)


def test_bootstrap_is_deterministic_for_a_seeded_rng() -> None:
    scores = _normal_scores(6)
    first = stratified_bootstrap_ci(scores, reps=500, rng=np.random.default_rng(7))
    again = stratified_bootstrap_ci(scores, reps=500, rng=np.random.default_rng(7))
    other = stratified_bootstrap_ci(scores, reps=500, rng=np.random.default_rng(8))
    assert first == again
    assert first != other


def test_bootstrap_iqm_fast_path_equals_a_generic_statistic() -> None:
    # iqm is evaluated for all replicates in one trim_mean call; any other callable one by
    # one: the same draws must give the same interval
    scores = _normal_scores(7)
    fast = stratified_bootstrap_ci(scores, reps=300, rng=np.random.default_rng(3))
    slow = stratified_bootstrap_ci(scores, lambda s: iqm(s), reps=300, rng=np.random.default_rng(3))
    np.testing.assert_allclose(fast, slow, rtol=0, atol=1e-12)


def test_bootstrap_resamples_within_each_task() -> None:
    # one task is constant: a within-task resample keeps it constant, so the mean of that
    # column over every replicate is exactly its value (a pooled resample would mix tasks)
    scores = np.column_stack([np.full(6, 4.0), np.arange(6.0)])
    point, low, high = stratified_bootstrap_ci(
        scores, lambda s: float(s[:, 0].mean()), reps=200, rng=np.random.default_rng(0)
    )
    assert (point, low, high) == (4.0, 4.0, 4.0)


def test_bootstrap_interval_of_a_mean_matches_the_normal_approximation() -> None:
    # one task, the mean: the bootstrap standard error is s / sqrt(n) (biased, n - 1 -> n)
    scores = _normal_scores(200, seed=5)[:, :1]
    _, low, high = stratified_bootstrap_ci(
        scores, lambda s: float(s.mean()), reps=2000, rng=np.random.default_rng(0)
    )
    half = 1.959964 * scores.std() / math.sqrt(200)
    assert high - low == pytest.approx(2 * half, rel=0.1)
    assert (low + high) / 2 == pytest.approx(scores.mean(), abs=0.1 * half)


def _reference_stratified_percentiles(
    scores: np.ndarray, statistic: Any, reps: int, confidence: float, seed: int
) -> tuple[float, float]:
    """rliable's StratifiedBootstrap written out: each task's runs drawn on their own
    (``rng.choice`` per column), the percentile interval of the replicates."""
    rng = np.random.default_rng(seed)
    runs, tasks = scores.shape
    replicates = [
        statistic(np.column_stack([rng.choice(scores[:, m], runs) for m in range(tasks)]))
        for _ in range(reps)
    ]
    tail = 50 * (1 - confidence)
    low, high = np.percentile(replicates, [tail, 100 - tail])
    return float(low), float(high)


@pytest.mark.parametrize("statistic", [iqm, lambda s: float(np.median(s))], ids=["iqm", "median"])
def test_bootstrap_interval_agrees_with_an_independent_stratified_bootstrap(statistic: Any) -> None:
    """Same definition, other draws: the limits agree to the Monte Carlo error (about 2 %
    of the width at 6000 replicates each); a pooled or a shared-row resample does not."""
    scores = np.array([[0.1, 2.0, 5.0], [0.4, 2.5, 3.0], [0.2, 4.0, 5.5], [0.9, 2.2, 4.0],
                       [0.3, 3.1, 6.0]])  # fmt: skip
    _, low, high = stratified_bootstrap_ci(
        scores, statistic, reps=6000, rng=np.random.default_rng(1)
    )
    ref_low, ref_high = _reference_stratified_percentiles(scores, statistic, 6000, 0.95, seed=2)
    width = ref_high - ref_low
    assert low == pytest.approx(ref_low, abs=0.08 * width)
    assert high == pytest.approx(ref_high, abs=0.08 * width)


def test_bootstrap_draws_each_tasks_runs_independently_of_the_others() -> None:
    """Two tasks with the same column: drawn independently, the difference of their means
    varies with variance 2 s^2 / n (s^2 the biased variance); drawn with the same rows for
    every task it would be 0 in every replicate."""
    column = np.arange(8.0)
    scores = np.column_stack([column, column])
    _, low, high = stratified_bootstrap_ci(
        scores, lambda s: float(s[:, 0].mean() - s[:, 1].mean()), reps=4000,
        rng=np.random.default_rng(0),
    )  # fmt: skip
    half = 1.959964 * math.sqrt(2 * column.var() / 8)
    assert high - low == pytest.approx(2 * half, rel=0.1)
    assert (low + high) / 2 == pytest.approx(0.0, abs=0.1 * half)


def test_bootstrap_of_one_task_agrees_with_scipys_percentile_bootstrap() -> None:
    sample = np.array([2.1, 3.4, 1.9, 5.0, 4.2, 2.8, 3.9, 3.3, 2.5, 4.7])
    _, low, high = stratified_bootstrap_ci(
        sample[:, np.newaxis], lambda s: float(s.mean()), reps=8000, rng=np.random.default_rng(0)
    )
    truth = stats.bootstrap(
        (sample,), np.mean, n_resamples=8000, method="percentile", rng=np.random.default_rng(1)
    ).confidence_interval
    width = truth.high - truth.low
    assert low == pytest.approx(truth.low, abs=0.06 * width)
    assert high == pytest.approx(truth.high, abs=0.06 * width)


def test_bootstrap_confidence_sets_the_percentiles() -> None:
    """A 50 % interval is the replicates' quartiles: inside the 95 % one, and narrower."""
    scores = _normal_scores(6)
    wide = stratified_bootstrap_ci(scores, reps=3000, rng=np.random.default_rng(3))
    narrow = stratified_bootstrap_ci(
        scores, reps=3000, confidence=0.5, rng=np.random.default_rng(3)
    )
    assert wide.low < narrow.low < narrow.point < narrow.high < wide.high
    assert narrow.high - narrow.low < 0.5 * (wide.high - wide.low)


def test_poi_ci_draws_x_and_y_independently() -> None:
    """x and y the same scores: drawn independently P(X > Y) spreads about 1/2; drawn with
    the same rows (or y's rows from x's) it would be exactly 1/2 in every replicate."""
    same = np.column_stack([np.arange(6.0), np.arange(6.0) * 2])
    point, low, high = probability_of_improvement_ci(same, same, rng=np.random.default_rng(0))
    assert point == 0.5
    assert low < 0.4 and high > 0.6
    assert (low + high) / 2 == pytest.approx(0.5, abs=0.03)


def test_bootstrap_limits_are_the_percentiles_of_the_replicates_drawn_as_documented() -> None:
    """The same draws as the docstring says (``rng.integers(0, runs, (reps, runs, tasks))``,
    each column its own rows) give the same replicates; the limits are their 2.5th and
    97.5th percentiles exactly (linear interpolation)."""
    scores = _normal_scores(5)
    rows = np.random.default_rng(4).integers(0, 5, size=(300, 5, 3))
    replicates = [iqm(scores[r, np.arange(3)]) for r in rows]
    expected = np.percentile(replicates, [2.5, 97.5])
    _, low, high = stratified_bootstrap_ci(scores, reps=300, rng=np.random.default_rng(4))
    np.testing.assert_allclose((low, high), expected, rtol=0, atol=1e-12)


def test_one_replicate_is_an_interval_of_one_point() -> None:
    scores = _normal_scores(4)
    _, low, high = stratified_bootstrap_ci(scores, reps=1, rng=np.random.default_rng(0))
    assert low == high


def test_the_replicates_come_in_chunks_that_add_up_to_reps() -> None:
    """Large score arrays are resampled in chunks of about 2M values (memory): the chunks
    cover the replicates exactly, none twice, none lost."""
    from training.common.intervals import _chunks

    for reps, per_rep in ((2000, 12), (2000, 5000), (7, 10**6), (1, 3 * 10**6), (2001, 1999)):
        sizes = _chunks(reps, per_rep)
        assert sum(sizes) == reps and min(sizes) >= 1
        assert max(sizes) * per_rep <= max(2_000_000, per_rep)


def test_poi_ci_is_deterministic_and_brackets_the_point() -> None:
    x = _normal_scores(6, seed=1) + 0.5
    y = _normal_scores(5, seed=2)
    first = probability_of_improvement_ci(x, y, reps=800, rng=np.random.default_rng(4))
    again = probability_of_improvement_ci(x, y, reps=800, rng=np.random.default_rng(4))
    assert first == again
    assert isinstance(first, Estimate)
    assert first.point == pytest.approx(probability_of_improvement(x, y), abs=1e-12)
    assert 0.0 <= first.low < first.point < first.high <= 1.0


def test_poi_ci_of_separated_scores_is_one() -> None:
    x = _normal_scores(4) + 100.0
    y = _normal_scores(3)
    assert probability_of_improvement_ci(x, y, rng=np.random.default_rng(0)) == (1.0, 1.0, 1.0)


# ---------------------------------------------------------------------------------------
# Wilson interval


def _wilson_by_formula(k: int, n: int, confidence: float) -> tuple[float, float]:
    z = stats.norm.ppf(1 - (1 - confidence) / 2)
    p = k / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z / (1 + z**2 / n) * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2))
    return centre - half, centre + half


@pytest.mark.parametrize(
    ("k", "n", "published"),
    [(0, 10, (0.0, 0.2775)), (5, 10, (0.2366, 0.7634)), (10, 10, (0.7225, 1.0))],
)
def test_wilson_against_published_values(k: int, n: int, published: tuple[float, float]) -> None:
    rate, low, high = binomial_ci(k, n)
    assert rate == k / n
    np.testing.assert_allclose((low, high), published, atol=5e-5)
    np.testing.assert_allclose((low, high), _wilson_by_formula(k, n, 0.95), atol=1e-12)


@pytest.mark.parametrize(("k", "n"), [(0, 10), (5, 10), (10, 10), (23, 48), (1, 3), (47, 48)])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_wilson_matches_scipy_binomtest(k: int, n: int, confidence: float) -> None:
    truth = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    _, low, high = binomial_ci(k, n, confidence)
    np.testing.assert_allclose((low, high), (truth.low, truth.high), atol=1e-12)


def test_one_trial_and_two_runs_are_enough() -> None:
    """The smallest inputs each function is defined for: one episode (Wilson's interval of
    1/1, hand-worked: (1 / (1 + z^2), 1)), two runs of y."""
    z2 = stats.norm.ppf(0.975) ** 2
    rate, low, high = binomial_ci(1, 1)
    assert (rate, high) == (1.0, 1.0)
    assert low == pytest.approx(1 / (1 + z2), abs=1e-12)
    point, _, _ = probability_of_improvement_ci(GOOD, GOOD[:2] + 100.0, rng=RNG)
    assert point == 0.0


def test_wilson_is_exact_at_the_ends() -> None:
    assert binomial_ci(0, 48).low == 0.0
    assert binomial_ci(48, 48).high == 1.0
    assert binomial_ci(0, 48).high > 0.0  # not the Wald interval's zero width


# ---------------------------------------------------------------------------------------
# normalise


def test_normalise_maps_low_to_zero_and_high_to_one_per_task() -> None:
    low = np.array([10.0, -2.0, 5.0])
    high = np.array([20.0, 2.0, 1.0])  # the last: lower is better
    scores = np.array([[10.0, -2.0, 5.0], [20.0, 2.0, 1.0], [15.0, 0.0, 3.0]])
    expected = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 0.5, 0.5]])
    np.testing.assert_allclose(normalise(scores, low, high), expected, atol=1e-12)
    np.testing.assert_allclose(normalise(scores[2], low, high), expected[2], atol=1e-12)


def test_normalise_accepts_scalar_bounds() -> None:
    np.testing.assert_allclose(normalise([[0.0, 5.0, 10.0]], 0.0, 10.0), [[0.0, 0.5, 1.0]])


def test_normalise_rejects_a_zero_range_naming_the_task() -> None:
    with pytest.raises(
        ValueError,
        match=r"high equals low for task\(s\) \[1\] \(low \[1\.0\]\): a zero range cannot "
        "normalise; choose a reference that differs from the baseline",
    ):
        normalise(np.ones((2, 3)), [0.0, 1.0, 0.0], [1.0, 1.0, 2.0])


# ---------------------------------------------------------------------------------------
# named errors

RNG = np.random.default_rng(0)
GOOD = np.arange(12.0).reshape(4, 3)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: iqm([]), "scores must not be empty"),
        (lambda: iqm([1.0, np.nan]), "scores contains NaN"),
        (lambda: iqm(np.ones((2, 2, 2))), "scores must be 1-D or 2-D"),
        (lambda: stratified_bootstrap_ci(np.ones(4), rng=RNG), "scores_by_task must be 2-D"),
        (lambda: stratified_bootstrap_ci(np.ones((1, 3)), rng=RNG), "scores_by_task needs"),
        (lambda: stratified_bootstrap_ci(np.ones((0, 3)), rng=RNG), "scores_by_task must not"),
        (lambda: stratified_bootstrap_ci(GOOD, reps=0, rng=RNG), "reps must be"),
        (lambda: stratified_bootstrap_ci(GOOD, reps=2.5, rng=RNG), "reps must be"),  # type: ignore[arg-type]
        (lambda: stratified_bootstrap_ci(GOOD, confidence=1.0, rng=RNG), "confidence"),
        (lambda: stratified_bootstrap_ci(GOOD, confidence=0.0, rng=RNG), "confidence"),
        (lambda: stratified_bootstrap_ci(GOOD, confidence=np.nan, rng=RNG), "confidence"),
        (
            lambda: stratified_bootstrap_ci(GOOD, rng=np.random.RandomState(0)),  # type: ignore[arg-type]
            "rng must be a numpy.random.Generator, got RandomState",
        ),
        (lambda: stratified_bootstrap_ci(GOOD, lambda s: math.nan, rng=RNG), "statistic must"),
        (lambda: probability_of_improvement(GOOD, GOOD[:, :2]), "same number of tasks"),
        (lambda: probability_of_improvement(GOOD.ravel(), GOOD), "x must be 2-D"),
        (lambda: probability_of_improvement(GOOD, GOOD + np.inf), "y contains NaN or inf"),
        (lambda: probability_of_improvement_ci(GOOD[:1], GOOD, rng=RNG), "x needs at least 2"),
        (lambda: probability_of_improvement_ci(GOOD, GOOD[:1], rng=RNG), "y needs at least 2"),
        (lambda: probability_of_improvement_ci(GOOD, GOOD, reps=-1, rng=RNG), "reps must be"),
        (lambda: probability_of_improvement_ci(GOOD, GOOD, confidence=2, rng=RNG), "confid"),
        (lambda: binomial_ci(11, 10), "successes must be in"),
        (lambda: binomial_ci(-1, 10), "successes must be in"),
        (lambda: binomial_ci(1, 0), "trials must be >= 1"),
        (lambda: binomial_ci(1.5, 10), "successes must be an integer"),  # type: ignore[arg-type]
        (lambda: binomial_ci(True, 10), "successes must be an integer count, got True"),
        (lambda: binomial_ci(3, 4.0), "trials must be an integer count, got 4.0"),  # type: ignore[arg-type]
        (lambda: binomial_ci(1, 10, confidence=1.5), "confidence must be in"),
        (lambda: normalise(GOOD, [0.0, 1.0], 5.0), "low must have shape"),
        (lambda: normalise(GOOD, 0.0, np.nan), "high contains NaN"),
        (lambda: normalise([], 0.0, 1.0), "scores must not be empty"),
    ],
)
def test_bad_input_raises_a_named_value_error(call: Any, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call()
