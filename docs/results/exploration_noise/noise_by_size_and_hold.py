"""As noise_by_group.py, every group noisy: white noise of smaller stds, and PPO's initial
std held for several ticks (README.md)."""

import sys

import numpy as np

from envs.walk_env import BipedWalkEnv

CONDITIONS = {  # std, ticks a draw is held
    "white 0.05": (0.05, 1),
    "white 0.02": (0.02, 1),
    "held20 0.135": (0.135, 20),
    "held5 0.135": (0.135, 5),
}


def main(n_episodes: int) -> None:
    env = BipedWalkEnv(
        mode="hybrid", hybrid_base="paper-step", action={"groups": ["foot", "step", "com"]}
    )
    for name, (std, hold) in CONDITIONS.items():
        lengths, falls = [], 0
        for episode in range(n_episodes):
            rng = np.random.default_rng(1000 + episode)
            env.reset(seed=123456 + episode)
            ticks = 0
            action = np.zeros(17, np.float32)
            while True:
                if ticks % hold == 0:
                    action = rng.normal(0, std, 17).astype(np.float32)
                _, _, terminated, truncated, _ = env.step(action)
                ticks += 1
                if terminated or truncated:
                    break
            lengths.append(ticks)
            falls += bool(terminated)
        print(f"{name:13s} falls {falls}/{n_episodes} mean len {np.mean(lengths):.0f}", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 24)
