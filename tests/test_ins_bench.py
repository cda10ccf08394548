"""The INS bench (training/ins_bench): stand truth, frame conventions, the chain, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from ahrs.filters import Mahony

from envs.sensors import SensorErrors
from estimation.attitude import AttitudeConfig
from estimation.config import ConfigError
from estimation.ins import STANDARD_GRAVITY
from estimation.rotations import exp_so3, log_so3, tilt_between
from estimation.stand import stand_orientation
from training import cli
from training.tools.ins_stand.config import BenchConfig, ProfileConfig, load_config
from training.tools.ins_stand.stand import (
    envelope,
    joint_trajectory,
    stand_body_rates,
    stand_motion,
    stand_orientations,
)
from training.tools.ins_stand.sweep import sweep_goal, worst_case
from training.tools.ins_stand.trials import run_profile
from training.tools.ins_stand.tune import choose, grids
from training.tools.ins_stand.variants import (
    VARIANT_KEYS,
    VARIANTS,
    attitude_config,
    matrices_from_quaternions,
    quaternion_from_matrix,
)

ROOT = Path(__file__).resolve().parents[1]


def _config(seconds: float = 6.0) -> BenchConfig:
    return load_config().model_copy(update={"motion_seconds": seconds})


def _vee_of_skew_part(m: np.ndarray) -> np.ndarray:
    return 0.5 * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])


# ----------------------------------------------------------------------------- stand truth


def test_vectorised_stand_orientation_is_the_printed_matrix() -> None:
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, 3))
    batch = stand_orientations(q)
    for qi, r in zip(q, batch, strict=True):
        np.testing.assert_allclose(r, stand_orientation(qi), atol=1e-15)


def test_analytic_body_rate_matches_finite_difference_of_r_dat() -> None:
    # a known trajectory written out by hand, away from gimbal lock (q2 near 90 deg)
    def q_of(t: float) -> np.ndarray:
        return np.array(
            [
                0.3 * t + 0.2 * np.sin(2 * t),
                np.pi / 2 + 0.3 * np.sin(1.3 * t),
                -np.pi / 2 + 0.25 * np.cos(2.1 * t),
            ]
        )

    def dq_of(t: float) -> np.ndarray:
        return np.array(
            [0.3 + 0.4 * np.cos(2 * t), 0.39 * np.cos(1.3 * t), -0.525 * np.sin(2.1 * t)]
        )

    h = 1e-5
    for t in np.linspace(0.0, 5.0, 23):
        r = stand_orientation(q_of(t))
        analytic = stand_body_rates(q_of(t)[None], dq_of(t)[None], r[None])[0]
        # central difference of R_dat (printed matrix): omega_body = vee(R^T dR/dt)
        d_r = (stand_orientation(q_of(t + h)) - stand_orientation(q_of(t - h))) / (2 * h)
        np.testing.assert_allclose(analytic, _vee_of_skew_part(r.T @ d_r), atol=1e-8)
        # and the exact log of consecutive rotations
        step = log_so3(stand_orientation(q_of(t - h)).T @ stand_orientation(q_of(t + h)))
        np.testing.assert_allclose(analytic, step / (2 * h), atol=1e-8)


def test_profile_joint_rates_are_derivatives_of_the_angles() -> None:
    config = _config(20.0)
    t = np.linspace(0.0, 24.0, 4001)
    h = 1e-6
    for name in ("walking", "turning", "fast_swing"):
        profile = config.profiles[name]
        for joint in (profile.q1, profile.q2, profile.q3):
            angle, rate = joint_trajectory(joint, t - 4.0, 20.0, profile.ramp_s)
            plus, _ = joint_trajectory(joint, t - 4.0 + h, 20.0, profile.ramp_s)
            minus, _ = joint_trajectory(joint, t - 4.0 - h, 20.0, profile.ramp_s)
            np.testing.assert_allclose(rate, (plus - minus) / (2 * h), atol=1e-5)
            np.testing.assert_array_equal(angle[t < 4.0], angle[0])  # at rest before


def test_envelope_integral_and_derivative() -> None:
    tau = np.linspace(-1.0, 5.0, 60001)
    e, de, s = envelope(tau, 2.0)
    assert e[0] == 0.0 and e[-1] == 1.0
    np.testing.assert_allclose(np.gradient(e, tau), de, atol=1e-3)
    np.testing.assert_allclose(np.gradient(s, tau), e, atol=1e-3)


def test_at_rest_specific_force_is_plus_g_up() -> None:
    profile = ProfileConfig()  # level stand, no motion
    t = np.linspace(0.0, 2.0, 11)
    motion = stand_motion(profile, t, start_s=1.0, motion_s=1.0)
    np.testing.assert_allclose(motion.omega_body, 0.0, atol=1e-15)
    world = np.einsum("nij,nj->ni", motion.rotation, motion.specific_force)
    np.testing.assert_allclose(world, np.tile([0.0, 0.0, STANDARD_GRAVITY], (11, 1)), atol=1e-12)
    np.testing.assert_allclose(motion.specific_force[0], [0.0, 0.0, STANDARD_GRAVITY], atol=1e-12)


def test_translation_adds_to_specific_force() -> None:
    profile = ProfileConfig.from_mapping(
        {"ramp_s": 0.0, "translation": {"y": [{"amplitude": 1.0, "frequency_hz": 0.25}]}}
    )
    motion = stand_motion(profile, np.array([1.0]), start_s=0.0, motion_s=4.0)  # sin(pi/2) = 1
    world = motion.rotation[0] @ motion.specific_force[0]
    np.testing.assert_allclose(world, [0.0, 1.0, STANDARD_GRAVITY], atol=1e-12)


# ----------------------------------------------------------------------------- ahrs frames


def test_ahrs_quaternion_maps_body_to_world_like_r_n() -> None:
    r0 = exp_so3(np.array([0.3, -0.2, 0.5]))
    np.testing.assert_allclose(
        matrices_from_quaternions(quaternion_from_matrix(r0)[None])[0], r0, atol=1e-12
    )
    flt = Mahony(frequency=100.0, k_P=1.0, k_I=1.0)
    flt.k_P, flt.k_I = 0.0, 0.0  # pure integration
    omega = np.array([0.2, -0.1, 0.4])  # body rate
    q = quaternion_from_matrix(r0)
    for _ in range(100):
        q = flt.updateIMU(q, gyr=omega, acc=np.array([0.0, 0.0, 9.81]), dt=0.01)
    expected = r0 @ exp_so3(omega * 1.0)  # R_n' = R_n Omega(omega): body-frame rate
    np.testing.assert_allclose(matrices_from_quaternions(q[None])[0], expected, atol=1e-4)


def test_ahrs_accelerometer_convention_is_specific_force() -> None:
    r0 = exp_so3(np.array([0.2, 0.1, 0.7]))
    force = r0.T @ np.array([0.0, 0.0, STANDARD_GRAVITY])  # +g up, as our accelerometers
    flt = Mahony(frequency=100.0, k_P=2.0, k_I=1.0)
    flt.k_I = 0.0
    q = quaternion_from_matrix(r0)
    for _ in range(200):
        q = flt.updateIMU(q, gyr=np.array([1e-9, 0.0, 0.0]), acc=force, dt=0.01)
    np.testing.assert_allclose(matrices_from_quaternions(q[None])[0], r0, atol=1e-5)


# ----------------------------------------------------------------------------- the chain


def test_full_chain_tracks_a_short_walk_with_realistic_errors() -> None:
    config = _config(8.0)
    paper = [spec for spec in VARIANTS if spec.key == "paper"]
    result = run_profile("walking", config.profiles["walking"], config, seed=3, variants=paper)
    assert result.scores["paper"].tilt_max_deg < 1.0


def test_plain_integration_is_worse_than_the_paper_chain() -> None:
    config = _config(8.0)
    keys = {"plain", "paper"}
    specs = [spec for spec in VARIANTS if spec.key in keys]
    result = run_profile("walking", config.profiles["walking"], config, seed=4, variants=specs)
    assert result.scores["plain"].tilt_rms_deg > 3.0 * result.scores["paper"].tilt_rms_deg


def test_same_seed_same_numbers() -> None:
    config = _config(3.0)
    profile = config.profiles["turning"]
    first = run_profile("turning", profile, config, seed=7)
    again = run_profile("turning", profile, config, seed=7)
    other = run_profile("turning", profile, config, seed=8)
    for key in VARIANT_KEYS:
        assert first.scores[key].figures() == again.scores[key].figures()
    assert first.scores["paper"].figures() != other.scores["paper"].figures()


def test_cli_json_runs_and_returns_all_variants(capsys: pytest.CaptureFixture[str]) -> None:
    code = cli.main(["ins-bench", "--json", "--seconds", "2", "--jobs", "1"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["profiles"]) == set(load_config().profiles)
    for profile in report["profiles"].values():
        assert set(profile["variants"]) == set(VARIANT_KEYS)
        for figures in profile["variants"].values():
            assert np.isfinite(figures["tilt_rms_deg"]) and figures["tilt_max_deg"] >= 0.0
    assert "walking" in report["goal"] and "turning" in report["goal"]


def test_cli_table_columns_say_their_units(capsys: pytest.CaptureFixture[str]) -> None:
    """Every column of the per-profile table carries its unit (rich markup once ate
    ``[deg]`` and ``[deg/min]``, leaving only ``range [%]``)."""
    assert cli.main(["ins-bench", "--seconds", "1", "--profile", "walking", "--jobs", "1"]) == 0
    header = [line for line in capsys.readouterr().out.splitlines() if "variant" in line]
    assert len(header) == 1
    units = header[0].split()
    assert units.count("[deg]") == 3  # tilt RMS, tilt max, heading error at end
    assert units.count("[deg/min]") == 1  # heading drift
    assert units.count("[%]") == 1  # rate out of range


def test_cli_bad_profile_is_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["ins-bench", "--profile", "nope", "--seconds", "1"]) == 2
    assert "nope" in capsys.readouterr().err


# ----------------------------------------------------------------------------- config


def test_config_override_merges_and_bad_values_name_the_field(tmp_path: Path) -> None:
    override = tmp_path / "o.yaml"
    override.write_text("paper:\n  vertical_gain: 0.3\nprofiles:\n  walking:\n    ramp_s: 1.0\n")
    config = load_config(override)
    assert config.paper.vertical_gain == 0.3
    assert config.paper.vertical_window_s == load_config().paper.vertical_window_s
    assert config.profiles["walking"].ramp_s == 1.0
    assert config.profiles["walking"].q2.sines  # the rest of the profile is kept
    bad = tmp_path / "bad.yaml"
    bad.write_text("mahony:\n  k_p: -1.0\n")
    with pytest.raises(ConfigError, match="k_p"):
        load_config(bad)


# ----------------------------------------------------------------------------- robot walk


def _constant_rate_segment(start: np.ndarray, rate: np.ndarray, ticks: int, dt: float):
    """Ticks of a constant body rate from ``start`` (standing still: force R(t)^T g)."""
    from training.tools.ins_stand.robot_walk import Segment

    rotation = np.array([start @ exp_so3(rate * dt * (k + 1)) for k in range(ticks)])
    middle = np.array([start @ exp_so3(rate * dt * (k + 0.5)) for k in range(ticks)])
    force = np.einsum("nji,j->ni", middle, [0.0, 0.0, STANDARD_GRAVITY])
    return Segment(start, np.tile(rate, (ticks, 1)), force, rotation)


def _rates_from_rotations(start: np.ndarray, rotation: np.ndarray, dt: float) -> np.ndarray:
    """The body rate that turns each orientation into the next in one tick (exact log)."""
    previous = np.concatenate([start[None], rotation[:-1]])
    return np.array([log_so3(a.T @ b) / dt for a, b in zip(previous, rotation, strict=True)])


def test_standing_bridge_turns_start_into_end_at_a_constant_rate_under_gravity() -> None:
    from training.tools.ins_stand.robot_walk import standing_bridge

    start = exp_so3(np.array([0.002, -0.001, 0.3]))
    end = exp_so3(np.array([-0.001, 0.003, 0.31]))
    dt = 0.01
    bridge = standing_bridge(start, end, ticks=100, dt=dt, gravity=STANDARD_GRAVITY)
    np.testing.assert_allclose(bridge.rotation[-1], end, atol=1e-12)
    # its rates are the ones that carry each orientation to the next (and constant)
    np.testing.assert_allclose(
        _rates_from_rotations(start, bridge.rotation, dt), bridge.omega_body, atol=1e-9
    )
    # standing still: the specific force, seen in the world halfway through a tick, is +g up
    halfway = np.array(
        [
            r @ exp_so3(-0.5 * dt * w)
            for r, w in zip(bridge.rotation, bridge.omega_body, strict=True)
        ]
    )
    world = np.einsum("nij,nj->ni", halfway, bridge.specific_force)
    np.testing.assert_allclose(world, np.tile([0, 0, STANDARD_GRAVITY], (100, 1)), atol=1e-9)
    with pytest.raises(ValueError, match="ticks"):
        standing_bridge(start, end, ticks=0, dt=dt, gravity=STANDARD_GRAVITY)


def test_joined_episodes_keep_the_truth_continuous_and_the_body_signals() -> None:
    from training.tools.ins_stand.robot_walk import join

    dt = 0.01
    # two "episodes" with their own starts: different headings and a 0.2 deg tilt apart
    first = _constant_rate_segment(exp_so3([0.0, 0.0, 0.5]), np.array([0.01, -0.02, 0.05]), 80, dt)
    second_start = exp_so3([0.0, 0.0, -1.0]) @ exp_so3([np.radians(0.2), 0.0, 0.0])
    second = _constant_rate_segment(second_start, np.array([-0.03, 0.01, -0.04]), 60, dt)
    joined = join([first, second], bridge_ticks=50, dt=dt, gravity=STANDARD_GRAVITY)
    assert joined.ticks == 80 + 50 + 60
    # the rates integrate to the truth across both joins (no jump in the orientation)
    np.testing.assert_allclose(
        _rates_from_rotations(first.start_rotation, joined.rotation, dt),
        joined.omega_body,
        atol=1e-9,
    )
    # the episodes' body-frame signals are theirs, unchanged
    np.testing.assert_array_equal(joined.omega_body[:80], first.omega_body)
    np.testing.assert_array_equal(joined.omega_body[130:], second.omega_body)
    np.testing.assert_array_equal(joined.specific_force[130:], second.specific_force)
    # the second episode is only turned about the vertical: its tilt history is its own...
    np.testing.assert_allclose(joined.rotation[130:, 2, :], second.rotation[:, 2, :], atol=1e-12)
    # ... and it starts at the heading the first one ended at
    from estimation.rotations import heading_of

    bridge_end = joined.rotation[129]
    assert heading_of(bridge_end) == pytest.approx(heading_of(first.rotation[-1]), abs=1e-9)
    assert tilt_between(bridge_end, second_start) == pytest.approx(0.0, abs=1e-12)
    # the world-frame specific force stays gravity while standing (every tick here)
    assert np.allclose(
        np.einsum("nij,nj->ni", joined.rotation, joined.specific_force)[:, 2],
        STANDARD_GRAVITY,
        atol=1e-3,
    )


def test_robot_walk_profile_names_scenarios_of_its_suite() -> None:
    from envs.resources import CONFIG_DIR
    from envs.scenarios import load_suite
    from training.tools.ins_stand.config import RobotWalkProfile

    config = load_config()
    walks = {n: p for n, p in config.profiles.items() if isinstance(p, RobotWalkProfile)}
    assert "robot_walk" in walks and "robot_walk" in config.drift_sweep.profiles
    for profile in walks.values():
        suite = load_suite(CONFIG_DIR / profile.suite)
        for name in profile.scenarios:
            suite.scenario(name)  # raises, naming the known ones, if it is not there
    assert config.profiles["walking"].kind == "stand"  # no kind: a stand profile


def test_synthesize_rejects_mismatched_truth_naming_the_fields() -> None:
    from training.tools.ins_stand.synth import synthesize

    config = load_config()
    with pytest.raises(ValueError, match="specific_force"):
        synthesize(
            omega_body=np.zeros((5, 3)),
            specific_force=np.zeros((4, 3)),
            cal=config.imu_calibration,
            errors=config.errors(),
            rng=np.random.default_rng(0),
        )


# ----------------------------------------------------------------------------- drift sweep


def test_sweep_levels_span_the_sensors_drift_to_ten_times_it_in_both_models() -> None:
    config = load_config()
    base = SensorErrors.from_yaml(ROOT / "configs" / "sensors.yaml", section="errors").gyro
    levels = config.drift_sweep.levels
    for model in ("gauss_markov", "random_walk"):
        drives = sorted(lv.drift_rate_rw for lv in levels.values() if lv.model == model)
        assert drives[0] == pytest.approx(base.drift_rate_rw)  # the bench's own level
        assert drives[-1] / drives[0] == pytest.approx(10.0)  # to 10x it
    # a level replaces the drift only; every other gyro error is the run's
    for level in levels.values():
        gyro = level.gyro_errors(base)
        assert gyro.drift_model == level.model and gyro.drift_rate_rw == level.drift_rate_rw
        assert gyro.model_dump(exclude={"drift_model", "drift_rate_rw", "drift_tau_s"}) == (
            base.model_dump(exclude={"drift_model", "drift_rate_rw", "drift_tau_s"})
        )


def test_sweep_level_sigma_is_the_process_sigma() -> None:
    config = load_config()
    t = 64.0  # rest + motion of the default run
    for level in config.drift_sweep.levels.values():
        rw = level.drift_rate_rw
        if level.model == "random_walk":
            expected = rw * np.sqrt(t)  # Var = rw^2 t
        else:
            tau = float(level.drift_tau_s or 0.0)
            expected = rw * np.sqrt(tau / 2.0 * (1.0 - np.exp(-2.0 * t / tau)))
            # stationary sigma of the Gauss-Markov drive, as configs/sensors.yaml states it
            assert level.sigma_at(1e6) == pytest.approx(rw * np.sqrt(tau / 2.0))
        assert level.sigma_at(t) == pytest.approx(expected)


def test_bad_sweep_config_names_the_field(tmp_path: Path) -> None:
    cases = {
        "drift_sweep:\n  levels:\n    x: {model: gauss_markov, drift_rate_rw: 1.0e-4}\n": (
            "drift_tau_s"
        ),
        "drift_sweep:\n  levels:\n    x: {model: random_walk, drift_rate_rw: -1.0}\n": (
            "drift_rate_rw"
        ),
        "drift_sweep:\n  levels:\n    x: {model: pink, drift_rate_rw: 1.0e-4}\n": "model",
        "drift_sweep:\n  profiles: [walking, jogging]\n": "jogging",
        "drift_sweep:\n  profiles: [walking, walking]\n": "twice",
        "drift_sweep:\n  profiles: []\n": "profiles",
        "profiles:\n  r:\n    kind: robot_walk\n    bridge_s: 0\n": "bridge_s",
        "profiles:\n  r:\n    kind: robot_walk\n    scenarios: []\n": "scenarios",
        "profiles:\n  r:\n    kind: robot_walk\n    q1: {offset_deg: 1}\n": "q1",
        "profiles:\n  r:\n    kind: treadmill\n": "treadmill",
        "drift_sweep:\n  seeds: [1000]\n": "tune_seeds",
        "drift_sweep:\n  seeds: []\n": "seeds",
        "tuning:\n  online_bias_gain: []\n": "online_bias_gain",
    }
    for i, (text, field) in enumerate(cases.items()):
        path = tmp_path / f"bad{i}.yaml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=field):
            load_config(path)


def test_worst_case_is_the_largest_seed_mean_over_levels() -> None:
    table = {"a": [(0.2, -1.0), (0.4, 3.0)], "b": [(0.5, 0.5), (0.1, -0.5)]}
    # level means: tilt a 0.3, b 0.3 -> 0.3; |drift| a 2.0, b 0.5 -> 2.0
    assert worst_case(table) == pytest.approx((0.3, 2.0))
    with pytest.raises(ValueError):
        worst_case({})


def test_selection_rule_picks_the_lowest_worst_case_tilt() -> None:
    def levels(tilts: list[float], drift: float = 1.0) -> dict[str, list[tuple[float, float]]]:
        return {f"L{i}": [(t, drift), (t, -drift)] for i, t in enumerate(tilts)}

    good_on_average = levels([0.10, 0.12, 0.60])  # best mean (0.273), worst case 0.60
    even = levels([0.30, 0.31, 0.32])  # mean 0.31, worst case 0.32: the minimiser
    worse = levels([0.20, 0.50, 0.35])
    assert choose([good_on_average, even, worse]) == 1
    # a point within 5 % of the best worst case with far less heading drift wins the tie
    near_tie = levels([0.33, 0.33, 0.33], drift=0.2)
    assert choose([good_on_average, even, near_tie]) == 2
    outside = levels([0.35, 0.35, 0.35], drift=0.2)  # 9 % worse: no tie
    assert choose([good_on_average, even, outside]) == 1
    with pytest.raises(ValueError):
        choose([])


def test_sweep_goal_checks_every_level_against_limit_and_best_ahrs() -> None:
    from training.tools.ins_stand.config import DriftLevel
    from training.tools.ins_stand.sweep import CellFigures, LevelResult, SweepResult

    def cell(tilt: float) -> list[CellFigures]:
        return [CellFigures(tilt, 2 * tilt, 1.0)]

    level = DriftLevel(model="random_walk")
    rows = {
        ("walking", "low"): {
            "paper": 0.2, "paper_online_bias": 0.15, "mahony": 0.3, "madgwick": 0.4
        },
        ("robot_walk", "high"): {
            "paper": 0.6, "paper_online_bias": 0.3, "mahony": 0.25, "madgwick": 0.5
        },
    }  # fmt: skip
    sweep = SweepResult(
        ["walking", "robot_walk"],
        [0],
        [
            LevelResult(profile, name, level, 60.0, 1e-3, {k: cell(v) for k, v in row.items()})
            for (profile, name), row in rows.items()
        ],
    )
    goal = sweep_goal(sweep, "paper_online_bias", 0.5)
    assert set(goal["levels"]) == {"walking/low", "robot_walk/high"}
    high = goal["levels"]["robot_walk/high"]
    assert high["best_ahrs"] == "mahony"
    assert high["paper_online_bias"]["under_limit"]
    assert not high["paper_online_bias"]["at_least_as_good_as_ahrs"]
    assert goal["levels"]["walking/low"]["paper_online_bias"]["at_least_as_good_as_ahrs"]
    assert not goal["shipped_met_at_every_level"]  # 0.3 > Mahony's 0.25 at "high"
    assert not goal["paper_met_at_every_level"]  # 0.6 > 0.5 at "high"


def test_tuning_grids_hold_the_paper_chain_and_every_filter() -> None:
    points = grids(load_config())
    assert set(points) == {"paper", "online_bias", "mahony", "madgwick"}
    assert all(points.values())
    assert all("online_bias_gain" not in p for p in points["paper"])  # I8 as printed


def test_cli_sweep_json_has_every_level_and_variant(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    small = tmp_path / "small.yaml"
    small.write_text("drift_sweep:\n  seeds: [0]\n")
    argv = ["ins-bench", "--json", "--sweep", "--seconds", "1", "--jobs", "1"]
    code = cli.main([*argv, "--profile", "walking", "--config", str(small)])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["profiles"]) == {"walking"}  # --profile limits the per-profile tables
    sweep = report["drift_sweep"]
    config = load_config()
    # the sweep runs every drift_sweep profile, the robot's walk included, at every level
    assert list(sweep["profiles"]) == config.drift_sweep.profiles
    assert "robot_walk" in sweep["profiles"]
    assert sweep["seeds"] == [0]
    for profile in sweep["profiles"].values():
        assert profile["motion_seconds"] == 1.0
        assert set(profile["levels"]) == set(config.drift_sweep.levels)
        for level in profile["levels"].values():
            assert set(level["variants"]) == set(VARIANT_KEYS)
            for figures in level["variants"].values():
                assert np.isfinite(figures["tilt_rms_deg"])
                assert np.isfinite(figures["abs_heading_drift_deg_per_min"])
                assert len(figures["per_seed"]) == 1
    assert set(sweep["worst_case"]) == set(VARIANT_KEYS)
    assert set(sweep["goal"]["levels"]) == {
        f"{p}/{lv}" for p in config.drift_sweep.profiles for lv in config.drift_sweep.levels
    }
    assert report["shipped"] == config.shipped


def test_robot_ships_the_benchs_choice() -> None:
    """configs/estimation.yaml ships the chain the drift sweep's rule chose (the bench's
    ``shipped`` variant, the robot's walk in its sweep), with the bench's own gains: the bench
    and the robot do not disagree; the paper's chain stays selectable as I8 as printed."""
    config = load_config()
    robot = AttitudeConfig.from_yaml(ROOT / "configs" / "estimation.yaml", "attitude")
    shipped = next(s for s in VARIANTS if s.key == config.shipped)
    assert robot == attitude_config(shipped, config)
    assert robot.online_bias_gain > 0.0
    assert robot.bias_compensation and robot.cross_axis_correction and robot.vertical_correction
    assert AttitudeConfig() == robot  # the defaults are the shipped chain
    assert "robot_walk" in config.drift_sweep.profiles  # the rule saw the robot's walk
    paper = next(s for s in VARIANTS if s.key == "paper")
    assert attitude_config(paper, config).online_bias_gain == 0.0  # stays I8 as printed


