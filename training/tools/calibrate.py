"""``biped calibrate foot``: identify the foot stiffness C of SPEC D9 from the simulated robot.

Loads one foot of the robot on a test rig (:mod:`envs.foot_calibration`) with known wrenches
about the sole centre, measures the sole's deflection, fits the 6x6 tangent stiffness in the
sensor (= sole) frame at the standing load per foot (half the robot's weight) and, for
comparison, at the full weight; prints how diagonal it is, as the paper assumes, and the
fit residuals. Directions that slide (MuJoCo's friction is viscous: x, y, yaw creep) are
regularised as ``C = ω D`` with ω the corrector's time-law gain read from ``--config``.

``--chain`` adds the closed-chain identification (:class:`envs.chain_calibration.ChainRig`):
the standing robot in double support, a commanded offset ΔS of one foot's planned pose,
the change ΔF of its ground-on-foot wrench, ``ΔF = −K_eff ΔS``. On this robot the position
servos are in series with the rubber cubes and softer than them in shear and rotation, so
K_eff, not the contact-only C, is the map D9 needs; both are reported, and ``--chain
--write`` writes K_eff.

``--write`` replaces the ``matrix:`` entry of the ``foot_stiffness`` section of
``--config`` *textually*: only that key's lines (and the ``# [calibrated]`` comment lines
this command wrote before) change; every other line, comment and section is kept byte for
byte. The result is re-read with PyYAML and validated with
:class:`correction.lmn.FootStiffnessConfig` (symmetric positive definite) before the file
is replaced, and every other section is checked to load unchanged.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from correction.lmn import CorrectorConfig, FootStiffnessConfig
from envs import chain_calibration as cc
from envs import foot_calibration as fc
from envs import stiffness_fit as sf
from envs.episode import RunConfig
from envs.robot import RobotConfig
from training.common.provenance import provenance

SECTION = "foot_stiffness"
CALIBRATED_TAG = "# [calibrated]"
# a fresh load on the static DOFs (z, alpha, beta), unlike any calibration increment
FRESH_LOAD = (0.0, 0.0, 7.0, -0.3, 0.6, 0.0)


# --------------------------------------------------------------------------------------
# YAML: textual edit of one key
# --------------------------------------------------------------------------------------


def _number(value: float) -> str:
    # '%e' always has a dot and a signed exponent: PyYAML reads it as a float ('1e5' is a str)
    return "0.0" if value == 0.0 else f"{value:.6e}"


def format_matrix(matrix: ArrayLike, indent: str = "  ") -> list[str]:
    """``matrix:`` as YAML lines, one flow-style row per line."""
    m = np.asarray(matrix, dtype=np.float64)
    lines = [f"{indent}matrix:"]
    lines += [f"{indent}  - [{', '.join(_number(v) for v in row)}]" for row in m]
    return lines


def replace_matrix(text: str, matrix: ArrayLike, comments: list[str]) -> str:
    """``text`` with ``foot_stiffness.matrix`` set to ``matrix`` and ``comments`` above it.

    Only the lines of the ``matrix`` key (its value may span indented lines) and the
    ``# [calibrated]`` lines of the section change. ``ValueError`` if there is no
    ``foot_stiffness`` section.
    """
    lines = text.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if re.match(rf"{SECTION}:\s*(#.*)?$", line))
    except StopIteration:
        raise ValueError(f"config has no top-level {SECTION!r} section") from None
    end = next(
        (i for i in range(start + 1, len(lines)) if re.match(r"[^\s#]", lines[i])), len(lines)
    )
    body = lines[start + 1 : end]
    indents = [match.group(0) for ln in body if (match := re.match(r"(\s+)(?=\S)", ln))]
    indent = indents[0] if indents else "  "
    kept: list[str] = []
    insert_at: int | None = None
    i = 0
    while i < len(body):
        line = body[i]
        if line.strip().startswith(CALIBRATED_TAG):
            i += 1
            continue
        if re.match(rf"{indent}matrix:", line):
            insert_at = len(kept)
            i += 1
            # the value's continuation: deeper-indented lines (blank lines end it)
            while i < len(body) and re.match(rf"{indent}\s+\S", body[i]):
                i += 1
            continue
        kept.append(line)
        i += 1
    if insert_at is None:
        # no matrix key yet: after the last key line of the section
        keys = [k for k, ln in enumerate(kept) if re.match(rf"{indent}\w", ln)]
        insert_at = keys[-1] + 1 if keys else 0
    block = [f"{indent}{CALIBRATED_TAG} {c}".rstrip() for c in comments]
    block += format_matrix(matrix, indent)
    new_body = kept[:insert_at] + block + kept[insert_at:]
    out = [*lines[: start + 1], *new_body, *lines[end:]]
    return "\n".join(out) + ("\n" if text.endswith("\n") else "")


def write_matrix(path: Path, matrix: ArrayLike, comments: list[str]) -> FootStiffnessConfig:
    """Replace ``foot_stiffness.matrix`` in ``path``; validate before writing (module doc)."""
    old_text = path.read_text()
    new_text = replace_matrix(old_text, matrix, comments)
    old, new = yaml.safe_load(old_text) or {}, yaml.safe_load(new_text) or {}
    changed = {k for k in set(old) | set(new) if old.get(k) != new.get(k)} - {SECTION}
    if changed:
        raise ValueError(f"editing {SECTION} would change other sections: {sorted(changed)}")
    others = {k: v for k, v in (old.get(SECTION) or {}).items() if k != "matrix"}
    if others != {k: v for k, v in new[SECTION].items() if k != "matrix"}:
        raise ValueError(f"editing {SECTION}.matrix would change other keys of {SECTION}")
    written = np.array(new[SECTION]["matrix"], dtype=np.float64)
    if not np.allclose(written, np.asarray(matrix), rtol=1e-6, atol=0.0):
        raise ValueError("the written matrix does not read back equal")
    config = FootStiffnessConfig.from_mapping(new[SECTION], source=f"{path} [{SECTION}]")
    path.write_text(new_text)
    return config


# --------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------


def calibration_summary(cal: fc.StiffnessCalibration) -> dict[str, Any]:
    return {
        "preload_n": cal.preload_n,
        "preload_sink_m": cal.preload_sink_m,
        "stiffness": cal.stiffness.tolist(),
        "diagonal": np.diag(cal.stiffness).tolist(),
        "units": list(sf.DOF_UNITS),
        "static_dofs": [sf.DOF_NAMES[d] for d in cal.static_dofs],
        "sliding_dofs": [sf.DOF_NAMES[d] for d in cal.sliding_dofs],
        "creep_damping": {sf.DOF_NAMES[d]: float(cal.damping[d, d]) for d in cal.sliding_dofs},
        "bandwidth_per_s": cal.bandwidth,
        "fit_residual": cal.fit_residual,
        "damping_residual": cal.damping_residual,
        "asymmetry": cal.asymmetry,
        "condition_number": cal.condition_number,
        "off_diagonal_ratio": cal.off_diagonal_ratio,
        "static_off_diagonal_ratio": cal.static_off_diagonal_ratio,
        "cross_coupling": cal.cross_coupling,
        "nonlinearity": cal.nonlinearity,
    }


def calibration_checks(rig: fc.Rig, cal: fc.StiffnessCalibration, step_n: float) -> dict[str, Any]:
    """Independent checks: a fresh load's deflection, a direct vertical force/deflection."""
    predicted, measured = fc.predict_and_measure(rig, cal, FRESH_LOAD)
    static = list(cal.static_dofs)
    errors = np.abs(measured[static] - predicted[static]) / np.abs(predicted[static])
    low = fc.vertical_sink(rig, cal.preload_n - step_n)
    high = fc.vertical_sink(rig, cal.preload_n + step_n)
    direct = 2.0 * step_n / (high - low)
    return {
        "fresh_load": list(FRESH_LOAD),
        "fresh_predicted": predicted.tolist(),
        "fresh_measured": measured.tolist(),
        "fresh_max_relative_error": float(np.max(errors)),
        "direct_vertical_tangent_n_per_m": direct,
        "direct_vertical_secant_n_per_m": cal.preload_n / cal.preload_sink_m,
        "vertical_fit_vs_direct": float(cal.stiffness[2, 2] / direct - 1.0),
    }


