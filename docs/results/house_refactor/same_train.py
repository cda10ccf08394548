"""Two training runs (``biped train``, same config and seed) ended equal: the final policy's
and optimiser's tensors, the normaliser's statistics, ``metrics.csv`` without the wall
times and ``validation.csv``.

    python docs/results/house_refactor/same_train.py BEFORE_RUN AFTER_RUN
"""

from __future__ import annotations

import csv
import io
import pickle
import sys
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

STATE = ("policy.pth", "policy.optimizer.pth", "pytorch_variables.pth")


def tensors(run: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}

    def walk(value: Any, name: str) -> None:
        if isinstance(value, torch.Tensor):
            out[name] = value.numpy().copy()
        elif isinstance(value, dict):
            for key, item in value.items():
                walk(item, f"{name}.{key}")
        elif isinstance(value, list | tuple):
            for i, item in enumerate(value):
                walk(item, f"{name}[{i}]")
        elif isinstance(value, int | float):
            out[name] = np.array(value)

    with zipfile.ZipFile(run / "final" / "model.zip") as archive:
        for part in STATE:
            walk(torch.load(io.BytesIO(archive.read(part)), weights_only=False), part)
    return out


def rows(path: Path, drop: tuple[str, ...] = ("wall_s", "fps")) -> list[dict[str, str]]:
    with path.open() as handle:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(handle)]


def normaliser_equal(a: Path, b: Path) -> bool:
    with a.open("rb") as x, b.open("rb") as y:
        first, second = pickle.load(x), pickle.load(y)
    return all(
        np.array_equal(getattr(first, s).mean, getattr(second, s).mean)
        and np.array_equal(getattr(first, s).var, getattr(second, s).var)
        for s in ("obs_rms", "ret_rms")
    )


def main(before: Path, after: Path) -> int:
    ta, tb = tensors(before), tensors(after)
    differing = sorted(
        k
        for k in ta.keys() | tb.keys()
        if k not in ta or k not in tb or not np.array_equal(ta[k], tb[k])
    )
    norm = normaliser_equal(before / "final/vecnormalize.pkl", after / "final/vecnormalize.pkl")
    metrics = rows(before / "metrics.csv") == rows(after / "metrics.csv")
    validation = rows(before / "validation.csv") == rows(after / "validation.csv")
    print(f"{len(ta)} tensors, differing: {differing or 'none'}; normaliser equal: {norm}; "
          f"metrics.csv equal: {metrics}; validation.csv equal: {validation}")  # fmt: skip
    return 0 if not differing and norm and metrics and validation else 1


if __name__ == "__main__":
    raise SystemExit(main(Path(sys.argv[1]), Path(sys.argv[2])))
