"""Two env records (``env_record.py``) equal bit for bit: every array, and the text infos.

python docs/results/house_refactor/same_env.py BEFORE.npz AFTER.npz
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def main(before: Path, after: Path) -> int:
    a, b = np.load(before), np.load(after)
    if sorted(a.files) != sorted(b.files):
        print(f"arrays differ: {sorted(set(a.files) ^ set(b.files))}")
        return 1
    differing = [
        k for k in a.files
        if a[k].shape != b[k].shape
        or not np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f")
    ]  # fmt: skip
    same_texts = Path(f"{before}.txt").read_text() == Path(f"{after}.txt").read_text()
    values = sum(a[k].size for k in a.files)
    print(f"{len(a.files)} arrays, {values} values; differing: {differing or 'none'}; "
          f"texts equal: {same_texts}")  # fmt: skip
    return 1 if differing or not same_texts else 0


if __name__ == "__main__":
    raise SystemExit(main(Path(sys.argv[1]), Path(sys.argv[2])))
