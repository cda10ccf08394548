"""``biped walk``: one seeded episode of the walking loop, its figures, optionally a video.

Prints the walk (steps completed, fall and when, distance, mean speed, torso tilt), the
estimators' errors against simulator truth (R_n tilt error, foot force error in % of body
weight) and the paper's double-support quality figures (mutual loading along l, twist about
l, moment about n, foot rocking, slip), over the episode and per double-support phase
(``--no-phases`` leaves the per-phase table out). ``--scenario FILE`` walks under a
disturbance scenario (``configs/scenarios/``); ``--video FILE.mp4`` renders headless with
the tracking camera.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from envs.correction_stage import MODES
from envs.episode import CONFIG_DIR, EpisodeReport, RunConfig, run_episode
from envs.scenarios import Scenario, load_suite
from training.args import nonnegative_int, positive_float
from training.report import print_table, walk_rows

ANALYTIC_MODES = tuple(m for m in MODES if m not in ("learned", "hybrid"))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mode", choices=ANALYTIC_MODES, default="open-loop")
    parser.add_argument(
        "--seconds", type=positive_float, default=None, help="default: the whole plan"
    )
    parser.add_argument("--seed", type=nonnegative_int, default=0)
    parser.add_argument("--scenario", type=Path, default=None, help="scenario or suite file")
    parser.add_argument("--name", default=None, help="scenario name in the file (default: first)")
    parser.add_argument("--config-dir", type=Path, default=CONFIG_DIR)
    parser.add_argument("--ideal-sensors", action="store_true", help="all sensor errors off")
    parser.add_argument(
        "--no-phases", action="store_true", help="leave out the table per double-support phase"
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--video", type=Path, default=None, help="render an mp4 (headless)")
    parser.add_argument("--frame", type=Path, default=None, help="save the middle frame (png)")


def pick_scenario(path: Path | None, name: str | None) -> Scenario | None:
    """The named scenario of a scenario/suite file (its first when unnamed), or None."""
    if path is None:
        if name is not None:
            raise ValueError("--name needs --scenario FILE")
        return None
    suite = load_suite(path)
    if name is None:
        return suite.scenarios[0]
    return suite.scenario(name)


class _Recorder:
    """Renders every other tick (50 frames/s) with the model's tracking camera."""

    def __init__(self, width: int = 320, height: int = 240) -> None:
        self.frames: list[Any] = []
        self._renderer: Any = None
        self._size = (height, width)

    def __call__(self, controller: Any, result: Any) -> None:
        import mujoco

        if result.index % 2:
            return
        if self._renderer is None:
            self._renderer = mujoco.Renderer(controller.model, *self._size)
        self._renderer.update_scene(controller.data, camera="track")
        self.frames.append(self._renderer.render().copy())

    def save(self, video: Path | None, frame: Path | None) -> None:
        import imageio.v2 as imageio

        if not self.frames:
            raise ValueError("no frames rendered")
        if video is not None:
            video.parent.mkdir(parents=True, exist_ok=True)
            imageio.mimsave(video, self.frames, fps=50, macro_block_size=8)
        if frame is not None:
            frame.parent.mkdir(parents=True, exist_ok=True)
            imageio.imwrite(frame, self.frames[len(self.frames) // 2])


def _clean(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def report_json(report: EpisodeReport) -> str:
    return json.dumps(_clean(report.to_dict()), indent=2)


def run(args: argparse.Namespace) -> int:
    config = RunConfig.load(args.config_dir, ideal_sensors=args.ideal_sensors)
    scenario = pick_scenario(args.scenario, args.name)
    recorder = _Recorder() if args.video or args.frame else None
    report = run_episode(
        config, args.mode, args.seed, scenario, seconds=args.seconds, on_tick=recorder
    )
    if recorder is not None:
        recorder.save(args.video, args.frame)
    if args.json:
        print(report_json(report))
        return 0
    print_table(
        f"biped walk: {report.mode}, {report.scenario}, seed {report.seed}", walk_rows(report)
    )
    if not args.no_phases:
        columns = list(report.phases[0]) if report.phases else []
        print_table(
            "double-support phases (truth)",
            [{c: phase[c] for c in columns} for phase in report.phases],
        )
    return 0
