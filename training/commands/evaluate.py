"""``biped evaluate``: a scenario suite walked by analytic modes and trained policies,
aggregated per scenario (``training/experiments/evaluate.py`` runs it)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import get_args

from envs.resources import CONFIG_DIR
from envs.scenarios import Level
from training.common.args import ANALYTIC_MODES, MODES_NOT_YET, positive_float, positive_int
from training.common.display import print_table
from training.common.provenance import provenance_line
from training.experiments.aggregate import DEFAULT_METRIC, FIGURES, table_rows
from training.experiments.evaluate import DEFAULT_SUITE, evaluate_suite

LEVELS: tuple[str, ...] = get_args(Level)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--mode",
        nargs="+",
        choices=ANALYTIC_MODES,
        default=["paper"],
        help=f"correction modes to compare; {MODES_NOT_YET}",
    )
    parser.add_argument(
        "--model",
        nargs="+",
        type=Path,
        default=None,
        help="trained policies (run or model directories, biped train's) evaluated beside "
        "the modes; a run directory's best/ model, else its final/",
    )
    parser.add_argument("--suite", type=Path, default=DEFAULT_SUITE, help="scenario suite file")
    parser.add_argument(
        "--only", nargs="*", default=None, help="scenario names to run (default: all)"
    )
    parser.add_argument(
        "--episodes",
        type=positive_int,
        default=None,
        help="episodes per scenario (default: each scenario's own)",
    )
    parser.add_argument(
        "--episodes-by-level",
        nargs="+",
        type=level_count,
        default=None,
        metavar="LEVEL=N",
        help="episodes per scenario at these levels, over --episodes (e.g. severe=24, as "
        "an experiment's evaluation.episodes_by_level)",
    )
    parser.add_argument(
        "--seconds",
        type=positive_float,
        default=None,
        help="walk only this long, s (default: the whole plan)",
    )
    parser.add_argument(
        "--config-dir", type=Path, default=CONFIG_DIR, help="directory of the YAML configs"
    )
    parser.add_argument("--ideal-sensors", action="store_true", help="all sensor errors off")
    parser.add_argument("--jobs", type=positive_int, default=2, help="worker processes")
    parser.add_argument(
        "--out", type=Path, default=None, help="output directory (default: runs/evaluate-<time>)"
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="skip episodes already in --out; refused when --config-dir, --ideal-sensors, "
        "--seconds, the config dir's files or a scenario differ from the saved ones",
    )
    parser.add_argument(
        "--pair-with",
        default=None,
        metavar="SCENARIO",
        help="also pair every scenario with this one's episodes of the same seeds, per "
        "contender (e.g. flat: each fault against the same walk without it)",
    )
    parser.add_argument("--json", action="store_true", help="print the aggregate as JSON")
    parser.add_argument(
        "--plot", type=Path, default=None, help="bar chart of the aggregate (png, svg, pdf)"
    )
    parser.add_argument(
        "--metric",
        choices=tuple(FIGURES),
        default=None,
        metavar="NAME",
        help=f"figure in the upper panel of --plot, above the fall rate: one of "
        f"{', '.join(FIGURES)} (default: {DEFAULT_METRIC})",
    )


def level_count(text: str) -> tuple[str, int]:
    """``LEVEL=N`` of ``--episodes-by-level``: a scenario level and a positive count."""
    level, _, count = text.partition("=")
    if level not in LEVELS:
        raise argparse.ArgumentTypeError(
            f"{text!r}: the level must be one of {', '.join(LEVELS)} (LEVEL=N)"
        )
    if not count.isdigit() or int(count) < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: N must be a whole number >= 1 (LEVEL=N)")
    return level, int(count)


def run(args: argparse.Namespace) -> int:
    evaluation = evaluate_suite(
        suite_file=args.suite,
        modes=args.mode,
        models=args.model or (),
        only=args.only,
        episodes=args.episodes,
        episodes_by_level=dict(args.episodes_by_level or ()),
        seconds=args.seconds,
        config_dir=args.config_dir,
        ideal_sensors=args.ideal_sensors,
        jobs=args.jobs,
        out=args.out,
        resume=args.resume,
        pair_with=args.pair_with,
        plot_file=args.plot,
        metric=args.metric,
        arguments=vars(args),
    )
    if args.json:
        print(json.dumps(evaluation.rows, indent=2))
        return 0
    print_table(f"biped evaluate: {args.suite.name}", table_rows(evaluation.rows))
    if evaluation.against:
        shown = [{k: ("" if v is None else f"{v:+.1f}" if isinstance(v, float) else v)
                  for k, v in row.items()} for row in evaluation.against]  # fmt: skip
        print_table(f"each scenario against {args.pair_with}, same seeds", shown)
    reference = "paper" if "paper" in args.mode else args.mode[0]
    for contender, paired_table in evaluation.paired.items():
        print_table(f"paired by level: {contender} against {reference}", paired_table)
    if args.seconds is not None:
        print(
            f"every walk shortened to its first {args.seconds:g} s (--seconds): steps planned "
            "in that time only"
        )
    print(provenance_line(evaluation.source))
    plotted = f"; plot: {args.plot}" if args.plot else ""
    print(f"results: {evaluation.out} ({', '.join(evaluation.saved)}){plotted}")
    return 0
