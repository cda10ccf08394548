"""Training-distribution episodes of hybrid over paper-step (foot, step, com) under
exploration noise added to a zero residual, the same episodes under each condition; prints
each condition's falls and mean length (README.md).

    python docs/results/exploration_noise/noise_falls.py by_group [24]
    python docs/results/exploration_noise/noise_falls.py by_size_and_hold [24]
"""

import sys

import numpy as np

from envs.walk_env import BipedWalkEnv

PPO_START = 0.135  # exp(-2): PPO's initial exploration std (policy.log_std_init)
GROUPS = {"foot": slice(0, 12), "step": slice(12, 15), "com": slice(15, 17)}
EVERY = ["foot", "step", "com"]
# name: (noisy groups, std, ticks a draw is held)
CONDITION_SETS = {
    "by_group": {
        "none": ([], PPO_START, 1),
        "all": (EVERY, PPO_START, 1),
        "foot": (["foot"], PPO_START, 1),
        "step": (["step"], PPO_START, 1),
        "com": (["com"], PPO_START, 1),
    },
    "by_size_and_hold": {
        "white 0.05": (EVERY, 0.05, 1),
        "white 0.02": (EVERY, 0.02, 1),
        "held20 0.135": (EVERY, PPO_START, 20),
        "held5 0.135": (EVERY, PPO_START, 5),
    },
}


def noise(rng: np.random.Generator, groups: list[str], std: float) -> np.ndarray:
    """One draw on ``groups``' entries (by group, in order), zero elsewhere."""
    if groups == EVERY:
        return rng.normal(0, std, 17).astype(np.float32)
    action = np.zeros(17, np.float32)
    for group in groups:
        part = GROUPS[group]
        action[part] = rng.normal(0, std, part.stop - part.start)
    return action


def main(conditions: str, n_episodes: int) -> None:
    env = BipedWalkEnv(mode="hybrid", hybrid_base="paper-step", action={"groups": EVERY})
    for name, (groups, std, hold) in CONDITION_SETS[conditions].items():
        lengths, falls = [], 0
        for episode in range(n_episodes):
            rng = np.random.default_rng(1000 + episode)
            env.reset(seed=123456 + episode)
            ticks, action = 0, np.zeros(17, np.float32)
            while True:
                if ticks % hold == 0:
                    action = noise(rng, groups, std)
                _, _, terminated, truncated, _ = env.step(action)
                ticks += 1
                if terminated or truncated:
                    break
            lengths.append(ticks)
            falls += bool(terminated)
        print(f"{name:13s} falls {falls}/{n_episodes} mean len {np.mean(lengths):.0f}", flush=True)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 24)
