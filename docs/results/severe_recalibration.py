"""The severe recalibration on the tuned paper corrector (configs/scenarios/suite.yaml).

Paper mode, realistic sensors, each family's first severe level (the calibration on the
hand-picked gains) times a factor, on seeds 100-111 (never the evaluation seeds 0-5); one
JSON line per episode (family, factor, seed, fell, steps on plan). Made the records in
``severe_recalibration.jsonl`` (run then as two passes; this is both in one)::

    .venv/bin/python docs/results/severe_recalibration.py runs/severe_recalibration.jsonl
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from envs.distribution import scale_scenario
from envs.episode import RunConfig, run_episode
from envs.scenarios import Scenario

SEEDS = range(100, 112)
FACTORS = (1.0, 1.25, 1.5, 2.0)
# the first severe levels (before the recalibration), as the scenario files had them
FIRST_SEVERE: dict[str, list[dict[str, Any]]] = {
    "tilted_tiles": [{"family": "tiles", "max_tilt_deg": 3.5}],
    "stepped_tiles": [{"family": "tiles", "max_step_m": 0.0055}],
    "heightfield": [{"family": "heightfield", "amplitude_m": 0.008}],
    "push": [{"family": "push", "force_n": 135.0, "duration_s": 0.1,
              "start_window_s": [3.0, 12.0]}],
    "mass_errors": [{"family": "mass_errors", "added_mass_kg": 12.0, "com_offset_m": 0.08,
                     "inertia_fraction": 0.6}],
    "drive_errors": [{"family": "drive_errors", "servo_lag_s": 0.115, "kp_scale": 1.0,
                      "spread_fraction": 0.1}],
    "landing_errors": [{"family": "landing_errors", "position_m": 0.009, "height_m": 0.0035,
                        "tilt_deg": 1.75, "yaw_deg": 1.75}],
    "combined": [
        {"family": "tiles", "max_tilt_deg": 1.75, "max_step_m": 0.0025},
        {"family": "push", "force_n": 90.0, "duration_s": 0.1, "start_window_s": [3.0, 12.0]},
        {"family": "mass_errors", "added_mass_kg": 5.0, "com_offset_m": 0.025,
         "inertia_fraction": 0.25},
    ],
}  # fmt: skip
# x2 would make the inertia error 120 %, not a valid model; pushes are a cliff: refined
EXTRA_FACTORS = {"mass_errors": (1.0, 1.25, 1.5), "push": (*FACTORS, 1.1, 1.15)}


def episode(job: tuple[str, float, int]) -> dict[str, Any]:
    family, factor, seed = job
    first = Scenario.from_mapping({"name": f"{family}_severe", "families": FIRST_SEVERE[family]})
    record = run_episode(RunConfig.load(), "paper", seed, scale_scenario(first, factor))
    return {"family": family, "factor": factor, "seed": seed, "fell": bool(record.fell),
            "steps": record.steps_on_plan}  # fmt: skip


def main(out: str) -> None:
    jobs = [
        (family, factor, seed)
        for family in FIRST_SEVERE
        for factor in EXTRA_FACTORS.get(family, FACTORS)
        for seed in SEEDS
    ]
    with open(out, "a") as records, ProcessPoolExecutor(2) as pool:
        for row in pool.map(episode, jobs, chunksize=4):
            records.write(json.dumps(row) + "\n")
            records.flush()


if __name__ == "__main__":
    main(sys.argv[1])
