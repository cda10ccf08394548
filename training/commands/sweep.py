"""``biped sweep``: parses its options and calls :mod:`training.experiments.sweep`."""

from __future__ import annotations

import argparse
from pathlib import Path

from training.experiments.sweep import sweep
from training.experiments.sweep_config import SweepConfig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, required=True, help="a configs/sweep/*.yaml")
    parser.add_argument(
        "--address",
        default=None,
        help="a running Ray cluster to join (ray start's address, or 'auto'); default: start "
        "Ray here on this machine's CPUs",
    )
    parser.add_argument("--out", type=Path, help="output directory (default: runs/sweep-<name>)")
    parser.add_argument(
        "--resume", action="store_true", help="restore the stopped sweep in --out and finish it"
    )


def run(args: argparse.Namespace) -> int:
    cfg = SweepConfig.load(args.config)
    out: Path = args.out or Path("runs") / f"sweep-{cfg.name}"
    if out.exists() and any(out.iterdir()) and not args.resume:
        raise ValueError(f"{out} exists: pass --resume to continue it, or another --out")
    try:
        import ray.tune  # noqa: F401
    except ImportError:
        raise ValueError(
            "biped sweep needs Ray Tune: pip install -e '.[sweep]' (ray[tune])"
        ) from None
    report, errors = sweep(cfg, out, address=args.address, resume=args.resume)
    print(report.read_text())
    print(f"report: {report}")
    for error in errors:
        print(f"trial failed: {error}")
    if errors:
        print("biped sweep --resume runs the failed trials again")
    return 1 if errors else 0