@pytest.mark.slow
def test_recorded_robot_walk_is_the_simulators_motion() -> None:
    """The robot_walk profile's truth: episodes of the configured scenarios and seeds, body
    rates that integrate to the simulator's torso orientation tick by tick, and a specific
    force whose long-time world average is gravity (the premise of I8)."""
    from training.tools.ins_stand.robot_walk import record_walk

    config = load_config()
    profile = config.profiles["robot_walk"]
    walk = record_walk(profile, 3, motion_s=60.0, rest_s=config.rest_s, sample_hz=100.0)
    assert walk.motion.ticks == 6000 and walk.rest_omega_body.shape == (400, 3)
    assert [e[:2] for e in walk.episodes] == [(name, 3) for name in profile.scenarios]
    assert sum(e[2] for e in walk.episodes) + 100 * (len(walk.episodes) - 1) == 6000
    rates = _rates_from_rotations(walk.motion.start_rotation, walk.motion.rotation, 0.01)
    error = np.linalg.norm(rates - walk.motion.omega_body, axis=1)
    peak = np.max(np.linalg.norm(walk.motion.omega_body, axis=1))
    assert peak > 0.3  # real walking motion (the push), not a stand-still
    assert np.max(error) < 1e-3 * peak  # the tick mean of the rate is the tick's rotation
    world = np.einsum("nij,nj->ni", walk.motion.rotation, walk.motion.specific_force)
    np.testing.assert_allclose(world.mean(axis=0), [0.0, 0.0, walk.gravity], atol=0.05)
    assert np.max(np.abs(walk.rest_omega_body.mean(axis=0))) < 1e-3  # standing still


