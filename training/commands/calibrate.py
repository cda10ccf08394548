"""``biped calibrate``: parses its options and calls :mod:`training.tools.calibrate`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from envs.resources import CONFIG_DIR
from envs.robot import SIDES
from training.common.provenance import provenance_line
from training.tools.calibrate import (
    calibrate_foot,
    print_calibration,
    print_chain,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("target", choices=["foot"], help="what to calibrate")
    parser.add_argument(
        "--preload", type=float, help="vertical preload, N (default: half the robot's weight)"
    )
    parser.add_argument("--side", choices=SIDES, default="left", help="foot (mirror images)")
    parser.add_argument("--robot", default=str(CONFIG_DIR / "robot.yaml"), help="RobotConfig YAML")
    parser.add_argument(
        "--config",
        default=str(CONFIG_DIR / "corrector.yaml"),
        help="corrector YAML (foot_stiffness)",
    )
    parser.add_argument(
        "--bandwidth",
        type=float,
        help="ω (1/s) regularising sliding DOFs as C = ω D (default: lmn.time_law.gain)",
    )
    parser.add_argument(
        "--write", action="store_true", help="write foot_stiffness.matrix into --config"
    )
    parser.add_argument(
        "--chain",
        action="store_true",
        help="also identify the closed-chain K_eff on the standing robot (written with --write)",
    )
    parser.add_argument(
        "--hold", type=float, default=0.15, help="--chain: hold time after the ramp, s (≈ a DS)"
    )
    parser.add_argument("--seed", type=int, default=0, help="--chain: build_controller seed")
    parser.add_argument(
        "--config-dir",
        default=None,
        help="--chain: RunConfig directory (default: the directory of --config)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead")


def run(args: argparse.Namespace) -> int:
    report = calibrate_foot(
        config=Path(args.config),
        robot=Path(args.robot),
        side=args.side,
        preload_n=args.preload,
        bandwidth=args.bandwidth,
        chain=args.chain,
        config_dir=Path(args.config_dir) if args.config_dir else None,
        seed=args.seed,
        hold_s=args.hold,
        write=args.write,
    )
    if args.json:
        print(json.dumps(report, indent=2))
    else:
        print_calibration(report)
        if args.chain:
            print_chain(report)
            if args.write:
                print(f"written: the closed-chain K_eff ({report['written']})")
        print(provenance_line(report["provenance"]))
    return 0
