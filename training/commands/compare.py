"""``biped compare``: parses its options and calls :mod:`training.experiments.compare`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from training.experiments.compare import compare
from training.experiments.compare_config import CompareConfig


def add_arguments(parser: Any) -> None:
    parser.add_argument("--config", type=Path, help="a configs/compare/*.yaml")
    parser.add_argument("--out", type=Path, help="output directory (default: runs/compare-<name>)")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the experiment in --out (runs, episodes); refused unless --out is an "
        "experiment of the same --config",
    )
    parser.add_argument(
        "--status",
        action="store_true",
        help="print where the experiment in --out stands (runs finished, checkpoints, "
        "validation falls, steps left) and exit; trains nothing",
    )


def run(args: Any) -> int:
    if args.status:
        from training.experiments.compare_status import experiment_status, format_status

        if args.out is None:
            raise ValueError("--status needs --out, the experiment's folder")
        if args.config is not None or args.resume:
            raise ValueError("--status reads --out alone: leave out --config and --resume")
        print(format_status(experiment_status(args.out)))
        return 0
    if args.config is None:
        raise ValueError("--config is needed (a configs/compare/*.yaml) unless --status")
    cfg = CompareConfig.load(args.config)
    out: Path = args.out or Path("runs") / f"compare-{cfg.name}"
    if out.exists() and any(out.iterdir()) and not args.resume:
        raise ValueError(f"{out} exists: pass --resume to continue it, or another --out")
    from training.rl.ppo import TrainingInterrupted

    try:
        report = compare(cfg, out, config_file=args.config)
    except TrainingInterrupted as interrupted:
        print(
            f"biped compare: interrupted in {interrupted.out.name}: {interrupted.saved}; "
            f"resume the experiment with: biped compare --config {args.config} --out {out} "
            "--resume",
            file=sys.stderr,
        )
        return 130
    print(report.read_text())
    print(f"report: {report}")
    return 0