def _robot_gains(attitude: AttitudeConfig) -> dict[str, float]:
    fields = ("vertical_gain", "vertical_window_s", "online_bias_gain")
    return {f: getattr(attitude, f) for f in fields}


#: The robot's chain before the drift sweep's choice shipped: I8 as printed, k_v 0.5, τ 2 s.
EARLIER_ROBOT_GAINS = {"vertical_gain": 0.5, "vertical_window_s": 2.0, "online_bias_gain": 0.0}


@pytest.mark.slow
def test_robot_walk_ranks_the_gains_as_the_bench() -> None:
    """The trade the shipped chain makes, measured two ways: on the robot's own walk (paper
    mode, three scenarios, two seeds; R_n against the simulator's torso) and on the bench's
    robot_walk profile, the earlier proportional chain wins at the robot's own drift (gm_1x,
    configs/sensors.yaml's) and the shipped one stays under 0.5 deg; at 10x drift the bench
    ranks the proportional chain far behind (README, INS table)."""
    from envs.episode import RunConfig, run_episode
    from envs.resources import CONFIG_DIR
    from envs.scenarios import load_suite
    from training.tools.ins_stand.config import PaperGains
    from training.tools.ins_stand.sweep import run_cell

    config = load_config()
    spec = next(s for s in VARIANTS if s.key == config.shipped)
    suite = load_suite(CONFIG_DIR / "scenarios" / "suite.yaml")
    scenarios = [None, suite.scenario("push_hard"), suite.scenario("tilted_tiles_hard")]
    base = RunConfig.load()
    assert _robot_gains(base.sensing.attitude) == _robot_gains(attitude_config(spec, config))
    robot: dict[str, float] = {}
    for name, gains in (("earlier", EARLIER_ROBOT_GAINS), ("shipped", {})):
        sensing = base.sensing.model_copy(
            update={"attitude": base.sensing.attitude.model_copy(update=gains)}
        )
        run = RunConfig(base.robot, base.gait, sensing, base.correction)
        robot[name] = float(np.mean(
            [run_episode(run, "paper", seed, s).attitude_error_rms_deg
             for s in scenarios for seed in (0, 1)]
        ))  # fmt: skip
    assert robot["earlier"] < 0.3 < robot["shipped"] < 0.5  # README: 0.25 against 0.38

    # the bench's robot_walk profile, the earlier gains as variant 4 beside variant 6
    bench_config = config.model_copy(
        update={
            "paper": PaperGains(
                vertical_gain=EARLIER_ROBOT_GAINS["vertical_gain"],
                vertical_window_s=EARLIER_ROBOT_GAINS["vertical_window_s"],
            )
        }
    )
    specs = [s for s in VARIANTS if s.key in ("paper", config.shipped)]
    bench = {
        level: {
            key: np.mean(
                [run_cell(bench_config, "robot_walk", level, seed, specs)[key].tilt_rms_deg
                 for seed in (0, 1)]
            )
            for key in ("paper", config.shipped)
        }
        for level in ("gm_1x", "rw_10x")
    }  # fmt: skip
    assert bench["gm_1x"]["paper"] < bench["gm_1x"][config.shipped]  # as on the robot
    assert bench["rw_10x"][config.shipped] < 0.6 < 1.2 < bench["rw_10x"]["paper"]


