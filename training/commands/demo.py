"""``biped demo``: parses its options and calls :mod:`training.tools.demo`."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from rich.console import Console

from training import cli
from training.common.args import positive_float, positive_int
from training.tools.demo import SHIPPED_HYBRID, demo_steps, print_fall_counts


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: runs/demo-<time>)"
    )
    parser.add_argument("--episodes", type=positive_int, default=2, help="per scenario and mode")
    parser.add_argument(
        "--seconds", type=positive_float, default=10.0, help="walk length per episode"
    )


def run(args: argparse.Namespace) -> int:
    out: Path = args.out or Path("runs") / time.strftime("demo-%Y%m%d-%H%M%S")
    out.mkdir(parents=True, exist_ok=True)
    console = Console()
    steps = demo_steps(out, episodes=args.episodes, seconds=args.seconds)
    if not any(command[0] == "evaluate" and "--model" in command for _, command in steps):
        console.print(f"(no shipped policy in {SHIPPED_HYBRID}: step 5 skipped)")
    for title, command in steps:
        console.rule(title)
        code = cli.main(command)
        if code:
            return code
        if command[0] == "evaluate":
            print_fall_counts(Path(command[command.index("--out") + 1]) / "episodes.jsonl")
    console.print(f"outputs in {out}")
    return 0
