"""``biped tune-baselines``: parses its options and calls
:mod:`training.experiments.tune_baselines`."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from training.common.args import positive_int
from training.common.display import print_table
from training.experiments.tune_baselines import SEARCH, tune


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mode", nargs="+", choices=tuple(SEARCH), default=list(SEARCH), help="modes to tune"
    )
    parser.add_argument("--candidates", type=positive_int, default=12, help="per mode")
    parser.add_argument("--episodes", type=positive_int, default=16, help="per candidate")
    parser.add_argument("--jobs", type=positive_int, default=2, help="worker processes")
    parser.add_argument("--out", type=Path, help="directory for the results (JSON)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of tables")


def run(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    results = {mode: tune(mode, args.candidates, args.episodes, args.jobs) for mode in args.mode}
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "tuning.json").write_text(json.dumps(results, indent=2))
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    for mode, rows in results.items():
        shown = [{k: (f"{v:.4g}" if isinstance(v, float) else str(v)) for k, v in r.items()}
                 for r in rows]  # fmt: skip
        print_table(f"{mode}: {args.candidates} candidates x {args.episodes} episodes", shown)
    print(f"{time.perf_counter() - start:.0f} s")
    return 0
