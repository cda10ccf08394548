"""The paper's corrector in the loop (slow): it must lower what it exists to lower."""

from __future__ import annotations

from pathlib import Path

import pytest

from envs.episode import RunConfig, run_episode
from envs.scenarios import load_suite

SCENARIOS = Path(__file__).resolve().parents[1] / "configs" / "scenarios"


@pytest.mark.slow
def test_paper_mode_lowers_the_mutual_loading_under_landing_errors() -> None:
    """SPEC D4: on the same seeded landing errors, the lmn corrector cuts the RMS of
    |F_l,new − F_l,old| (truth) against the uncorrected programmed walk."""
    scenario = load_suite(SCENARIOS / "landing_errors.yaml").scenario("landing_errors_mild")
    run = RunConfig.load()
    open_loop = run_episode(run, "open-loop", 0, scenario, seconds=8.0, stop_on_fall=False)
    paper = run_episode(run, "paper", 0, scenario, seconds=8.0, stop_on_fall=False)
    assert paper.quality["double_support_phases"] >= 8
    assert paper.quality["mutual_force_l_rms"] < 0.8 * open_loop.quality["mutual_force_l_rms"]
    assert not paper.fell
