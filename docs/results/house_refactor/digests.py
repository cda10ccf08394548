"""SHA-256 digests of an env record (each array by name) and of an evaluation's records
(sorted by mode, scenario and seed, ``wall_time`` and model paths left out as in
``same_episodes.py``), so a later change can be held to them without the records.

    python docs/results/house_refactor/digests.py ENV.npz EPISODES.jsonl[.gz] > digests.json
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
from same_episodes import load  # the same keys and fields as the comparison


def main(env_record: Path, episodes: Path) -> None:
    arrays = np.load(env_record)
    records = load(episodes)
    text = json.dumps([records[k] for k in sorted(records)], sort_keys=True)
    digest = {k: hashlib.sha256(arrays[k].tobytes()).hexdigest() for k in sorted(arrays.files)}
    print(json.dumps({
        "env_record": digest,
        "env_texts": hashlib.sha256(Path(f"{env_record}.txt").read_bytes()).hexdigest(),
        "episodes": {"count": len(records), "sha256": hashlib.sha256(text.encode()).hexdigest()},
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
