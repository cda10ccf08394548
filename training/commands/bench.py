"""``biped bench``: parses its options and calls :mod:`training.tools.benchmarks` (sim, env,
train, soak), then prints the side-by-side figures."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from rich.console import Console

from envs.resources import CONFIG_DIR
from training.common.paths import stored_config_dir
from training.common.provenance import provenance, provenance_line
from training.tools.benchmarks.simulation import (
    TARGETS,
    BenchSettings,
    bench_env,
    bench_sim,
    print_report,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", choices=TARGETS, help="what to benchmark")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead")
    parser.add_argument("--quick", action="store_true", help="a few-second version (smoke)")
    parser.add_argument("--seed", type=int, default=0, help="episode seed")
    parser.add_argument(
        "--repetitions",
        type=int,
        help="timed repetitions, median reported (default: 5, 3 with --quick; train: rounds "
        "over the layouts, default 3, 1 with --quick)",
    )
    train = parser.add_argument_group("train")
    train.add_argument("--envs", type=int, default=8, help="envs of the batched layout")
    train.add_argument(
        "--workers", type=int, default=2, help="processes the batched layout's envs share"
    )
    train.add_argument(
        "--timesteps",
        type=int,
        help="steps per layout over all rounds (default: 16384, 2048 with --quick, whose "
        "rollouts are 64 steps an env)",
    )
    soak = parser.add_argument_group("soak")
    soak.add_argument(
        "--steps", type=int, help="env steps in all (default 30000, 3000 with --quick)"
    )
    soak.add_argument("--chunks", type=int, default=10, help="chunks measured (RSS, steps/s)")
    soak.add_argument(
        "--out",
        type=Path,
        help="append each chunk's figures here (JSON lines); the summary beside it (.summary.json)",
    )


def run(args: argparse.Namespace) -> int:
    settings = BenchSettings.quick() if args.quick else BenchSettings()
    overrides: dict[str, Any] = {"seed": args.seed}
    if args.repetitions is not None:
        if args.repetitions < 1:
            raise ValueError(f"--repetitions must be >= 1, got {args.repetitions}")
        overrides["repetitions"] = args.repetitions
    settings = BenchSettings(**{**settings.__dict__, **overrides})
    if args.target == "env":
        return _env(settings, args.json)
    if args.target == "train":
        return _train(args)
    if args.target == "soak":
        return _soak(args)
    origin = provenance(CONFIG_DIR)
    result = bench_sim(settings)
    result["provenance"] = origin
    if args.json:
        print(json.dumps(result, allow_nan=False))
    else:
        print_report(result, Console(width=max(Console().width, 110)))
        print(provenance_line(result["provenance"]))
    return 0 if all(math.isfinite(m["tick_us"]) for m in result["modes"].values()) else 1


def _env(settings: BenchSettings, as_json: bool) -> int:
    from training.common.display import print_table
    from training.tools.benchmarks import env_steps as env_bench

    result = bench_env(settings)
    if as_json:
        print(json.dumps(result, allow_nan=False))
    else:
        print_table("biped bench env", env_bench.report_rows(result))
    return 0 if math.isfinite(result["env_step_us"]) else 1


def _soak(args: argparse.Namespace) -> int:
    from training.tools.benchmarks import soak as bench_soak

    steps = args.steps if args.steps is not None else 3000 if args.quick else 30000
    out = getattr(args, "out", None)
    origin = provenance(CONFIG_DIR)  # the code and configs the soak starts with
    result = bench_soak.soak(steps=steps, chunks=args.chunks, seed=args.seed, out=out)
    result["provenance"] = origin
    if out is not None:  # the summary beside the chunks, its config dir relative to it
        summary = {**result, "provenance": stored_config_dir(origin, Path(out).parent)}
        Path(out).with_suffix(".summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    if args.json:
        print(json.dumps(result, allow_nan=False))
    else:
        print("\n".join(bench_soak.report_lines(result)))
        print(provenance_line(result["provenance"]))
    return 0 if result["memory_holds"] else 1


def _train(args: argparse.Namespace) -> int:
    from training.common.display import print_table
    from training.tools.benchmarks import training_speed as bench_train

    timesteps = args.timesteps if args.timesteps is not None else 2048 if args.quick else 16384
    if timesteps < 1:
        raise ValueError(f"--timesteps must be >= 1, got {timesteps}")
    origin = provenance(CONFIG_DIR)
    result = bench_train.measure(
        timesteps=timesteps,
        seed=args.seed,
        envs=args.envs,
        workers=args.workers,
        repetitions=args.repetitions if args.repetitions is not None else 1 if args.quick else 3,
        n_steps=64 if args.quick else None,
    )
    result["provenance"] = origin
    if args.json:
        print(json.dumps(result, allow_nan=False))
    else:
        print_table("biped bench train", bench_train.report_rows(result))
        print(provenance_line(result["provenance"]))
    return 0 if math.isfinite(result["ratio"]) else 1