def _matrix_text(m: NDArray[np.float64]) -> str:
    names = "".join(f"{n:>12}" for n in sf.DOF_NAMES)
    rows = [f"{'':>6}{names}"]
    for name, row in zip(sf.DOF_NAMES, m, strict=True):
        rows.append(f"{name:>6}" + "".join(f"{v:12.4g}" for v in row))
    return "\n".join(rows)


def print_calibration(report: dict[str, Any]) -> None:
    st, full, checks = report["standing"], report["full_weight"], report["checks"]
    print(f"foot rig: {report['rig']}; robot mass {report['robot_mass_kg']:.2f} kg")
    print(
        f"tangent stiffness C at {st['preload_n']:.1f} N per foot (half the weight), about the "
        f"sole centre, sensor axes; rows/cols x y z (N/m) alpha beta gamma (N·m/rad):"
    )
    print(_matrix_text(np.array(st["stiffness"])))
    print(f"sink under the preload: {st['preload_sink_m'] * 1e3:.4f} mm")
    if st["sliding_dofs"]:
        damping = ", ".join(f"{k} {v:.4g}" for k, v in st["creep_damping"].items())
        print(
            f"sliding (no static equilibrium, viscous creep): {', '.join(st['sliding_dofs'])}; "
            f"creep damping D: {damping} (N·s/m, N·m·s/rad); regularised C = ω D, "
            f"ω = {st['bandwidth_per_s']:g} 1/s"
        )
    print(
        f"diagonality: off-diagonal ratio {st['off_diagonal_ratio']:.2e} (static block, raw: "
        f"{st['static_off_diagonal_ratio']:.2e}); cross coupling sliding->static "
        f"{st['cross_coupling']:.2e}"
    )
    print(
        f"fit: residual {st['fit_residual']:.2e} (energy norm), asymmetry before "
        f"symmetrising {st['asymmetry']:.2e}, ± nonlinearity {st['nonlinearity']:.2e}, "
        f"creep-fit residual {st['damping_residual']:.2e}; condition number "
        f"{st['condition_number']:.4g}"
    )
    print(
        f"checks: fresh load {checks['fresh_load']} predicted within "
        f"{checks['fresh_max_relative_error'] * 100:.2f} %; vertical tangent direct "
        f"{checks['direct_vertical_tangent_n_per_m']:.5g} N/m vs fit "
        f"({checks['vertical_fit_vs_direct'] * 100:+.3f} %); secant "
        f"{checks['direct_vertical_secant_n_per_m']:.5g} N/m"
    )
    ratio = np.array(full["diagonal"]) / np.array(st["diagonal"]) - 1.0
    print(
        f"at the full weight ({full['preload_n']:.1f} N) the diagonal changes by "
        + ", ".join(f"{n} {r * 100:+.1f} %" for n, r in zip(sf.DOF_NAMES, ratio, strict=True))
    )
    placeholder = np.array(report["placeholder_diagonal"])
    print(
        "identified / placeholder diagonal: "
        + ", ".join(
            f"{n} {r:.2f}"
            for n, r in zip(sf.DOF_NAMES, np.array(st["diagonal"]) / placeholder, strict=True)
        )
    )
    if report.get("written"):
        print(f"wrote {report['written']} [{SECTION}].matrix (textual edit, comments kept)")


