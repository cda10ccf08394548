import json, sys
import numpy as np
from envs.distribution import DisturbanceDistribution
from envs.episode import RunConfig, run_episode
run = RunConfig.load()
for name in ("training", "training_severe"):  # from the repository root
    dist = DisturbanceDistribution.load(f"configs/disturbances/{name}.yaml")
    rng = np.random.default_rng(20261222)
    for k in range(40):
        scenario, factor = dist.draw(rng)
        seed = 9000 + k
        rep = run_episode(run, "paper", seed, scenario)
        print(json.dumps({"distribution": name, "scenario": scenario.name, "factor": factor, "seed": seed, "fell": rep.fell, "ticks": getattr(rep, "ticks", None)}), flush=True)
