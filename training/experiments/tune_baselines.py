"""``biped tune-baselines``: every analytic mode's gains by one rule and one budget.

Fair baselines for the comparison (issue "PPO residual training"): the paper's corrector
(its time law and the attitude stabiliser), the capture-point stepper of ``paper-step`` (on
the tuned paper corrector) and the Kajita stabiliser (hrpsys gains, made for another robot)
are tuned the same way, on the training distribution, never on
evaluation or validation seeds:

- **search box**: each mode's main gains (:data:`SEARCH`), log-uniform between 1/4 and 4
  times the shipped value;
- **budget**: the shipped setting plus ``candidates - 1`` random points (seeded), each
  walked on the same ``episodes`` episodes: tuning seeds 7000, 7001, ... (disjoint from
  evaluation's 0-5 and validation's 5000+), each seed's scenario and magnitude drawn from
  ``configs/disturbances/training.yaml`` as the env draws them;
- **rule**: the highest mean task score ``stood + steps on plan / planned`` (0-2, the
  validation score of training); ties go to the lower mutual force along l.

The winner is printed (and saved in ``--out``); putting it into ``configs/corrector.yaml``
is a reviewed edit, with the command that found it in a comment.
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from envs.distribution import DisturbanceDistribution
from envs.resources import CONFIG_DIR
from training.common.args import analytic_mode

TUNING_FIRST_SEED = 7000
# mode -> the dotted fields of the corrector config searched (a pair is searched as one)
SEARCH: dict[str, tuple[str, ...]] = {
    "paper": ("lmn.time_law.gain", "lmn.time_law.leak_time", "attitude.kp", "attitude.kd"),
    # the stepper's own settings; the paper's corrector under it keeps its tuned gains
    "paper-step": (
        "stepper.gain",
        "stepper.deadband_x",
        "stepper.deadband_y",
        "stepper.velocity_time_constant",
    ),
    "kajita": (
        "kajita.rot_damping",
        "kajita.rot_time_constant",
        "kajita.pos_damping",
        "kajita.pos_time_constant",
    ),
}
SPAN = 4.0


def shipped_value(correction: dict[str, Any], dotted: str) -> float:
    """A searched field's value in the corrector config mapping (a pair: its first)."""
    node: Any = correction
    for key in dotted.split("."):
        node = node[key]
    return float(node[0] if isinstance(node, list | tuple) else node)


def candidates(
    mode: str, count: int, correction: dict[str, Any], seed: int = 0
) -> list[dict[str, float]]:
    """The shipped setting first, then ``count - 1`` log-uniform points of the box."""
    rng = np.random.default_rng(seed)
    names = list(SEARCH[mode])
    shipped = [shipped_value(correction, name) for name in names]
    points = [dict(zip(names, shipped, strict=True))]
    for _ in range(count - 1):
        factors = np.exp(rng.uniform(-np.log(SPAN), np.log(SPAN), len(names)))
        points.append({n: float(v * f) for n, v, f in zip(names, shipped, factors, strict=True)})
    return points


def _apply(correction: dict[str, Any], setting: dict[str, float]) -> dict[str, Any]:
    """The corrector config mapping with ``setting``'s dotted fields replaced."""
    out = json.loads(json.dumps(correction))
    for dotted, value in setting.items():
        *path, leaf = dotted.split(".")
        node = out
        for key in path:
            node = node[key]
        node[leaf] = [value, value] if isinstance(node[leaf], list) else value
    return out


def _episode(job: tuple[str, dict[str, float], int]) -> dict[str, Any]:
    from envs.correction_stage import CorrectionConfig
    from envs.episode import RunConfig, run_episode

    mode, setting, seed = job
    base = RunConfig.load(CONFIG_DIR)
    correction = CorrectionConfig.from_mapping(_apply(base.correction.to_dict(), setting))
    run = RunConfig(base.robot, base.gait, base.sensing, correction)
    distribution = DisturbanceDistribution.load(CONFIG_DIR / "disturbances" / "training.yaml")
    scenario, _ = distribution.draw(np.random.default_rng([seed, 1]))  # as the env draws
    report = run_episode(run, analytic_mode(mode), seed, scenario)
    return {
        "fell": report.fell,
        "steps_on_plan": report.steps_on_plan,
        "steps_planned": report.steps_planned,
        "mutual_force_l_rms": report.quality["mutual_force_l_rms"],
    }


def tune(mode: str, count: int, episodes: int, workers: int) -> list[dict[str, Any]]:
    """Every candidate's score on the tuning episodes, best first (module docstring)."""
    from envs.episode import RunConfig

    points = candidates(mode, count, RunConfig.load(CONFIG_DIR).correction.to_dict())
    seeds = list(range(TUNING_FIRST_SEED, TUNING_FIRST_SEED + episodes))
    jobs = [(mode, point, seed) for point in points for seed in seeds]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(_episode, jobs))
    rows = []
    for k, point in enumerate(points):
        chunk = results[k * episodes : (k + 1) * episodes]
        stood = float(np.mean([not r["fell"] for r in chunk]))
        steps = float(np.mean([r["steps_on_plan"] / r["steps_planned"] for r in chunk]))
        mutual = float(np.mean([r["mutual_force_l_rms"] for r in chunk]))
        rows.append(
            {"candidate": k, "shipped": k == 0, **point, "stood": stood,
             "score": stood + steps, "mutual_force_l_rms": mutual}
        )  # fmt: skip
    return sorted(rows, key=lambda r: (-r["score"], r["mutual_force_l_rms"]))
