"""Record env runs tick by tick (observations, rewards, flags, every numeric info) to an npz,
and their text infos beside it (``OUT.npz.txt``).

Four arms that reach every stage the refactor moved, with seeded random actions: the foot
group; every observation group with the privileged groups, a 3-frame history, the step and
CoM groups, the capture reward and the fault distribution; learned-only on the severe
distribution; the step channel over paper-step. Run with the checkout under test first on
the path::

    PYTHONPATH=<checkout> python docs/results/house_refactor/env_record.py OUT.npz
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import envs  # noqa: F401  (registers BipedWalk-v0)

ALL_GROUPS = ["attitude", "foot_wrenches", "loading", "phase", "support", "body_rate",
              "analytic_correction", "last_action", "sensor_health"]  # fmt: skip
TRUTH = ["com_error", "capture_point", "contact_forces", "torso_tilt", "push", "feet"]


def numeric(info: dict[str, Any], prefix: str = "") -> dict[str, float]:
    """Every number of an info dict, nested dicts and arrays flattened by key."""
    out: dict[str, float] = {}
    for key, value in sorted(info.items()):
        name = prefix + key
        if isinstance(value, dict):
            out.update(numeric(value, name + "."))
        elif isinstance(value, bool | int | float | np.floating | np.integer):
            out[name] = float(value)
        elif isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            out.update({f"{name}[{i}]": float(x) for i, x in enumerate(value.ravel())})
    return out


def texts_of(info: dict[str, Any]) -> str:
    return repr(sorted((k, v) for k, v in info.items() if isinstance(v, str)))


def record_arm(
    name: str, ticks: int, rows: dict[str, Any], texts: list[str], **fields: Any
) -> None:
    env = gym.make("BipedWalk-v0", **fields).unwrapped
    rng = np.random.default_rng(7)
    observation, info = env.reset(seed=11)
    observations, rewards, terminated, truncated, infos = [observation], [], [], [], []
    texts.append(texts_of(info))
    for _ in range(ticks):
        action = 0.5 * rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32)
        observation, reward, ended, cut, info = env.step(action)
        observations.append(observation)
        rewards.append(reward)
        terminated.append(ended)
        truncated.append(cut)
        infos.append(numeric(info))
        texts.append(texts_of(info))
        if ended or cut:
            observation, info = env.reset()
            observations.append(observation)
    keys = sorted(set().union(*infos))
    rows[f"{name}/obs"] = np.asarray(observations, dtype=np.float64)
    rows[f"{name}/rew"] = np.asarray(rewards, dtype=np.float64)
    rows[f"{name}/term"] = np.asarray(terminated, dtype=np.float64)
    rows[f"{name}/trunc"] = np.asarray(truncated, dtype=np.float64)
    rows[f"{name}/info"] = np.array([[i.get(k, np.nan) for k in keys] for i in infos])
    rows[f"{name}/info_keys"] = np.array(keys)
    env.close()


def main(out: Path) -> None:
    rows: dict[str, Any] = {}
    texts: list[str] = []
    record_arm("hybrid_foot", 2500, rows, texts, mode="hybrid")
    record_arm(
        "hybrid_all", 2500, rows, texts, mode="hybrid",
        action={"groups": ["foot", "step", "com"]},
        observation={"groups": ALL_GROUPS, "privileged": TRUTH, "history": 3},
        reward={"capture": 1.0}, disturbances="disturbances/training_faults.yaml",
    )  # fmt: skip
    record_arm("learned", 2000, rows, texts, mode="learned",
               disturbances="disturbances/training_severe.yaml")  # fmt: skip
    record_arm("paper_step", 2000, rows, texts, mode="hybrid", hybrid_base="paper-step",
               action={"groups": ["step", "com"]})  # fmt: skip
    np.savez(out, **rows)
    Path(f"{out}.txt").write_text("\n".join(texts))
    print("recorded", {k: v.shape for k, v in rows.items() if k.endswith("/obs")})


if __name__ == "__main__":
    main(Path(sys.argv[1]))
