"""Tuned paper mode: falls per family at multiples of the current severe level (seeds 100-111)."""
import json, sys
from concurrent.futures import ProcessPoolExecutor
from envs.episode import CONFIG_DIR, RunConfig, run_episode
from envs.scenarios import load_suite
from envs.distribution import scale_scenario
SEEDS = range(100, 112)
FACTORS = [1.0, 1.25, 1.5, 2.0]
FAMILIES = ["tilted_tiles", "stepped_tiles", "heightfield", "push", "mass_errors",
            "drive_errors", "landing_errors", "combined"]
def job(args):
    fam, factor, seed = args
    suite = load_suite(CONFIG_DIR / "scenarios" / "severe.yaml")
    sc = scale_scenario(suite.scenario(f"{fam}_severe"), factor)
    r = run_episode(RunConfig.load(), "paper", seed, sc)
    return fam, factor, seed, bool(r.fell), r.steps_on_plan
if __name__ == "__main__":
    jobs = [(f, x, s) for f in ["drive_errors", "landing_errors", "combined"] for x in FACTORS for s in SEEDS]
    jobs += [("push", x, s) for x in (1.1, 1.15) for s in SEEDS]
    out = open("/work/calib/paper_tuned.jsonl", "a")
    with ProcessPoolExecutor(2) as pool:
        for fam, x, s, fell, steps in pool.map(job, jobs, chunksize=4):
            out.write(json.dumps(dict(family=fam, factor=x, seed=s, fell=fell, steps=steps)) + "\n"); out.flush()