def calibration_comments(report: dict[str, Any]) -> list[str]:
    st = report["standing"]
    diag = ", ".join(f"{v:.4g}" for v in st["diagonal"])
    sliding = ", ".join(st["sliding_dofs"]) or "none"
    return [
        f"written by `biped calibrate foot --write` ({report['side']} foot rig,",
        f"envs/foot_calibration.py): tangent stiffness at {st['preload_n']:.1f} N (half the",
        f"{report['robot_mass_kg']:.1f} kg weight), about the sole centre, sensor axes.",
        f"diag {diag};",
        f"off-diagonal ratio {st['off_diagonal_ratio']:.1e} (entries below 1e-9 of sqrt(Cii Cjj)",
        f"written as 0), fit residual {st['fit_residual']:.1e}, condition number "
        f"{st['condition_number']:.0f}.",
        f"Sliding DOFs ({sliding}) creep (MuJoCo friction is viscous): C = w D with",
        f"w = {st['bandwidth_per_s']:g} 1/s (lmn.time_law.gain) and the measured creep damping D.",
    ]


# a fresh combined offset (m, rad) unlike any chain trial: every DOF at once, none at its step
FRESH_OFFSET = (0.5e-3, 0.5e-3, -0.5e-3, 0.003, 0.003, 0.003)


