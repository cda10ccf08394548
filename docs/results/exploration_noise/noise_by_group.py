"""Training-distribution episodes of hybrid over paper-step (foot, step, com) under white
exploration noise on a subset of the action's groups, the same episodes under each
condition; prints each condition's falls and mean length (README.md)."""

import sys

import numpy as np

from envs.walk_env import BipedWalkEnv

STD = 0.135  # exp(-2): PPO's initial exploration std (policy.log_std_init)
GROUPS = {"foot": slice(0, 12), "step": slice(12, 15), "com": slice(15, 17)}
CONDITIONS = {
    "none": [],
    "all": ["foot", "step", "com"],
    "foot": ["foot"],
    "step": ["step"],
    "com": ["com"],
}


def main(n_episodes: int) -> None:
    env = BipedWalkEnv(
        mode="hybrid", hybrid_base="paper-step", action={"groups": ["foot", "step", "com"]}
    )
    for name, noisy in CONDITIONS.items():
        lengths, falls = [], 0
        for episode in range(n_episodes):
            rng = np.random.default_rng(1000 + episode)
            env.reset(seed=123456 + episode)
            ticks = 0
            while True:
                action = np.zeros(17, np.float32)
                for group in noisy:
                    part = GROUPS[group]
                    action[part] = rng.normal(0, STD, part.stop - part.start)
                _, _, terminated, truncated, _ = env.step(action)
                ticks += 1
                if terminated or truncated:
                    break
            lengths.append(ticks)
            falls += bool(terminated)
        print(f"{name:5s} falls {falls}/{n_episodes} mean len {np.mean(lengths):.0f}", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 24)
