"""A shipped model walks its experiment's evaluation episodes again, record for record.

``models/<name>/run_card.json`` names the run it was shipped from (``trained_in.run``); that
run's experiment recorded every evaluation episode it walked (``evaluation/episodes.jsonl``,
on the experiment's config copy). Walking the shipped directory on its own config copy
(``models/<name>/configs``, the robot files ``biped ship`` copied from the run's) must give
the same episodes: the same falls at the same tick, the same steps and double-support
figures. This is what ``biped evaluate --model models/<name>`` reproducing its row of the
report rests on; two episodes a model (a fall and a stand, the first of each the
experiment recorded off flat ground) keep it to a slow test's minute.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from envs.resources import MODELS_DIR

FIGURES = ("fell", "ticks", "steps_taken", "steps_on_plan", "mutual_force_l_rms", "tilt_rms_deg")
# Shipped from an experiment evaluated on code whose numerics have moved since: measured
# 2026-12-24, models/hybrid's tilted_tiles_severe seed 2 falls at tick 1490 against the
# record's 1493 (tilted_tiles_hard seed 0: mutual F_l 33.7644 against 33.7628 N),
# models/learned's tilted_tiles_severe seed 0 at 722 against 729. Strict: when they are
# replaced (the step experiment's models), the entries go, and the test holds them.
EVALUATED_ON_OTHER_CODE = {"hybrid": "compare-full, 280563b", "learned": "compare-full, 280563b"}


def _recorded(model: Path) -> tuple[Path, list[dict]]:
    card = json.loads((model / "run_card.json").read_text())
    run = (model / card["trained_in"]["run"]).resolve()
    experiment = run.parent.parent
    stored = f"model:../runs/{run.name}/{card['trained_in']['checkpoint']}"
    lines = (experiment / "evaluation" / "episodes.jsonl").read_text().splitlines()
    records = [r for r in map(json.loads, filter(None, lines)) if r["contender"] == stored]
    return experiment, records


def _shipped() -> list:
    names = sorted(p.name for p in MODELS_DIR.iterdir() if (p / "run_card.json").is_file())
    return [
        pytest.param(
            name,
            marks=pytest.mark.xfail(
                strict=True, reason=f"evaluated on other code ({EVALUATED_ON_OTHER_CODE[name]})"
            ),
        )
        if name in EVALUATED_ON_OTHER_CODE
        else name
        for name in names
    ]


@pytest.mark.slow
@pytest.mark.parametrize("name", _shipped())
def test_a_shipped_model_walks_its_recorded_episodes_again(name: str, tmp_path: Path) -> None:
    from envs.scenarios import load_suite
    from training.experiments.contenders import model_contender
    from training.experiments.evaluate import run_episodes

    model = MODELS_DIR / name
    experiment, records = _recorded(model)
    assert records, f"{experiment}: no evaluation episode of {name}'s run"
    off_flat = [r for r in records if r["scenario"] != "flat"]
    chosen = [next(r for r in off_flat if r["fell"]), next(r for r in off_flat if not r["fell"])]
    suite = load_suite(experiment / "configs" / "scenarios" / "suite.yaml")
    jobs = [(model_contender(model), suite.scenario(r["scenario"]), r["seed"]) for r in chosen]
    walked = run_episodes(jobs, tmp_path / "episodes.jsonl", config_dir=model / "configs")
    for want, got in zip(chosen, walked, strict=True):
        for figure in FIGURES:
            assert got[figure] == pytest.approx(want[figure], rel=1e-9), (
                f"{name}, {want['scenario']} seed {want['seed']}: {figure} "
                f"{got[figure]!r}, recorded {want[figure]!r}"
            )