def chain_summary(
    chain: cc.ChainCalibration, contact: NDArray[np.float64], mirror: cc.ChainCalibration | None
) -> dict[str, Any]:
    """JSON-ready figures of a closed-chain calibration, compared with the contact-only C."""
    k = chain.stiffness
    eigenvalues, eigenvectors = np.linalg.eigh(sf.scaled(k))
    soft = eigenvectors[:, 0] / np.sqrt(np.diag(k))  # back to physical units (m, rad)
    soft = soft / np.max(np.abs(soft[:3])) if np.any(soft[:3]) else soft
    series = np.linalg.eigvalsh(chain.compliance() - np.linalg.inv(contact))
    own_axis = np.diag(chain.cross) / np.diag(chain.raw)
    deviation = None
    if mirror is not None:
        left, right = (k, mirror.stiffness) if chain.side == "left" else (mirror.stiffness, k)
        deviation = cc.mirror_deviation(left, right)
    return {
        "side": chain.side,
        "hold_s": chain.hold_s,
        "average_s": chain.average_s,
        "stiffness": k.tolist(),
        "diagonal": np.diag(k).tolist(),
        "for_corrector": chain.for_corrector.tolist(),
        "for_corrector_condition_number": float(np.linalg.cond(chain.for_corrector)),
        "raw": chain.raw.tolist(),
        "couplings": [
            {"pair": f"{sf.DOF_NAMES[i]}-{sf.DOF_NAMES[j]}", "ratio": r}
            for i, j, r in chain.couplings
        ],
        "off_diagonal_ratio": chain.off_diagonal_ratio,
        "condition_number": chain.condition_number,
        "asymmetry": chain.asymmetry,
        "fit_residual": chain.fit_residual,
        "nonlinearity": chain.nonlinearity,
        "soft_mode": {"scaled_eigenvalue": float(eigenvalues[0]), "direction": soft.tolist()},
        "contact_diagonal": np.diag(contact).tolist(),
        "diagonal_over_contact": (np.diag(k) / np.diag(contact)).tolist(),
        "min_eig_compliance_minus_contact": float(series[0]),
        "creep": {
            f"{hold:g}": {name: np.diag(m).tolist() for name, m in maps.items()}
            for hold, maps in chain.creep.items()
        },
        "cross": chain.cross.tolist(),
        "cross_over_own_diagonal": own_axis.tolist(),
        "mirror_deviation": deviation,
    }


def chain_checks(rig: cc.ChainRig, chain: cc.ChainCalibration) -> dict[str, Any]:
    predicted, measured = cc.predict_and_measure_chain(rig, chain, FRESH_OFFSET)
    error = measured - predicted
    return {
        "fresh_offset": list(FRESH_OFFSET),
        "fresh_predicted": predicted.tolist(),
        "fresh_measured": measured.tolist(),
        "fresh_force_error": float(np.linalg.norm(error[:3]) / np.linalg.norm(predicted[:3])),
        "fresh_moment_error": float(np.linalg.norm(error[3:]) / np.linalg.norm(predicted[3:])),
    }


def print_chain(report: dict[str, Any]) -> None:
    ch, checks = report["chain"], report["chain_checks"]
    print()
    print(
        f"closed-chain K_eff ({ch['side']} foot of the standing robot, double support): "
        f"dF = -K_eff dS, dS the commanded sole offset; mean over a {ch['hold_s']:g} s hold "
        f"after a raised-cosine ramp; sole frame, about the sole centre:"
    )
    print(_matrix_text(np.array(ch["stiffness"])))
    print(
        "for D9 (K_eff's diagonal, as the paper takes C diagonal in the sensor frame; the "
        "leg's couplings raised the yaw moment and slip in closed loop; condition number "
        f"{ch['for_corrector_condition_number']:.4g}):"
    )
    print(_matrix_text(np.array(ch["for_corrector"])))
    print(
        "K_eff / contact C diagonal: "
        + ", ".join(
            f"{n} {r:.3f}" for n, r in zip(sf.DOF_NAMES, ch["diagonal_over_contact"], strict=True)
        )
        + f"; min eig(K_eff^-1 - C^-1) {ch['min_eig_compliance_minus_contact']:.3g} "
        "(>= 0: series compliance)"
    )
    couplings = ", ".join(f"{c['pair']} {c['ratio']:+.2f}" for c in ch["couplings"]) or "none"
    soft = ", ".join(f"{v:+.3g}" for v in ch["soft_mode"]["direction"])
    print(
        f"couplings kept (K_ij/sqrt(K_ii K_jj)): {couplings}; condition number "
        f"{ch['condition_number']:.4g}; softest scaled mode "
        f"{ch['soft_mode']['scaled_eigenvalue']:.3f} along dS ~ ({soft}) (m, rad)"
    )
    print(
        f"fit: residual {ch['fit_residual']:.2e} (energy norm), asymmetry {ch['asymmetry']:.2e}, "
        f"± nonlinearity {ch['nonlinearity']:.2e}"
    )
    print("creep and sway: K_eff diagonal vs hold time (mean over the hold | last 0.03 s):")
    for hold, maps in ch["creep"].items():
        mean = " ".join(f"{v:9.4g}" for v in maps["mean"])
        instant = " ".join(f"{v:9.4g}" for v in maps["instant"])
        print(f"  {float(hold):5.2f} s  {mean}  |  {instant}")
    ratios = ", ".join(
        f"{n} {r:+.2f}" for n, r in zip(sf.DOF_NAMES, ch["cross_over_own_diagonal"], strict=True)
    )
    print(f"other foot: its dF_i / the perturbed foot's dF_i (offset along i): {ratios}")
    if ch["mirror_deviation"] is not None:
        print(f"right foot vs mirrored left: max scaled deviation {ch['mirror_deviation']:.2e}")
    print(
        f"check: fresh offset {checks['fresh_offset']} predicted within "
        f"{checks['fresh_force_error'] * 100:.1f} % (force), "
        f"{checks['fresh_moment_error'] * 100:.1f} % (moment)"
    )


