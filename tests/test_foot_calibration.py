"""Foot stiffness identification (SPEC D9): envs/foot_calibration.py (the contact rig),
envs/chain_calibration.py (the closed chain), envs/stiffness_fit.py, training/tools/calibrate.py.

Independent truths: a spring rig whose stiffness follows from its joint springs and
geometry (C = J⁻ᵀ K J⁻¹); the foot's mirror symmetry (no coupling in the static block); a
rigid plate on 16 identical corner contacts (moment stiffness = C_z x mean squared lever); a
direct force/deflection sweep; a fresh load's deflection; the whole robot standing.
Closed chain (K_eff of the standing robot): the simulator's response to a fresh combined
offset, the series-compliance invariant against the contact-only C, the sign of a push into
the ground, the weight shared between the feet, the left/right mirror, determinism.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import mujoco
import numpy as np
import pytest

from correction.lmn import FootStiffnessConfig
from envs import chain_calibration as cc
from envs import foot_calibration as fc
from envs import robot
from envs import stiffness_fit as sf
from envs.kinematics import leg_ik
from estimation.rotations import skew
from training.commands import calibrate as command
from training.tools import calibrate as cli

ROOT = Path(__file__).resolve().parents[1]
CORRECTOR_YAML = ROOT / "configs" / "corrector.yaml"


# --------------------------------------------------------------------------- spring rig

SPRING_K = np.array([2e4, 3e4, 5e4, 300.0, 500.0, 200.0])  # N/m x3, N·m/rad x3
POLE_FROM_PIVOT = np.array([0.03, -0.02, -0.08])  # m, in the body frame


def _spring_rig() -> fc.Rig:
    """Three slides then three hinges about a pivot away from the pole, each a spring."""
    spec = mujoco.MjSpec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    body = spec.worldbody.add_body(name="plate", pos=[0.0, 0.0, 0.5])
    body.mass = 1.0
    body.ipos = [0.01, 0.02, -0.03]  # CoM off the pole: the pole wrench must be shifted
    body.inertia = [0.01, 0.012, 0.014]
    axes = np.eye(3)
    for i in range(3):
        critical = 2.0 * np.sqrt(SPRING_K[i] * 1.0)
        body.add_joint(
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=list(axes[i]),
            stiffness=SPRING_K[i],
            damping=critical,
        )
    for i in range(3):
        critical = 2.0 * np.sqrt(SPRING_K[3 + i] * 0.02)
        body.add_joint(
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=list(axes[i]),
            pos=[0.0, 0.0, 0.0],
            stiffness=SPRING_K[3 + i],
            damping=critical,
        )
    body.add_site(name="pole", pos=list(POLE_FROM_PIVOT))
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.01], contype=0, conaffinity=0)
    model = spec.compile()
    return fc.Rig(
        model=model,
        body=int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "plate")),
        pole_site=int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "pole")),
        robot_mass=1.0,
        description="spring rig",
    )


def test_spring_rig_stiffness_is_identified_exactly() -> None:
    # generalized coordinates q: pole moves by J q with J = [[I, -skew(r)], [0, I]]
    # (δp = δs + δθ × r); K q = Jᵀ w, so ΔS = J K⁻¹ Jᵀ w and C = J⁻ᵀ K J⁻¹
    jacobian = np.eye(6)
    jacobian[:3, 3:] = -skew(POLE_FROM_PIVOT)
    j_inv = np.linalg.inv(jacobian)
    expected = j_inv.T @ np.diag(SPRING_K) @ j_inv
    # a tiny preload: its geometric stiffness (P x lever ~ 1e-5 N·m/rad) is negligible;
    # small steps: the finite-rotation terms of the residual scale with the step
    settings = fc.CalibrationConfig(noise_floor=0.0, force_step_n=1.0, moment_step_nm=0.05)
    cal = fc.calibrate(_spring_rig(), settings, preload_n=1e-4)
    assert cal.sliding_dofs == ()
    scale = np.sqrt(np.outer(np.diag(expected), np.diag(expected)))
    assert np.max(np.abs(cal.stiffness - expected) / scale) < 1e-6
    assert cal.fit_residual < 3e-4
    assert cal.off_diagonal_ratio == pytest.approx(sf.off_diagonal_ratio(expected), rel=1e-3)


# --------------------------------------------------------------------------- foot rig


@pytest.fixture(scope="module")
def rig() -> fc.Rig:
    return fc.build_foot_rig()


@pytest.fixture(scope="module")
def cal(rig: fc.Rig) -> fc.StiffnessCalibration:
    return fc.calibrate(rig)


def test_rig_reproduces_the_robots_sole_inverse_weight(rig: fc.Rig) -> None:
    model = robot.load_model()
    sole = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.sole_body("left"))
    np.testing.assert_allclose(rig.model.body_invweight0[rig.body], model.body_invweight0[sole])
    assert rig.robot_mass == pytest.approx(40.0)
    assert fc.default_preload(rig) == pytest.approx(0.5 * 40.0 * 9.81)


def test_foot_stiffness_is_spd_and_its_static_block_diagonal(cal: fc.StiffnessCalibration) -> None:
    np.testing.assert_array_equal(cal.stiffness, cal.stiffness.T)
    assert np.all(np.linalg.eigvalsh(cal.stiffness) > 0.0)
    assert cal.preload_n == pytest.approx(196.2)
    # mirror symmetry of the foot in x and y: z, alpha, beta do not couple
    assert cal.static_off_diagonal_ratio < 1e-6
    assert cal.asymmetry < 1e-6
    assert cal.fit_residual < 0.02


def test_tangential_directions_creep_and_are_regularised(cal: fc.StiffnessCalibration) -> None:
    # MuJoCo friction: pyramid-edge forces depend on penetration and slip velocity only,
    # so x, y and yaw have no static equilibrium; z, alpha, beta do
    assert cal.sliding_dofs == (0, 1, 5)
    assert cal.static_dofs == (2, 3, 4)
    for trial in cal.trials:
        dof = int(np.flatnonzero(trial.load)[0])
        assert trial.converged == (dof in cal.static_dofs)
    for d in cal.sliding_dofs:
        assert cal.damping[d, d] > 0.0
        assert cal.stiffness[d, d] == pytest.approx(cal.bandwidth * cal.damping[d, d])
    assert cal.damping[0, 0] == pytest.approx(cal.damping[1, 1], rel=1e-6)  # square cube pattern


def test_creep_is_viscous_rate_proportional_to_load(rig: fc.Rig) -> None:
    cfg = fc.CalibrationConfig()
    runner = fc.preloaded_runner(rig, cfg, 196.2)
    rates = []
    for force in (3.0, 6.0):
        runner.restore()
        held = runner.hold(
            runner.preload_in_frame(196.2) + np.array([force, 0, 0, 0, 0, 0]), watch_dof=0
        )
        assert not held.converged
        rates.append(held.rate[0])
    assert rates[1] == pytest.approx(2.0 * rates[0], rel=1e-3)


def test_moment_stiffness_matches_rigid_plate_on_corner_contacts(
    cal: fc.StiffnessCalibration,
) -> None:
    # box-plane contact: 4 corners per cube, 16 identical point contacts at the same
    # penetration; tilting a rigid plate: C_alpha = C_z mean(y^2), C_beta = C_z mean(x^2)
    half, cx, cy = 0.015, 0.095, 0.045
    mean_y2 = cy**2 + half**2
    mean_x2 = cx**2 + half**2
    assert cal.stiffness[3, 3] == pytest.approx(cal.stiffness[2, 2] * mean_y2, rel=0.01)
    assert cal.stiffness[4, 4] == pytest.approx(cal.stiffness[2, 2] * mean_x2, rel=0.01)


def test_vertical_stiffness_agrees_with_direct_force_deflection(
    rig: fc.Rig, cal: fc.StiffnessCalibration
) -> None:
    low, high = fc.vertical_sink(rig, 186.2), fc.vertical_sink(rig, 206.2)
    assert cal.stiffness[2, 2] == pytest.approx(20.0 / (high - low), rel=0.01)
    assert cal.preload_sink_m == pytest.approx(fc.vertical_sink(rig, 196.2), rel=1e-6)


def test_compliance_predicts_a_fresh_load(rig: fc.Rig, cal: fc.StiffnessCalibration) -> None:
    load = np.array([0.0, 0.0, -9.0, 0.4, -0.7, 0.0])
    predicted, measured = fc.predict_and_measure(rig, cal, load)
    np.testing.assert_allclose(measured[2:5], predicted[2:5], rtol=0.03)
    with pytest.raises(ValueError, match="sliding"):
        fc.predict_and_measure(rig, cal, [1.0, 0, 0, 0, 0, 0])


def test_stiffness_grows_with_the_preload(rig: fc.Rig, cal: fc.StiffnessCalibration) -> None:
    # solimp: the impedance rises with penetration, so a heavier foot is stiffer
    heavy = fc.calibrate(rig, preload_n=2.0 * cal.preload_n)
    assert heavy.stiffness[2, 2] > 1.1 * cal.stiffness[2, 2]


def test_bad_inputs_are_rejected(rig: fc.Rig) -> None:
    with pytest.raises(ValueError, match="side"):
        fc.build_foot_rig(side="middle")
    with pytest.raises(ValueError, match="preload"):
        fc.calibrate(rig, preload_n=-5.0)
    with pytest.raises(ValueError, match="diagonal"):
        sf.off_diagonal_ratio(np.diag([1.0, 0.0]))


@pytest.mark.slow
def test_committed_corrector_config_holds_the_chain_calibration(
    chain: cc.ChainCalibration, cal: fc.StiffnessCalibration
) -> None:
    # the matrix in force is the closed-chain K_eff (`biped calibrate foot --chain --write`)
    loaded = FootStiffnessConfig.from_yaml(CORRECTOR_YAML, "foot_stiffness")
    assert loaded.matrix is not None
    stiffness = loaded.stiffness()
    np.linalg.cholesky(stiffness)
    scale = np.sqrt(np.outer(np.diag(chain.for_corrector), np.diag(chain.for_corrector)))
    error = np.max(np.abs(stiffness - chain.for_corrector) / scale)
    # 10 %: loop refactors move the identified numbers by far less; a changed robot more
    assert error < 0.1, "rerun `biped calibrate foot --chain --write` (robot or loop changed)"
    assert np.all(np.diag(stiffness) < np.diag(cal.stiffness))


# --------------------------------------------------------------------------- YAML edit


def test_matrix_edit_keeps_every_other_line_and_is_idempotent(tmp_path: Path) -> None:
    original = CORRECTOR_YAML.read_text()
    path = tmp_path / "corrector.yaml"
    path.write_text(original)
    matrix = np.diag([1e5, 1.1e5, 5e5, 1.2e3, 5e3, 900.0])
    matrix[2, 3] = matrix[3, 2] = 10.0
    cli.write_matrix(path, matrix, ["first note"])
    once = path.read_text()
    cli.write_matrix(path, matrix, ["first note"])
    assert path.read_text() == once

    def outside(text: str) -> list[str]:
        return [
            ln
            for ln in text.splitlines()
            if not ln.lstrip().startswith((cli.CALIBRATED_TAG, "matrix:", "- ["))
        ]

    assert outside(once) == outside(original)
    assert "  # [calibrated] first note" in once.splitlines()
    loaded = FootStiffnessConfig.from_yaml(path, "foot_stiffness")
    np.testing.assert_allclose(loaded.stiffness(), matrix, rtol=1e-6)


def test_matrix_edit_refuses_a_non_spd_matrix(tmp_path: Path) -> None:
    path = tmp_path / "corrector.yaml"
    path.write_text(CORRECTOR_YAML.read_text())
    before = path.read_text()
    bad = np.diag([1e5, 1e5, 4e5, 1e3, 4e3, -1.0])
    with pytest.raises(ValueError, match="positive definite"):
        cli.write_matrix(path, bad, [])
    assert path.read_text() == before
    with pytest.raises(ValueError, match="foot_stiffness"):
        cli.replace_matrix("lmn:\n  gain: 1\n", bad, [])


@pytest.mark.slow
def test_cli_writes_a_loadable_matrix(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "corrector.yaml"
    path.write_text(CORRECTOR_YAML.read_text())
    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    args = parser.parse_args(["foot", "--write", "--json", "--config", str(path)])
    # without --chain the contact-only C is written, as before
    assert command.run(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["checks"]["fresh_max_relative_error"] < 0.03
    assert abs(report["checks"]["vertical_fit_vs_direct"]) < 0.01
    assert report["written_matrix"] == "contact" and "chain" not in report
    loaded = FootStiffnessConfig.from_yaml(path, "foot_stiffness").stiffness()
    np.testing.assert_allclose(loaded, report["standing"]["stiffness"], rtol=1e-6, atol=1e-9)


# --------------------------------------------------------------------------- whole robot


@pytest.mark.slow
def test_rig_sink_matches_the_standing_robot(rig: fc.Rig) -> None:
    # the robot standing still on both feet: per-foot contact force and sole-centre sink
    model = robot.load_model()
    ids = robot.RobotIds.from_model(model)
    data = mujoco.MjData(model)
    torso_height = 0.77
    for j, side in enumerate(robot.SIDES):
        foot = np.array([0.0, 0.09 if side == "left" else -0.09, -torso_height])
        q = leg_ik(side, foot, np.eye(3))
        data.qpos[ids.joint_qpos[j]] = q
        data.ctrl[ids.actuator_ids[j]] = q
    data.qpos[ids.root_qpos + 2] = torso_height + 1e-4
    mujoco.mj_forward(model, data)
    for _ in range(1500):
        mujoco.mj_step(model, data)
    for j, side in enumerate(robot.SIDES):
        force = float(robot.contact_wrench(model, data, ids, side)[2])
        sink = -float(data.site_xpos[ids.sole_centre_sites[j], 2])
        assert fc.vertical_sink(rig, force) == pytest.approx(sink, rel=0.01)  # measured 0.1 %


# --------------------------------------------------------------------------- closed chain


def test_scaled_mirror_and_energy_error_by_hand() -> None:
    k = np.array([[4.0, 2.0], [2.0, 9.0]])
    np.testing.assert_allclose(sf.scaled(k), [[1.0, 1.0 / 3.0], [1.0 / 3.0, 1.0]])
    with pytest.raises(ValueError, match="diagonal"):
        sf.scaled(np.diag([1.0, 0.0]))
    left = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    left[0, 4] = left[4, 0] = 1.0  # x-beta: even under the mirror
    left[1, 3] = left[3, 1] = -1.0  # y-alpha: both odd, even product
    left[0, 5] = left[5, 0] = 1.5  # x-gamma: odd, flips sign
    right = left.copy()
    right[0, 5] = right[5, 0] = -1.5
    assert cc.mirror_deviation(left, right) == pytest.approx(0.0)
    assert cc.mirror_deviation(left, left) == pytest.approx(2 * 1.5 / np.sqrt(6.0))
    # K = diag(4, 1): e = (0, 1) on p = (2, 0): sqrt((1/1) / (4/4)) = 1
    assert cc.energy_error(np.diag([4.0, 1.0]), [2.0, 0.0], [2.0, 1.0]) == pytest.approx(1.0)


@pytest.fixture(scope="module")
def chain_rig() -> cc.ChainRig:
    return cc.ChainRig()


@pytest.fixture(scope="module")
def chain(chain_rig: cc.ChainRig) -> cc.ChainCalibration:
    return cc.calibrate_chain(chain_rig)


@pytest.mark.slow
def test_chain_stiffness_is_spd_and_softer_than_the_contact(
    chain: cc.ChainCalibration, cal: fc.StiffnessCalibration
) -> None:
    k = chain.stiffness
    for matrix in (k, chain.for_corrector):
        np.testing.assert_array_equal(matrix, matrix.T)
        assert np.all(np.linalg.eigvalsh(matrix) > 0.0)
    # series compliance: drives and chain add compliance to the cubes', never remove it
    assert np.all(np.diag(k) < np.diag(cal.stiffness))
    assert np.all(np.diag(chain.compliance()) >= np.diag(cal.compliance()))
    np.testing.assert_array_equal(np.diag(chain.for_corrector), np.diag(k))
    assert np.all(chain.for_corrector[2, [0, 1, 3, 4, 5]] == 0.0)
    # the leg couples a foot shift with its tilt: x-beta and y-alpha
    pairs = {(i, j) for i, j, _ in chain.couplings}
    assert {(0, 4), (1, 3)} <= pairs


@pytest.mark.slow
def test_chain_predicts_a_fresh_combined_offset(
    chain_rig: cc.ChainRig, chain: cc.ChainCalibration
) -> None:
    # every DOF at once, none at a calibration step, signs unlike the CLI's check
    offset = np.array([-0.4e-3, 0.7e-3, 0.3e-3, -0.004, 0.002, -0.003])
    predicted, measured = cc.predict_and_measure_chain(chain_rig, chain, offset)
    assert np.linalg.norm(measured[:3] - predicted[:3]) < 0.15 * np.linalg.norm(measured[:3])
    assert np.linalg.norm(measured[3:] - predicted[3:]) < 0.15 * np.linalg.norm(measured[3:])


@pytest.mark.slow
def test_pushing_one_foot_down_loads_it_and_unloads_the_other(chain_rig: cc.ChainRig) -> None:
    series = chain_rig.response([0.0, 0.0, -1e-3, 0.0, 0.0, 0.0], "left")
    change = chain_rig.measure(series)
    assert change[0, 2] > 5.0  # N: the ground pushes back harder (dF = -K dS, K > 0)
    # the weight does not change: what one foot gains the other loses
    assert abs(change[0, 2] + change[1, 2]) < 0.1 * change[0, 2]
    with pytest.raises(ValueError, match="side"):
        chain_rig.response(np.zeros(6), "middle")
    with pytest.raises(ValueError, match="offset"):
        chain_rig.response(np.zeros(5))


@pytest.mark.slow
def test_right_foot_mirrors_the_left(chain_rig: cc.ChainRig, chain: cc.ChainCalibration) -> None:
    right = cc.calibrate_chain(chain_rig, "right")
    assert cc.mirror_deviation(chain.stiffness, right.stiffness) < 0.05


@pytest.mark.slow
def test_chain_calibration_is_reproducible(chain: cc.ChainCalibration) -> None:
    again = cc.calibrate_chain(cc.ChainRig(config=cc.ChainCalibrationConfig(seed=0)))
    np.testing.assert_array_equal(again.stiffness, chain.stiffness)
    # another reset noise: the same robot, nearly the same stiffness
    other = cc.calibrate_chain(cc.ChainRig(config=cc.ChainCalibrationConfig(seed=1)))
    np.testing.assert_allclose(np.diag(other.stiffness), np.diag(chain.stiffness), rtol=0.2)


@pytest.mark.slow
def test_cli_chain_writes_the_chain_matrix(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "corrector.yaml"
    path.write_text(CORRECTOR_YAML.read_text())
    parser = argparse.ArgumentParser()
    command.add_arguments(parser)
    args = parser.parse_args(
        ["foot", "--chain", "--write", "--json", "--config", str(path), "--config-dir", "configs"]
    )
    assert command.run(args) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["written_matrix"] == "chain"
    loaded = FootStiffnessConfig.from_yaml(path, "foot_stiffness").stiffness()
    np.linalg.cholesky(loaded)
    np.testing.assert_allclose(loaded, report["chain"]["for_corrector"], rtol=1e-6, atol=1e-9)
    assert report["chain_checks"]["fresh_force_error"] < 0.15
    assert report["chain"]["mirror_deviation"] < 0.05
