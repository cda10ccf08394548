"""``biped train``: one PPO run from a config file (thin: the work is ``training.rl.ppo.train``).

    biped train --config configs/train/hybrid.yaml [--seed N] [--timesteps N] [--out DIR]
    biped train --resume DIR      # continue a killed run to its total step count

``--resume`` reads the run's own config and seed from ``DIR/run_card.json``. Ctrl-C saves a
checkpoint (``training.rl.ppo.train``) and prints what was saved and the ``--resume`` command,
with exit status 130 and no traceback.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from training.common.args import positive_int
from training.rl.train_config import TrainConfig

INTERRUPTED = 130  # a shell's exit status for a process ended by SIGINT (128 + 2)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, help="a configs/train/*.yaml file")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--timesteps", type=positive_int, help="override the config's budget")
    parser.add_argument("--out", type=Path, help="run directory (default: runs/train-<time>)")
    parser.add_argument("--resume", type=Path, help="continue the run in this directory")


def run(args: argparse.Namespace) -> int:
    from training.rl.ppo import TrainingInterrupted, train
    from training.rl.run_card import read_run_card

    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    if args.resume is not None:
        card_file = args.resume / "run_card.json"
        if not card_file.is_file():
            raise FileNotFoundError(f"--resume: no run_card.json in {args.resume}")
        card = read_run_card(card_file)
        cfg = TrainConfig.from_mapping(card["config"], source=str(card_file))
        cfg.check_files(source=str(card_file))
        seed, out, resume = int(card["seed"]), args.resume, True
    else:
        if args.config is None:
            raise ValueError("--config FILE is required (or --resume DIR)")
        overrides = {} if args.timesteps is None else {"timesteps": args.timesteps}
        cfg = TrainConfig.load(args.config, overrides)
        seed, resume = args.seed, False
        out = args.out or Path("runs") / time.strftime("train-%Y%m%d-%H%M%S")
    try:
        result = train(cfg, seed, out, resume=resume)
    except TrainingInterrupted as interrupted:
        print(f"biped train: {interrupted}", file=sys.stderr)
        return INTERRUPTED
    best = "-" if result.best_score is None else f"{result.best_score:.3f}"
    print(
        f"trained {result.timesteps} steps in {result.wall_s:.0f} s "
        f"({result.steps_per_s:.0f} steps/s); best validation score {best}; "
        f"model: {result.final_model}"
    )
    return 0