def chain_comments(report: dict[str, Any]) -> list[str]:
    ch = report["chain"]
    diag = ", ".join(f"{v:.4g}" for v in ch["diagonal"])
    ratio = ", ".join(f"{v:.2f}" for v in ch["diagonal_over_contact"])
    couplings = ", ".join(f"{c['pair']} {c['ratio']:+.2f}" for c in ch["couplings"])
    text = (
        "written by `biped calibrate foot --chain --write` (envs/chain_calibration.py, "
        f"ChainRig): closed-chain K_eff of the standing robot, {ch['side']} foot: "
        f"dF = -K_eff dS for a commanded sole offset dS, mean over a {ch['hold_s']:g} s hold, "
        "sole frame, about the sole centre. The servos are in series with the cubes and "
        "softer in shear and rotation, so this, not the contact-only C, is what D9 sees. "
        f"diag {diag}; K_eff/C diag {ratio}; couplings {couplings}; "
        f"fit residual {ch['fit_residual']:.1e}. Written: its diagonal, as the paper takes C "
        "diagonal in the sensor frame (kept, the leg's couplings raised the yaw moment and "
        "the slip; the z-alpha one, the whole robot rolling about the other foot, rocked it)."
    )
    return textwrap.wrap(text, width=80, break_on_hyphens=False)


def calibrate_foot(
    *,
    config: Path,
    robot: Path,
    side: str,
    preload_n: float | None = None,
    bandwidth: float | None = None,
    chain: bool = False,
    config_dir: Path | None = None,
    seed: int = 0,
    hold_s: float = 0.15,
    write: bool = False,
) -> dict[str, Any]:
    """``biped calibrate``'s job: the foot stiffness C of D9 identified on the contact rig
    (standing and full weight), and with ``chain`` through the closed kinematic chain in
    the simulated robot; ``write`` puts the matrix into ``config`` (the corrector's file).
    Returns the report that the command prints (or dumps as JSON).

    Raises
    ------
    FileNotFoundError
        ``config`` does not exist.
    """
    config_path = Path(config)
    if not config_path.exists():
        raise FileNotFoundError(f"corrector config not found: {config_path}")
    robot_path = Path(robot)
    robot_cfg = RobotConfig.from_yaml(robot_path) if robot_path.exists() else RobotConfig()
    if bandwidth is None:
        bandwidth = CorrectorConfig.from_yaml(config_path, "lmn").time_law.gain
    settings = fc.CalibrationConfig(preload_n=preload_n, bandwidth=bandwidth)
    rig = fc.build_foot_rig(robot_cfg, side)
    standing = fc.calibrate(rig, settings)
    full = fc.calibrate(rig, settings, preload_n=2.0 * fc.default_preload(rig))
    report: dict[str, Any] = {
        "rig": rig.description,
        "side": side,
        "robot_mass_kg": rig.robot_mass,
        "standing": calibration_summary(standing),
        "full_weight": calibration_summary(full),
        "checks": calibration_checks(rig, standing, settings.force_step_n),
        "placeholder_diagonal": list(FootStiffnessConfig().diagonal),
        "provenance": provenance(config_path.parent),
    }
    written = standing.stiffness
    comments = calibration_comments
    if chain:
        config_dir = Path(config_dir) if config_dir else config_path.parent
        chain_cfg = cc.ChainCalibrationConfig(seed=seed, hold_s=hold_s, average_s=hold_s)
        chain_rig = cc.ChainRig(RunConfig.load(config_dir), chain_cfg)
        closed = cc.calibrate_chain(chain_rig, side)
        other = cc.calibrate_chain(chain_rig, "right" if side == "left" else "left")
        report["chain"] = chain_summary(closed, standing.stiffness, other)
        report["chain_checks"] = chain_checks(chain_rig, closed)
        written = closed.for_corrector
        comments = chain_comments
    if write:
        loaded = write_matrix(config_path, written, comments(report))
        np.linalg.cholesky(loaded.stiffness())
        report["written"] = str(config_path)
        report["written_matrix"] = "chain" if chain else "contact"
    return report
