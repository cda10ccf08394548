"""Foot corrections: the paper's lmn corrector (SPEC D1–D9), the attitude stabiliser (S1–S2),
their time law, and the Kajita 2010 / hrpsys stabiliser for comparison.

Pure numpy/scipy + pydantic. Every correction is a world-frame 6-vector
ΔS = (Δx, Δy, Δz, Δα, Δβ, Δγ) added to a planned foot pose; the foot yields along the
excess ground-on-foot wrench (see :mod:`correction.lmn`).
"""

from correction.attitude import AttitudeStabiliser, AttitudeStabiliserConfig, tilt_error
from correction.kajita import KajitaConfig, KajitaStabiliser, wanted_moment_from_cop
from correction.lmn import (
    CorrectorConfig,
    FootStiffnessConfig,
    LmnCorrection,
    LmnCorrector,
    check_stiffness,
    compensated_wrenches,
    compliance_of,
    foot_displacement,
    from_lmn,
    lmn_frame,
    loading_coefficients,
    to_lmn,
)
from correction.time_law import CorrectionIntegrator, TimeLawConfig

__all__ = [
    "AttitudeStabiliser",
    "AttitudeStabiliserConfig",
    "CorrectionIntegrator",
    "CorrectorConfig",
    "FootStiffnessConfig",
    "KajitaConfig",
    "KajitaStabiliser",
    "LmnCorrection",
    "LmnCorrector",
    "TimeLawConfig",
    "check_stiffness",
    "compensated_wrenches",
    "compliance_of",
    "foot_displacement",
    "from_lmn",
    "lmn_frame",
    "loading_coefficients",
    "tilt_error",
    "to_lmn",
    "wanted_moment_from_cop",
]
