"""Sensor faults (``envs/disturbances/sensor_fault.py``, issue 24): the codes as each fault
writes them, the window it acts in, what the paper's processing makes of them (F5 flags a
saturated channel, the stuck detector a held one), and named config errors."""

from __future__ import annotations

import numpy as np
import pytest

from envs.distribution import DisturbanceDistribution, scale_scenario
from envs.disturbances.sensor_fault import SensorFault, SensorFaultConfig
from envs.episode import RunConfig, build_controller
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, load_suite
from envs.sensing import CodeScales, RawCodes
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError

SCALES = CodeScales(
    fts_top=4095.0,
    imu_top=4095.0,
    gyro_zero=(2048.0, 2047.0, 2049.0),
    accel_gain=(0.01, 0.02, 0.04),
)


def _codes(level: float = 1000.0) -> RawCodes:
    return RawCodes(
        gyro=np.array([2100.0, 2000.0, 2048.0]),
        accel=np.array([2048.0, 2050.0, 3000.0]),
        fts=np.full((2, 8), level),
    )


def _fault(**fields) -> SensorFault:
    fault = SensorFault(SensorFaultConfig(onset_s=1.0, duration_s=0.5, **fields))
    fault.reset(None, None, np.random.default_rng(0))  # type: ignore[arg-type]
    return fault


def test_each_fault_writes_its_codes_inside_its_window_only() -> None:
    stuck = _fault(sensor="fts", kind="stuck", foot="right", channel=3)
    assert stuck.corrupt_codes(_codes(900.0), 0.99, SCALES).fts[1, 3] == 900.0  # before: as is
    assert stuck.corrupt_codes(_codes(1000.0), 1.0, SCALES).fts[1, 3] == 1000.0  # held here
    held = stuck.corrupt_codes(_codes(1234.0), 1.3, SCALES)
    assert held.fts[1, 3] == 1000.0 and held.fts[1, 2] == 1234.0 and held.fts[0, 3] == 1234.0
    assert stuck.corrupt_codes(_codes(1234.0), 1.5, SCALES).fts[1, 3] == 1234.0  # ended
    rail = _fault(sensor="fts", kind="saturated", foot="left", channel=0)
    assert rail.corrupt_codes(_codes(), 1.2, SCALES).fts[0, 0] == 4095.0
    drift = _fault(sensor="fts", kind="zero_drift", foot="left", channel=7, magnitude=300.0)
    assert drift.corrupt_codes(_codes(1000.0), 1.25, SCALES).fts[0, 7] == 1075.0
    assert (
        _fault(sensor="fts", kind="zero_drift", foot="left", channel=7, magnitude=-1e6)
        .corrupt_codes(_codes(), 1.4, SCALES)
        .fts[0, 7]
        == 0.0
    )
    gyro = _fault(sensor="gyro", kind="saturated", channel=2).corrupt_codes(_codes(), 1.1, SCALES)
    np.testing.assert_array_equal(gyro.gyro, [2100.0, 2000.0, 4095.0])
    dead = _fault(sensor="gyro", kind="dead", channel=0).corrupt_codes(_codes(), 1.1, SCALES)
    assert dead.gyro[0] == 2048.0
    bias = _fault(sensor="accel", kind="bias_step", channel=1, magnitude=0.5)
    assert bias.corrupt_codes(_codes(), 1.1, SCALES).accel[1] == 2050.0 + 25.0  # 0.5 / 0.02


def test_drawn_foot_channel_and_onset_follow_the_seed() -> None:
    config = SensorFaultConfig(sensor="fts", kind="stuck", duration_s=1.0, onset_window_s=(3, 5))
    draws = []
    for seed in (4, 4, 5):
        fault = SensorFault(config)
        fault.reset(None, None, np.random.default_rng(seed))  # type: ignore[arg-type]
        draws.append((fault.onset, fault.foot, fault.channel))
    assert draws[0] == draws[1] != draws[2]
    assert 3.0 <= draws[0][0] <= 5.0


@pytest.mark.parametrize(
    ("fields", "named"),
    [
        ({"sensor": "fts", "kind": "stuck", "duration_s": -1.0}, "duration_s"),
        ({"sensor": "fts", "kind": "stuck", "duration_s": 1.0, "channel": 8}, "channel"),
        ({"sensor": "gyro", "kind": "stuck", "duration_s": 1.0}, "kind"),
        ({"sensor": "thermometer", "kind": "stuck", "duration_s": 1.0}, "sensor"),
        ({"sensor": "gyro", "kind": "dead", "duration_s": 1.0, "foot": "left"}, "foot"),
        ({"sensor": "accel", "kind": "bias_step", "duration_s": 1.0}, "magnitude"),
    ],
)
def test_a_bad_fault_is_a_named_config_error(fields, named: str) -> None:
    with pytest.raises(ValueError, match=named):
        Scenario(name="bad", families=[{"family": "sensor_fault", **fields}])


