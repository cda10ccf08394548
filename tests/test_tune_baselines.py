"""The baseline tuning's search: the shipped setting first, a log-uniform box, same seeds."""

from __future__ import annotations

import numpy as np

from envs.correction_stage import CorrectionConfig
from envs.episode import RunConfig
from envs.resources import CONFIG_DIR
from training.experiments.tune_baselines import SEARCH, SPAN, _apply, candidates, shipped_value


def test_candidates_start_with_the_shipped_setting_and_stay_in_the_box() -> None:
    correction = RunConfig.load(CONFIG_DIR).correction.to_dict()
    for mode in SEARCH:
        points = candidates(mode, 40, correction)
        shipped = {name: shipped_value(correction, name) for name in SEARCH[mode]}
        assert points[0] == shipped
        for point in points[1:]:
            for name, value in point.items():
                assert shipped[name] / SPAN <= value <= shipped[name] * SPAN
        assert candidates(mode, 5, correction) == points[:5]  # seeded: the same draws


def test_apply_sets_the_fields_and_keeps_the_rest() -> None:
    correction = RunConfig.load(CONFIG_DIR).correction.to_dict()
    setting = {"lmn.time_law.gain": 3.0, "kajita.rot_damping": 50.0}
    changed = CorrectionConfig.from_mapping(_apply(correction, setting))
    assert changed.lmn.time_law.gain == 3.0
    assert changed.kajita.rot_damping == (50.0, 50.0)
    assert changed.lmn.time_law.leak_time == correction["lmn"]["time_law"]["leak_time"]
    assert np.allclose(
        changed.foot_stiffness.stiffness(),
        CorrectionConfig.from_mapping(correction).foot_stiffness.stiffness(),
    )
