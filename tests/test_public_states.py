"""The public tick states of the estimators and correctors (``state``, ``restore``).

Each stateful class of ``estimation/`` and ``correction/`` that runs in the 100 Hz loop exposes
its whole tick state as a small dataclass of arrays, live (written in place by every tick;
the compiled copies of the ticks in ``envs/kernels/`` advance the same arrays). Round trips:
a snapshot (``state.copy()``) restored replays the same ticks to the bit; the state stays the
object's own through ``copy.deepcopy``; a malformed snapshot is refused.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from correction.attitude import AttitudeStabiliser, AttitudeStabiliserConfig
from correction.lmn import CorrectorConfig, FootStiffnessConfig, LmnCorrector
from correction.time_law import CorrectionIntegrator, TimeLawConfig
from estimation.attitude import AttitudeConfig, AttitudeEstimator
from estimation.filters import LowPassBiquad
from estimation.fts import FootSensorProcessor, FtsCalibration
from estimation.ins import ImuCalibration

DT = 0.01


def _bits(value: Any) -> bytes:
    return np.asarray(value).tobytes()


def _arrays(state: Any) -> list[bytes]:
    """Every array of a state dataclass (nested ones included), as bytes."""
    out: list[bytes] = []
    for value in vars(state).values():
        out += _arrays(value) if hasattr(value, "__dataclass_fields__") else [_bits(value)]
    return out


def _round_trip(obj: Any, tick: Callable[[Any, int], Any], ticks: int = 60) -> None:
    """Tick, snapshot, tick on, restore, tick on again: the same outputs and states."""
    for k in range(ticks):
        tick(obj, k)
    saved = obj.state.copy()
    first = [_bits(tick(obj, k)) for k in range(ticks, 2 * ticks)]
    after_first = _arrays(obj.state)
    assert _arrays(saved) != after_first  # the ticks did change the state
    obj.restore(saved)
    assert _arrays(obj.state) == _arrays(saved)
    assert [_bits(tick(obj, k)) for k in range(ticks, 2 * ticks)] == first
    assert _arrays(obj.state) == after_first
    # a deep copy's state is its own, and still live
    twin = copy.deepcopy(obj)
    assert _bits(tick(twin, 0)) == _bits(tick(obj, 0))
    assert _arrays(twin.state) == _arrays(obj.state)


def _signal(k: int, channels: int, scale: float = 1.0) -> np.ndarray:
    return scale * np.sin(0.37 * k + np.arange(channels))


def test_filter_state_round_trip() -> None:
    filt = LowPassBiquad(4, 12.0, 100.0)
    assert filt.sections.shape == (1, 5) and filt.state.z1.shape == (1, 4)
    _round_trip(filt, lambda f, k: f.update(_signal(k, 4)))
    with pytest.raises(ValueError, match="z1"):
        filt.restore(type(filt.state)(np.zeros((1, 3)), np.zeros((1, 4))))


@pytest.mark.parametrize("online_bias_gain", [0.0, 0.3])
def test_attitude_state_round_trip(online_bias_gain: float) -> None:
    cal = ImuCalibration()
    est = AttitudeEstimator(cal, AttitudeConfig(online_bias_gain=online_bias_gain))
    rng = np.random.default_rng(0)
    est.calibrate_bias(np.rint(np.asarray(cal.gyro_zero_codes) + rng.normal(size=(100, 3))))
    zero_g, zero_a = np.asarray(cal.gyro_zero_codes), np.asarray(cal.accel_zero_codes)
    est.reset_level(np.asarray([0.3, -0.2, 9.8]))

    def tick(e: AttitudeEstimator, k: int) -> Any:
        out = e.update(
            np.rint(zero_g + _signal(k, 3, 40.0)), np.rint(zero_a + _signal(k, 3, 30.0)), DT
        )
        return np.concatenate([out.rotation.ravel(), out.omega, out.specific_force, out.bias])

    _round_trip(est, tick)
    assert est.state.accel_filter is est.accel_filter.state
    assert (online_bias_gain > 0.0) == bool(np.any(est.state.online_bias != 0.0))
    bad = est.state.copy()
    bad.rotation = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(ValueError, match="proper orthonormal"):
        est.restore(bad)


@pytest.mark.parametrize("stuck_ticks", [0, 2])
def test_foot_sensor_state_round_trip(stuck_ticks: int) -> None:
    processor = FootSensorProcessor(FtsCalibration(stuck_ticks=stuck_ticks))

    def tick(p: FootSensorProcessor, k: int) -> Any:
        codes = np.rint(2048.0 + _signal(k // 3 if k % 2 else k, 8, 300.0))  # some repeats
        out = p.update(codes)
        return np.concatenate([out.wrench, out.beam_forces, out.saturated, out.stuck])

    _round_trip(processor, tick)
    assert processor.state.filter is processor.filter.state
    assert np.all(np.isnan(processor.state.last_codes)) == (stuck_ticks == 0)
    bad = processor.state.copy()
    bad.unchanged_ticks = np.zeros(7, dtype=np.int64)
    with pytest.raises(ValueError, match="shape"):
        processor.restore(bad)


def _feet(k: int) -> dict[str, Any]:
    turn = Rotation.from_rotvec([0.02 * np.sin(0.1 * k), 0.03, 0.1]).as_matrix()
    return {
        "p_old": [0.0, 0.1, 0.0],
        "p_new": [0.25, -0.1, 0.01],
        "w_old_world": [5.0, -3.0, 200.0, 2.0 * np.sin(0.2 * k), -1.0, 0.5],
        "w_new_world": [-4.0, 2.0, 180.0, -1.0, 3.0 * np.cos(0.3 * k), -0.2],
        "R_old": turn,
        "R_new": turn.T,
        "f_old_pred": 220.0,
        "f_new_pred": 170.0,
        "dt": DT,
    }


def test_lmn_state_round_trip() -> None:
    corrector = LmnCorrector(CorrectorConfig(), FootStiffnessConfig().stiffness())

    def tick(c: LmnCorrector, k: int) -> Any:
        out = c.update("left" if k % 40 < 25 else None, **_feet(k))
        return np.concatenate([out.dS_left, out.dS_right])

    _round_trip(corrector, tick)
    assert np.array_equal(corrector.state.left, tick(corrector, 0)[:6])
    bad = corrector.state.copy()
    bad.right = np.full(6, np.inf)
    with pytest.raises(ValueError, match="right"):
        corrector.restore(bad)


def test_integrator_storage_must_own_its_data() -> None:
    with pytest.raises(ValueError, match="owning its data"):
        CorrectionIntegrator(TimeLawConfig(), out=np.zeros((2, 6))[0])


@pytest.mark.parametrize("with_rate", [True, False])
def test_stabiliser_state_round_trip(with_rate: bool) -> None:
    stabiliser = AttitudeStabiliser(AttitudeStabiliserConfig(), FootStiffnessConfig().stiffness())
    assert np.all(np.isnan(stabiliser.state.previous_error))

    def tick(s: AttitudeStabiliser, k: int) -> Any:
        r_n = Rotation.from_rotvec([0.05 * np.sin(0.2 * k), 0.04 * np.cos(0.1 * k), 0.0])
        left, right = s.update(
            r_n.as_matrix(), np.eye(3), [0.1, -0.2, 0.05] if with_rate else None, 0.6, 0.4, DT
        )
        return np.concatenate([left, right, s.last_moment])

    _round_trip(stabiliser, tick)
    stabiliser.reset()
    assert np.all(np.isnan(stabiliser.state.previous_error))
    bad = stabiliser.state.copy()
    bad.previous = np.zeros((3, 6))
    with pytest.raises(ValueError, match="previous"):
        stabiliser.restore(bad)
