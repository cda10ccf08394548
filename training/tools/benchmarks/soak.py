"""``biped bench soak``: a long run of the env holds (issue 24): no growth, no slowdown.

Steps one ``BipedWalkEnv`` per mode in turn (``paper``, ``paper-step``, ``kajita``,
``hybrid`` with random actions, ``learned`` with random actions at a tenth of the unit,
``open-loop``), each on the training distribution of disturbances with its resets, until
``--steps`` env steps in all, in ``--chunks`` equal chunks; after each chunk the process's
resident memory (``/proc/self/statm``, the current RSS, not the peak) and the chunk's steps
per second are recorded. Reported: RSS at the start (after the first chunk, which loads and
compiles everything) and at the end, the growth between them, the first and last chunks'
steps/s and their ratio, and the verdicts against the bounds: growth under
``MAX_GROWTH_MB`` and the last chunk no slower than ``MIN_SPEED_RATIO`` of the first
(the machine's own speed wanders by more than that, so the verdict on speed is a pointer).
The default is short (30,000 steps); the issue's 10^6 steps is ``--steps 1000000``, with
``--out FILE`` to keep each chunk's figures as it ends.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

MODES = ("paper", "paper-step", "kajita", "hybrid", "learned", "open-loop")
MAX_GROWTH_MB = 50.0
MIN_SPEED_RATIO = 0.8
_PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_mb() -> float:
    """This process's resident set size now (MB)."""
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * _PAGE / 2**20


def soak(*, steps: int, chunks: int, seed: int, out: Path | None = None) -> dict[str, Any]:
    """The soak of the module docstring, one JSON-ready dictionary; with ``out``, each
    chunk's row is appended there (JSON lines) as it ends, so a long soak that is stopped
    keeps what it measured."""
    from envs.walk_env import BipedWalkEnv

    if steps < chunks or chunks < 2:
        raise ValueError(f"--steps ({steps}) must be at least --chunks ({chunks}) >= 2")
    envs = {mode: BipedWalkEnv(mode=mode) for mode in MODES}
    rng = np.random.default_rng(seed)
    for k, env in enumerate(envs.values()):
        env.reset(seed=seed + k)
    per_chunk = steps // chunks
    rows: list[dict[str, float]] = []
    episodes = 0
    mode_index = 0
    for chunk in range(chunks):
        start = time.perf_counter()
        for _ in range(per_chunk):
            mode = MODES[mode_index]
            env = envs[mode]
            scale = 1.0 if mode == "hybrid" else 0.1
            action = (rng.uniform(-1, 1, env.action_space.shape) * scale).astype(np.float32)
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
                episodes += 1
                mode_index = (mode_index + 1) % len(MODES)
        elapsed = time.perf_counter() - start
        row = {"chunk": chunk, "steps_per_s": per_chunk / elapsed, "rss_mb": resident_mb()}
        rows.append(row)
        if out is not None:
            with out.open("a") as sink:
                sink.write(json.dumps({**row, "steps_so_far": (chunk + 1) * per_chunk}) + "\n")
    for env in envs.values():
        env.close()
    first, last = rows[0], rows[-1]
    growth = last["rss_mb"] - first["rss_mb"]
    ratio = last["steps_per_s"] / first["steps_per_s"]
    return {
        "target": "soak",
        "steps": per_chunk * chunks,
        "episodes_ended": episodes,
        "modes": list(MODES),
        "chunks": rows,
        "rss_start_mb": first["rss_mb"],
        "rss_end_mb": last["rss_mb"],
        "rss_growth_mb": growth,
        "speed_ratio_last_to_first": ratio,
        "max_growth_mb": MAX_GROWTH_MB,
        "min_speed_ratio": MIN_SPEED_RATIO,
        "memory_holds": bool(growth < MAX_GROWTH_MB),
        "speed_holds": bool(ratio > MIN_SPEED_RATIO),
    }


def report_lines(result: dict[str, Any]) -> list[str]:
    memory = "holds" if result["memory_holds"] else "FAILS"
    speed = "holds" if result["speed_holds"] else "fails"
    return [
        f"soak: {result['steps']:,} env steps over {', '.join(result['modes'])} "
        f"({result['episodes_ended']} episodes ended and reset)",
        *(
            f"  chunk {int(row['chunk'])}: {row['steps_per_s']:,.0f} steps/s, "
            f"RSS {row['rss_mb']:.1f} MB"
            for row in result["chunks"]
        ),
        f"RSS {result['rss_start_mb']:.1f} -> {result['rss_end_mb']:.1f} MB "
        f"(growth {result['rss_growth_mb']:+.1f} MB; bound {result['max_growth_mb']:g} MB: "
        f"{memory}); last chunk / first chunk steps/s = "
        f"{result['speed_ratio_last_to_first']:.2f} (bound {result['min_speed_ratio']:g}: {speed})",
    ]
