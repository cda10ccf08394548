"""``biped ins-bench``: the paper's debugging stand (SPEC I5) in software.

The stand's three joints move through motion profiles (configs/ins_bench.yaml); the true
platform attitude R_dat, body rate and specific force follow analytically
(:mod:`.stand`). A ``robot_walk`` profile instead replays the truth recorded from the
robot's own simulated walk (:mod:`.robot_walk`). The gyro and accelerometer codes come from
the seeded sensor models of :mod:`envs.sensors` (:mod:`.synth`); every estimator variant
runs on the same codes (:mod:`.variants`) and is scored on tilt error and heading drift
(:mod:`.bench`, :mod:`.report`). ``--sweep`` adds the drift sweep: the sweep's profiles
(the walking sway and the robot's walk) at several gyro drift levels, every variant,
several seeds (:mod:`.sweep`). ``--tune`` runs the gain grids over that sweep on the tuning
seeds (:mod:`.tune`).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from rich.console import Console

from envs.sensors import GyroErrors, SensorErrors
from training.args import nonnegative_int, positive_int
from training.ins_bench.bench import run_bench
from training.ins_bench.config import DEFAULT_CONFIG_PATH, BenchConfig, load_config
from training.ins_bench.report import plot, print_sweep, print_tables, to_json
from training.ins_bench.sweep import run_sweep
from training.provenance import provenance, provenance_line

SENSOR_ERROR_MODES = ("config", "ideal", "cross_axis_only")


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
        help="worker processes (default here: the CPU count, at most 4)",
    )
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="also run the drift sweep (drift_sweep in the config: levels x seeds, every variant)",
    )
    parser.add_argument(
        "--tune", action="store_true", help="run the gain grids over the drift sweep and exit"
    )


def _errors(mode: str, config: BenchConfig) -> SensorErrors:
    if mode == "ideal":
        return SensorErrors.ideal()
    if mode == "cross_axis_only":
        ideal = SensorErrors.ideal()
        return ideal.model_copy(
            update={"gyro": GyroErrors.ideal().model_copy(update={"cross_axis": True})}
        )
    return config.errors()


def configure(args: argparse.Namespace) -> BenchConfig:
    """The run's config: file(s), then the command-line overrides."""
    config = load_config(args.config)
    update: dict[str, Any] = {"sensor_errors": _errors(args.sensor_errors, config)}
    if args.seed is not None:
        update["seed"] = args.seed
    if args.seconds is not None:
        if args.seconds <= 0.0:
            raise ValueError(f"--seconds must be positive, got {args.seconds}")
        update["motion_seconds"] = args.seconds
        update["profiles"] = {
            name: p.model_copy(update={"seconds": None}) for name, p in config.profiles.items()
        }
        update["drift_sweep"] = config.drift_sweep.model_copy(update={"motion_seconds": None})
    if args.profile:
        unknown = [name for name in args.profile if name not in config.profiles]
        if unknown:
            raise ValueError(f"unknown profile(s) {unknown}; known: {list(config.profiles)}")
    return BenchConfig.from_mapping({**config.to_dict(), **_plain(update)})


def _plain(update: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in update.items():
        if isinstance(value, dict):
            out[key] = {k: v.to_dict() if hasattr(v, "to_dict") else v for k, v in value.items()}
        elif hasattr(value, "to_dict"):
            out[key] = value.to_dict()
        else:
            out[key] = value
    return out


def run(args: argparse.Namespace) -> int:
    config = configure(args)
    if args.tune:
        from training.ins_bench.tune import tune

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
