"""``biped ship``: parses its options and calls :mod:`training.rl.ship`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from training.common.paths import loaded_path
from training.rl.run_files import BEST
from training.rl.ship import CARD, ship


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "runs",
        type=Path,
        nargs="+",
        help="run directories (seeds of one arm, or of several with --by-arm)",
    )
    parser.add_argument("--to", type=Path, required=True, help="the model directory to write")
    parser.add_argument(
        "--by-arm",
        action="store_true",
        help="runs of several arms (<arm>-<seed>): the arm with the best mean validation "
        "first, then its best run",
    )


def run(args: argparse.Namespace) -> int:
    to = ship(list(args.runs), args.to, by_arm=args.by_arm)
    trained_in = json.loads((to / CARD).read_text())["trained_in"]
    print(
        f"shipped {loaded_path(trained_in['run'], to)} ({BEST}/, validation score "
        f"{trained_in['validation_score']:.3f} at {trained_in['validation_step']:,} steps) "
        f"to {to}"
    )
    return 0
