"""Two evaluations' episode records equal field for field (``episodes.jsonl``, or gzipped).

Keyed by (mode label, scenario, seed); ``wall_time`` is left out (the machine's), and a
model's stored path (``contender``, ``model``) is compared by the model directory's name:
the two evaluations ran from two checkouts of the same committed models.

    python docs/results/house_refactor/same_episodes.py BEFORE.jsonl[.gz] AFTER.jsonl[.gz]
"""

from __future__ import annotations

import gzip
import json
import math
import sys
from pathlib import Path, PurePosixPath
from typing import Any

Key = tuple[str, str, int]


def load(path: Path) -> dict[Key, dict[str, Any]]:
    opened = gzip.open(path, "rt") if path.suffix == ".gz" else path.open()
    records: dict[Key, dict[str, Any]] = {}
    with opened as lines:
        for line in lines:
            record = json.loads(line)
            record.pop("wall_time", None)
            for field in ("contender", "model"):
                if "/" in str(record.get(field, "")):
                    record[field] = PurePosixPath(str(record[field]).removeprefix("model:")).name
            records[(record["mode"], record["scenario"], int(record["seed"]))] = record
    return records


def same(x: Any, y: Any) -> bool:
    both_nan = isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)
    return x == y or both_nan


def main(before: Path, after: Path) -> int:
    a, b = load(before), load(after)
    common = sorted(a.keys() & b.keys())
    differ = [
        k for k in common
        if a[k].keys() != b[k].keys() or not all(same(a[k][f], b[k][f]) for f in a[k])
    ]  # fmt: skip
    fields = len(set().union(*(r.keys() for r in a.values())))
    print(f"{len(common)} common episodes ({len(a)} before, {len(b)} after), {len(differ)} "
          f"differ; {fields} fields each", differ[:5])  # fmt: skip
    return 1 if differ or len(common) != len(a) else 0


if __name__ == "__main__":
    raise SystemExit(main(Path(sys.argv[1]), Path(sys.argv[2])))
