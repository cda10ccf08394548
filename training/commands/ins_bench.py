"""``biped ins-bench``: parses its options and calls :mod:`training.tools.ins_stand`."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from rich.console import Console

from training.common.args import nonnegative_int, positive_int
from training.common.provenance import provenance, provenance_line
from training.tools.ins_stand.config import DEFAULT_CONFIG_PATH
from training.tools.ins_stand.options import SENSOR_ERROR_MODES, configure
from training.tools.ins_stand.report import plot, print_sweep, print_tables, to_json
from training.tools.ins_stand.sweep import run_sweep
from training.tools.ins_stand.trials import run_bench


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--config", help="YAML merged over configs/ins_bench.yaml (default: that file alone)"
    )
    parser.add_argument(
        "--seed",
        type=nonnegative_int,
        help="seed of the sensor errors and noise (default: the config's)",
    )
    parser.add_argument(
        "--seconds", type=float, help="motion seconds of every profile (default: each profile's)"
    )
    parser.add_argument(
        "--profile", action="append", help="run only this profile, repeatable (default: all)"
    )
    parser.add_argument(
        "--sensor-errors",
        choices=SENSOR_ERROR_MODES,
        default="config",
        help="config: configs/sensors.yaml; ideal: none; cross_axis_only: only the I4 error",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead")
    parser.add_argument("--plot", metavar="FILE.png", help="plot tilt error over time")
    parser.add_argument(
        "--jobs",
        type=positive_int,
        default=min(4, os.cpu_count() or 1),
        help="worker processes, the CPU count up to 4",
    )
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="also run the drift sweep (drift_sweep in the config: levels x seeds, every variant)",
    )
    parser.add_argument(
        "--tune", action="store_true", help="run the gain grids over the drift sweep and exit"
    )


def run(args: argparse.Namespace) -> int:
    config = configure(
        config_file=args.config,
        sensor_errors=args.sensor_errors,
        seed=args.seed,
        seconds=args.seconds,
        profiles=args.profile,
    )
    if args.tune:
        from training.tools.ins_stand.tune import tune

        chosen = tune(config, jobs=args.jobs)
        print(json.dumps(chosen, indent=2))
        return 0
    results = run_bench(config, config.seed, jobs=args.jobs, names=args.profile)
    sweep = run_sweep(config, jobs=args.jobs) if args.sweep else None
    meta = {
        "seed": config.seed,
        "sample_hz": config.sample_hz,
        "rest_s": config.rest_s,
        "sensor_errors": args.sensor_errors,
        "shipped": config.shipped,
        "gains": {
            "paper": config.paper.to_dict(),
            "online_bias": config.online_bias.to_dict(),
            "mahony": config.mahony.to_dict(),
            "madgwick": config.madgwick.to_dict(),
        },
        "provenance": {
            **provenance(DEFAULT_CONFIG_PATH.parent),
            "config_file": str(Path(args.config).resolve()) if args.config else None,
        },
    }
    if args.json:
        json.dump(to_json(results, meta, sweep), sys.stdout, indent=2)
        print()
    else:
        console = Console(width=max(Console().width, 110 if sweep is None else 132))
        print_tables(results, meta, console)
        if sweep is not None:
            print_sweep(sweep, config.shipped, console)
        extra = meta["provenance"]["config_file"]
        print(provenance_line(meta["provenance"]) + (f" + {extra}" if extra else ""))
    if args.plot:
        plot(results, args.plot)
        if not args.json:
            print(f"plot written to {args.plot}")
    return 0