@pytest.mark.slow
def test_default_bench_runs_every_profile_at_full_length(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert cli.main(["ins-bench", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for profile in report["profiles"].values():
        assert profile["motion_seconds"] == load_config().motion_seconds
        assert all(np.isfinite(v["tilt_rms_deg"]) for v in profile["variants"].values())


@pytest.mark.slow
# 492 s alone on this 2-core machine today: the tier's 600 s default left no margin
@pytest.mark.timeout(1500)
def test_shipped_chain_against_the_drift_sweep_goal_on_the_reported_seeds() -> None:
    """Issue 12 on the reported seeds, both profiles: the shipped chain is under 0.5 deg at
    every (profile, level) but the robot's walk at 10x drift, where its seed means sit on
    the limit (0.500 and 0.501 since the robot walks with this chain in its loop; per seed
    0.47-0.56; README), and beats the best ahrs filter everywhere except walking at 10x
    drift, where it is within 2 % of Mahony; I8 as printed cannot hold the sweep."""
    from training.tools.ins_stand.sweep import run_sweep

    config = load_config()
    sweep = run_sweep(config, jobs=2)
    goal = sweep_goal(sweep, config.shipped, 0.5)
    rows = goal["levels"]
    assert len(rows) == 12
    over = {c for c, row in rows.items() if not row[config.shipped]["under_limit"]}
    assert over <= {"robot_walk/gm_10x", "robot_walk/rw_10x"}, rows
    assert all(rows[c][config.shipped]["tilt_rms_deg"] < 0.505 for c in over), rows
    behind = {c for c, row in rows.items() if not row[config.shipped]["at_least_as_good_as_ahrs"]}
    assert behind <= {"walking/gm_10x", "walking/rw_10x"}, rows
    for cell in behind:
        ratio = rows[cell][config.shipped]["tilt_rms_deg"] / rows[cell]["best_ahrs_tilt_rms_deg"]
        assert ratio < 1.02, (cell, ratio)
    ahrs_worst = min(sweep.worst(k)[0] for k in ("mahony", "mahony_xaxis", "madgwick"))
    assert sweep.worst(config.shipped)[0] < ahrs_worst
    assert not goal["paper_met_at_every_level"]
