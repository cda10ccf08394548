"""Paper mode on episodes drawn from each training distribution (README beside this file).

Run from the repository root; one JSON line per episode on stdout."""

import json

import numpy as np

from envs.distribution import DisturbanceDistribution
from envs.episode import RunConfig, run_episode

run = RunConfig.load()
for name in ("training", "training_severe"):
    distribution = DisturbanceDistribution.load(f"configs/disturbances/{name}.yaml")
    rng = np.random.default_rng(20261222)
    for k in range(40):
        scenario, factor = distribution.draw(rng)
        seed = 9000 + k
        report = run_episode(run, "paper", seed, scenario)
        row = {"distribution": name, "scenario": scenario.name, "factor": factor, "seed": seed,
               "fell": report.fell, "ticks": getattr(report, "ticks", None)}  # fmt: skip
        print(json.dumps(row), flush=True)