def test_the_processing_flags_a_saturated_channel_and_the_paper_suspends_d1_d9() -> None:
    """F5 on the simulated robot: from the fault's onset the faulty foot's estimate is
    flagged (not healthy) and stays healthy before; the other foot is untouched."""
    run = RunConfig.load()
    scenario = Scenario(
        name="rail",
        families=[
            {
                "family": "sensor_fault",
                "sensor": "fts",
                "kind": "saturated",
                "foot": "right",
                "channel": 1,
                "onset_s": 1.5,
                "duration_s": 0.5,
            }
        ],
    )
    controller, _, _ = build_controller(run, "paper", 0, scenario)
    health = []
    for _ in range(220):
        _, estimates, _ = controller.observe()
        health.append(
            (controller.plan_stage().t, estimates.feet[0].healthy, estimates.feet[1].healthy)
        )
        controller.tick()
    before = [h for t, _, h in health if t < 1.5 - 1e-9]
    during = [h for t, _, h in health if 1.5 + 0.05 <= t < 2.0 - 1e-9]
    assert all(before) and during and not any(during)
    assert all(left for _, left, _ in health)
    assert controller.disturbance.corrupts_codes


def test_without_a_fault_the_codes_are_not_touched() -> None:
    run = RunConfig.load()
    controller, _, _ = build_controller(run, "paper", 0, None)
    assert not controller.disturbance.corrupts_codes


FAULTS_DISTRIBUTION = CONFIG_DIR / "disturbances" / "training_faults.yaml"


def test_the_fault_distribution_is_the_training_one_and_each_fault_scaled() -> None:
    """``training_faults.yaml`` includes ``training.yaml`` (its entries first, unchanged) and
    adds each fault of ``faults.yaml``; a drawn factor scales the fault's duration and its
    drift or bias, and a factor of 0 is no fault at all."""
    training = DisturbanceDistribution.load(CONFIG_DIR / "disturbances" / "training.yaml")
    faults = DisturbanceDistribution.load(FAULTS_DISTRIBUTION)
    assert faults.entries[: len(training.entries)] == training.entries
    suite = {s.name: s for s in load_suite(CONFIG_DIR / "scenarios" / "faults.yaml").scenarios}
    added = faults.entries[len(training.entries) :]
    assert {entry.scenario.name for entry in added} == {n for n in suite if n.startswith("fault")}
    for entry in added:
        written = suite[entry.scenario.name].families[0]
        assert entry.scenario.families[0] == written
        scaled = scale_scenario(entry.scenario, 0.5).families[0]
        assert scaled.duration_s == pytest.approx(0.5 * written.duration_s)
        assert scaled.magnitude == pytest.approx(0.5 * written.magnitude)
        assert (scaled.sensor, scaled.kind) == (written.sensor, written.kind)
        assert scale_scenario(entry.scenario, 0.0).families == []
    rng = np.random.default_rng(3)
    drawn = [faults.draw(rng)[0] for _ in range(400)]
    with_fault = [s for s in drawn if any(f.family == "sensor_fault" for f in s.families)]
    # faults are 2 of 10.5 in weight: 76 of 400 expected; 4 sigma either side
    assert 45 < len(with_fault) < 110
    assert all(s.name.startswith("fault_") for s in with_fault)


def test_a_distribution_include_cycle_or_an_empty_one_is_a_named_error(tmp_path) -> None:
    (tmp_path / "a.yaml").write_text("include: [b.yaml]\n")
    (tmp_path / "b.yaml").write_text("include: [a.yaml]\n")
    with pytest.raises(ConfigError, match="include cycle"):
        DisturbanceDistribution.load(tmp_path / "a.yaml")
    (tmp_path / "empty.yaml").write_text("name: nothing\n")
    with pytest.raises(ConfigError, match="entries"):
        DisturbanceDistribution.load(tmp_path / "empty.yaml")
    (tmp_path / "missing.yaml").write_text("include: [nowhere.yaml]\n")
    with pytest.raises(ConfigError, match=r"nowhere\.yaml"):
        DisturbanceDistribution.load(tmp_path / "missing.yaml")


def test_the_actor_sees_a_fault_only_through_the_codes_it_corrupts(short_configs) -> None:
    """Until the onset the faulted episode's observations equal the fault-free episode's of
    the same seed bit for bit (nothing of the fault's truth is observed); from the onset the
    corrupted gyro codes reach them through the paper's processing. The truth is told in
    ``info`` (the description) and nowhere else."""
    onset_s = 1.2
    fault = Scenario.from_mapping(
        {
            "name": "gyro_rail",
            "families": [
                {
                    "family": "sensor_fault",
                    "sensor": "gyro",
                    "kind": "saturated",
                    "channel": 0,
                    "onset_s": onset_s,
                    "duration_s": 0.2,
                }
            ],
        }
    )
    runs = []
    for scenario in (Scenario.from_mapping({"name": "flat"}), fault):
        env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid")
        observation, info = env.reset(options={"scenario": scenario, "seed": 4})
        observations, times = [observation], [env.controller.plan_stage().t]
        zero = np.zeros(env.action_space.shape, np.float32)
        for _ in range(int(onset_s / 0.01) + 30):
            observation, *_ = env.step(zero)
            observations.append(observation)
            times.append(env.controller.plan_stage().t)
        runs.append((np.array(observations), np.array(times), info))
    (clean, times, clean_info), (faulted, _, fault_info) = runs
    assert "gyro saturated on axis 0" in fault_info["description"]
    assert "gyro" not in clean_info["description"]
    differs = np.flatnonzero(np.any(clean != faulted, axis=1))
    assert differs.size > 0, "the fault never reached the observation"
    first = int(differs[0])
    assert times[first] >= onset_s - 1e-9  # nothing before the onset
    assert times[first] <= onset_s + 1e-9  # the observation read at the onset
