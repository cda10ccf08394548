"""SPEC (F1): the second-order Butterworth low-pass, against scipy as independent truth."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from estimation.filters import LowPassBiquad

FS = 100.0


def run(filt: LowPassBiquad, samples: np.ndarray) -> np.ndarray:
    return np.array([filt.update(x) for x in samples])


def test_matches_scipy_sosfilt_on_random_input() -> None:
    rng = np.random.default_rng(0)
    x = rng.normal(size=(300, 4))
    truth_sos = signal.butter(2, 12.0, fs=FS, output="sos")
    truth = signal.sosfilt(truth_sos, x, axis=0)
    filt = LowPassBiquad(4, 12.0, FS)
    np.testing.assert_allclose(run(filt, x), truth, rtol=0, atol=1e-12)


def test_step_response_settles_to_step() -> None:
    filt = LowPassBiquad(2, 20.0, FS)
    step = np.tile([3.0, -7.5], (200, 1))
    out = run(filt, step)
    assert out[0, 0] < 3.0  # the filter starts at rest, so there is a transient
    np.testing.assert_allclose(out[-1], [3.0, -7.5], atol=1e-9)


def test_dc_gain_is_one() -> None:
    sos = LowPassBiquad(1, 5.0, FS).sos
    _, response = signal.sosfreqz(sos, worN=[0.0], fs=FS)
    assert abs(response[0]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("cutoff", [2.0, 5.0, 20.0, 40.0])
def test_minus_3db_at_cutoff(cutoff: float) -> None:
    filt = LowPassBiquad(1, cutoff, FS)
    _, response = signal.sosfreqz(filt.sos, worN=[cutoff], fs=FS)
    assert abs(response[0]) == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-9)
    # And the hand-written step really has that gain: a sinusoid at the cut-off, measured
    # by least squares on the settled part, comes out 1/sqrt(2) in amplitude.
    n = 4000
    t = np.arange(n) / FS
    phase = 2 * np.pi * cutoff * t + 0.3
    out = run(filt, np.sin(phase)[:, None])[:, 0]
    basis = np.column_stack([np.sin(phase), np.cos(phase)])[n // 2 :]
    coeffs, *_ = np.linalg.lstsq(basis, out[n // 2 :], rcond=None)
    assert np.hypot(*coeffs) == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-3)


def test_reset_steady_gives_no_transient() -> None:
    level = np.array([2048.0, -1.5, 0.0, 12.25])
    filt = LowPassBiquad(4, 20.0, FS)
    filt.reset(level)
    out = run(filt, np.tile(level, (50, 1)))
    np.testing.assert_allclose(out, np.tile(level, (50, 1)), rtol=0, atol=1e-9)


def test_reset_scalar_broadcasts() -> None:
    filt = LowPassBiquad(3, 10.0, FS)
    filt.reset(5.0)
    np.testing.assert_allclose(filt.update([5.0, 5.0, 5.0]), [5.0, 5.0, 5.0], atol=1e-12)


def test_channels_are_independent() -> None:
    rng = np.random.default_rng(1)
    x = rng.normal(size=(100, 3))
    together = run(LowPassBiquad(3, 8.0, FS), x)
    alone = run(LowPassBiquad(1, 8.0, FS), x[:, 1:2])
    np.testing.assert_allclose(together[:, 1:2], alone, atol=1e-14)


@pytest.mark.parametrize("cutoff", [50.0, 60.0, 0.0, -1.0, float("nan")])
def test_bad_cutoff_rejected(cutoff: float) -> None:
    with pytest.raises(ValueError, match="cutoff_hz"):
        LowPassBiquad(2, cutoff, FS)


def test_bad_sample_rate_and_channels_rejected() -> None:
    with pytest.raises(ValueError, match="sample_hz"):
        LowPassBiquad(2, 5.0, 0.0)
    with pytest.raises(ValueError, match="n_channels"):
        LowPassBiquad(0, 5.0, FS)


def test_bad_samples_rejected() -> None:
    filt = LowPassBiquad(3, 5.0, FS)
    with pytest.raises(ValueError, match="x must have shape"):
        filt.update([1.0, 2.0])
    with pytest.raises(ValueError, match="x contains NaN"):
        filt.update([1.0, np.nan, 2.0])
    with pytest.raises(ValueError, match="steady"):
        filt.reset([1.0, 2.0])


def test_shared_design_is_scipys_and_cannot_be_changed_through_a_filter() -> None:
    """Filters of one (cut-off, rate) share one design (a reset builds a dozen): each holds
    scipy's sections as its own copy, so changing one filter's cannot reach another's."""
    truth = signal.butter(2, 12.0, fs=FS, output="sos")
    first = LowPassBiquad(3, 12.0, FS)
    first.sos[0, 0] = 123.0
    second = LowPassBiquad(3, 12.0, FS)
    np.testing.assert_array_equal(second.sos, truth)
    second.reset(np.ones(3))
    np.testing.assert_allclose(run(second, np.ones((5, 3))), 1.0, atol=1e-12)
