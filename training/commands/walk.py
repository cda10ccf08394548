"""``biped walk``: parses its options and calls :mod:`training.tools.walk`."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict
from pathlib import Path

from envs.resources import CONFIG_DIR
from training.common.args import (
    ANALYTIC_MODES,
    MODES_NOT_YET,
    frame_size,
    nonnegative_float,
    nonnegative_int,
    positive_float,
)
from training.common.display import print_table, push_rows, walk_rows
from training.common.provenance import provenance_line
from training.tools.walk import (
    DEFAULT_SIZE,
    DISTURBANCE_COLUMNS,
    MAX_SIZE,
    PUSH_TITLE,
    disturbance_parts,
    json_ready,
    walk_once,
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mode", choices=ANALYTIC_MODES, default="open-loop", help=f"correction; {MODES_NOT_YET}"
    )
    parser.add_argument(
        "--seconds",
        type=positive_float,
        default=None,
        help="walk only this long, s (default: the whole plan)",
    )
    parser.add_argument("--seed", type=nonnegative_int, default=0, help="episode seed")
    parser.add_argument("--scenario", type=Path, default=None, help="scenario or suite file")
    parser.add_argument("--name", default=None, help="scenario name in the file (default: first)")
    parser.add_argument(
        "--config-dir", type=Path, default=CONFIG_DIR, help="directory of the YAML configs"
    )
    parser.add_argument("--ideal-sensors", action="store_true", help="all sensor errors off")
    parser.add_argument(
        "--no-phases", action="store_true", help="leave out the table per double-support phase"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--video", type=Path, default=None, help="render an mp4 (headless)")
    parser.add_argument("--frame", type=Path, default=None, help="save one frame (png)")
    parser.add_argument(
        "--frame-time",
        type=nonnegative_float,
        default=None,
        help="plan time of the --frame, s (default: the middle of the walk)",
    )
    parser.add_argument(
        "--size",
        type=frame_size(MAX_SIZE),
        default=DEFAULT_SIZE,
        metavar="WxH",
        help="pixel size of --video and --frame (even numbers)",
    )


def run(args: argparse.Namespace) -> int:
    walk = walk_once(
        config_dir=args.config_dir,
        ideal_sensors=args.ideal_sensors,
        mode=args.mode,
        seed=args.seed,
        scenario_file=args.scenario,
        scenario_name=args.name,
        seconds=args.seconds,
        video=args.video,
        frame=args.frame,
        frame_time=args.frame_time,
        size=args.size,
    )
    report, walked_s = walk.report, walk.walked_s
    if args.json:
        record = report.to_dict()
        record["walked_s"] = walked_s
        record["push_events"] = [asdict(e) for e in walk.pushes]
        record["provenance"] = walk.source
        record["outputs"] = walk.outputs
        print(json.dumps(json_ready(record), indent=2))
        return 0
    print_table(
        f"biped walk: {report.mode}, {report.scenario}, seed {report.seed}, "
        f"{walked_s:.2f} s walked",
        walk_rows(report),
    )
    if walk.scenario is not None and walk.scenario.families:
        parts = disturbance_parts(walk.disturbance)
        print_table("disturbance", parts, left=DISTURBANCE_COLUMNS)
        if walk.pushes:
            print_table(PUSH_TITLE, push_rows(walk.pushes), left=("toward (world)", "body"))
        elif any(part["family"] == "push" for part in parts):
            print(f"no push started in the {walked_s:.2f} s walked")
    if not args.no_phases:
        columns = list(report.phases[0]) if report.phases else []
        print_table(
            "double-support phases (truth)",
            [{c: phase[c] for c in columns} for phase in report.phases],
        )
    for kind, out in walk.outputs.items():
        if kind == "video":
            print(
                f"video: {out['path']} ({out['frames']} frames, {out['seconds']:.2f} s at "
                f"{out['fps']} fps, {out['size']})"
            )
        else:
            note = f"; {out['note']}" if "note" in out else ""
            print(
                f"frame: {out['path']} (plan time {out['plan_time_s']:.2f} s, {out['size']}{note})"
            )
    print(provenance_line(walk.source))
    return 0
