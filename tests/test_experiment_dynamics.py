"""The running experiment's dynamics are pinned while it runs (``configs/compare/step.yaml``).

Its 15 runs take days across sessions and resume on whatever code main holds then, and its
evaluation walks every contender on that code. A change that moved the simulation, the
estimators, the plan, the reward or the observation in between would make its runs train
on one robot and finish on another, silently. So each arm's env, built from the
experiment's own saved config and config copy (``docs/results/compare-step/compare.json``,
``configs/``), takes a fixed action sequence from a fixed reset, and its observations
(actor and critic parts), rewards and episode ends must equal those the experiment's code
gave (``dynamics_reference.npz`` beside it, written by this module's ``__main__`` at the
commit named in the file, on the code the runs began on: no tick code changed since
e4e48e6). The tolerances absorb a machine's last-bit differences, not a change of
behaviour: a capture-point stepper gain 1.0001 times its value fails it (at step 119),
while the joint velocities perturbed by 1e-13 after the reset move no figure by more than
3e-12 relative through both segments (measured 2026-12-24: the gait contracts them).

If this fails: a change moved what the experiment's runs see. Land it after the experiment
is evaluated, or restart the experiment. Once it is evaluated this module is retired with it.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENT = ROOT / "docs" / "results" / "compare-step"
REFERENCE = EXPERIMENT / "dynamics_reference.npz"
STEPS = 500
FALL = 150
RESET_SEED = 11


def rollouts() -> dict[str, np.ndarray]:
    """Per arm: (STEPS + FALL, obs + 2) rows of observation, reward, episode end."""
    from envs.walk_env import BipedWalkEnv
    from training.experiments.compare_config import CompareConfig

    cfg = CompareConfig.from_mapping(json.loads((EXPERIMENT / "compare.json").read_text()))
    arrays = {}
    for arm in cfg.arms:
        env = BipedWalkEnv(**cfg.train_config(arm, EXPERIMENT / "configs").env_fields())
        observation, _ = env.reset(seed=RESET_SEED)
        draw = np.random.default_rng(0).uniform
        shape = env.action_space.shape
        # small actions (the stepper and the corrector at work), then large (a fall, a reset)
        actions = np.concatenate([draw(-0.2, 0.2, (STEPS, *shape)), draw(-1, 1, (FALL, *shape))])
        rows = []
        for action in actions:
            observation, reward, terminated, truncated, _ = env.step(action)
            rows.append([*observation, reward, float(terminated or truncated)])
            if terminated or truncated:
                observation, _ = env.reset()
        arrays[arm.name] = np.asarray(rows, dtype=np.float64)
    return arrays


def _first_moved(rows: np.ndarray, want: np.ndarray, rtol: float) -> str | None:
    moved = np.argwhere(~np.isclose(rows, want, rtol=rtol, atol=1e-9))
    if not moved.size:
        return None
    step, column = moved[0]
    return f"step {step}, column {column}: {want[step, column]!r} -> {rows[step, column]!r}"


@pytest.mark.skipif(not REFERENCE.is_file(), reason="no experiment running (no reference)")
def test_each_arm_sees_the_dynamics_the_experiment_began_with() -> None:
    """The walk under small actions to within 1e-6 (a machine's last bits stay far below: the
    gait contracts them); the fall under large actions and the reset after it to within
    1e-3 and at the same step (a fall amplifies last bits; a change of the reset shows at
    once in the fresh episode)."""
    reference = np.load(REFERENCE)
    now = rollouts()
    assert sorted(now) == sorted(k for k in reference.files if k != "commit")
    for arm, rows in now.items():
        want = reference[arm]
        assert rows.shape == want.shape, arm
        for segment, rtol in ((slice(0, STEPS), 1e-6), (slice(STEPS, None), 1e-3)):
            moved = _first_moved(rows[segment], want[segment], rtol)
            assert moved is None, (
                f"{arm}, {'walk' if segment.start == 0 else 'fall'} segment, {moved}: the "
                "experiment's runs would see another robot (this module's docstring)"
            )
        assert np.array_equal(rows[:, -1], want[:, -1]), f"{arm}: the episode ends moved"
    # the rollout reaches a fall and the reset after it (hybrid_foot's bounded residual over
    # paper holds through the large actions)
    assert now["hybrid_step"][:, -1].any() and now["learned"][:, -1].any()


if __name__ == "__main__":  # python tests/test_experiment_dynamics.py: write the reference
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
    ).stdout.strip()
    np.savez_compressed(REFERENCE, commit=np.array(commit), **rollouts())
    print(f"wrote {REFERENCE.relative_to(ROOT)} at {commit}")
