"""``biped walk``: one seeded episode of the walking loop, its figures, optionally a video.

Prints the walk (steps taken and on plan, fall and when, distance, mean speed, torso tilt), the
estimators' errors against simulator truth (R_n tilt error, foot force error in % of body
weight) and the paper's double-support quality figures (mutual loading along l, twist about
l, moment about n, foot rocking, slip), over the episode and per double-support phase
(``--no-phases`` leaves the per-phase table out). ``--scenario FILE`` walks under a
disturbance scenario (``configs/scenarios/``); the report then lists what was drawn for the
episode (terrain, errors) and every push: when (plan time), how hard, toward where.

``--video FILE.mp4`` renders headless with the tracking camera at 50 frames/s (video time =
plan time, to a tick), ``--frame FILE.png`` saves the frame at ``--frame-time`` (default:
the middle of the walk; the last tick if it fell before), both at ``--size``; a progress line
goes to stderr while it walks, and the paths of what was written are printed (``outputs`` in
``--json``). Every report names its configuration directory and the commit it ran
(:mod:`training.provenance`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

from envs.correction_stage import MODES, POLICY_MODES
from envs.disturbances import Disturbance
from envs.episode import RunConfig, run_episode
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, load_suite
from training.args import frame_size, nonnegative_float, nonnegative_int, positive_float
from training.progress import Progress
from training.provenance import provenance, provenance_line
from training.report import print_table, push_rows, walk_rows

ANALYTIC_MODES = tuple(m for m in MODES if m not in POLICY_MODES)
MODES_NOT_YET = (
    f"{', '.join(POLICY_MODES)}: run a trained policy with biped evaluate --model DIR "
    "(biped train makes one)"
)
VIDEO_FPS = 50  # every other 100 Hz tick
DEFAULT_SIZE = "320x240"
MAX_SIZE = (3840, 2160)
PUSH_TITLE = "pushes (plan time; world azimuth: 0 = +x, the walking direction, 90 = left)"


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
    """Renders with the model's tracking camera: every other tick for the video, one frame.

    A frame rendered after tick ``i`` shows the state at plan time ``(i + 1)·dt``.
    """

    def __init__(
        self, size: tuple[int, int], video: bool, frame_time: float | None, frame: bool
    ) -> None:
        self.frames: list[Any] = []
        self.video = video
        self.want_frame = frame
        self.frame_time = frame_time
        self.frame: Any = None
        self.frame_at_s = math.nan
        self._frame_tick = -1
        self._wanted_s = math.nan
        self.frame_note = ""
        self._renderer: Any = None
        self._width, self._height = size
        self._dt = math.nan

    def start(self, controller: Any, ticks: int) -> None:
        """Before the first frame: the walk's length fixes the frame's tick."""
        dt = float(controller.plan.dt)
        self._dt = dt
        if not self.want_frame:
            return
        walk_s = ticks * dt
        wanted = self.frame_time if self.frame_time is not None else 0.5 * walk_s
        if wanted > walk_s + 1e-9:
            raise ValueError(
                f"--frame-time {wanted:g} s is after the end of the walk ({walk_s:g} s)"
            )
        self._wanted_s = wanted
        self._frame_tick = min(ticks - 1, max(0, round(wanted / dt) - 1))

    def _render(self, controller: Any) -> Any:
        from envs.render import TrackingRenderer

        if self._renderer is None:
            self._renderer = TrackingRenderer(self._width, self._height)
        return self._renderer.render(controller.model, controller.data)

    def __call__(self, controller: Any, result: Any) -> None:
        index = int(result.index)
        if self.video and index % 2 == 0:
            self.frames.append(self._render(controller))
        if index == self._frame_tick:
            self.frame = self._render(controller)
            self.frame_at_s = (index + 1) * self._dt

    def finish(self, controller: Any, ticks_run: int) -> None:
        """After the walk: a frame wanted after a fall is the last tick's."""
        if self.want_frame and self.frame is None:
            self.frame = self._render(controller)
            self.frame_at_s = ticks_run * self._dt
            self.frame_note = (
                f"fell before the frame time {self._wanted_s:.2f} s: the last tick instead"
            )
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def save(self, video: Path | None, frame: Path | None) -> dict[str, Any]:
        """Write what was asked for; the paths and what they hold."""
        import imageio.v2 as imageio

        outputs: dict[str, Any] = {}
        if video is not None:
            if not self.frames:
                raise ValueError("no frames rendered")
            video.parent.mkdir(parents=True, exist_ok=True)
            imageio.mimsave(video, self.frames, fps=VIDEO_FPS, macro_block_size=2)
            outputs["video"] = {
                "path": str(video),
                "frames": len(self.frames),
                "fps": VIDEO_FPS,
                "seconds": len(self.frames) / VIDEO_FPS,
                "size": f"{self._width}x{self._height}",
            }
        if frame is not None:
            frame.parent.mkdir(parents=True, exist_ok=True)
            imageio.imwrite(frame, self.frame)
            outputs["frame"] = {
                "path": str(frame),
                "plan_time_s": round(self.frame_at_s, 6),
                "size": f"{self._width}x{self._height}",
            }
            if self.frame_note:
                outputs["frame"]["note"] = self.frame_note
        return outputs


class _Observer:
    """Sees every tick (``run_episode``'s ``on_tick``): progress, frames, the controller."""

    def __init__(self, seconds: float | None, recorder: _Recorder | None, progress: bool) -> None:
        self.seconds = seconds
        self.recorder = recorder
        self.show_progress = progress
        self.progress: Progress | None = None
        self.controller: Any = None
        self.ticks = 0

    def __call__(self, controller: Any, result: Any) -> None:
        if self.controller is None:
            self.controller = controller
            plan = controller.plan
            # as run_episode counts them
            self.ticks = len(plan)
            if self.seconds is not None:
                self.ticks = min(len(plan), max(1, round(self.seconds / plan.dt)))
            if self.recorder is not None:
                self.recorder.start(controller, self.ticks)
            if self.show_progress:
                label = "walking and rendering" if self.recorder is not None else "walking"
                self.progress = Progress(label, self.ticks, "ticks")
        if self.recorder is not None:
            self.recorder(controller, result)
        if self.progress is not None:
            self.progress.update(int(result.index) + 1)

    def close(self) -> None:
        if self.progress is not None:
            self.progress.close()


DISTURBANCE_COLUMNS = ("family", "drawn for this episode")


def _disturbance_parts(disturbance: Disturbance) -> list[dict[str, str]]:
    """One row per family of the episode's disturbance, with what was drawn for it."""
    parts = getattr(disturbance, "parts", None)
    chosen = list(parts) if parts is not None else [disturbance]
    return [dict(zip(DISTURBANCE_COLUMNS, (p.family, p.describe()), strict=True)) for p in chosen]


def _clean(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_clean(v) for v in value]
    return value


def run(args: argparse.Namespace) -> int:
    if args.frame_time is not None and args.frame is None:
        raise ValueError("--frame-time needs --frame FILE.png")
    config = RunConfig.load(args.config_dir, ideal_sensors=args.ideal_sensors)
    source = provenance(args.config_dir)
    scenario = pick_scenario(args.scenario, args.name)
    rendering = args.video is not None or args.frame is not None
    recorder = (
        _Recorder(args.size, args.video is not None, args.frame_time, args.frame is not None)
        if rendering
        else None
    )
    interactive = bool(getattr(sys.stderr, "isatty", lambda: False)())
    observer = _Observer(args.seconds, recorder, progress=rendering or interactive)
    try:
        report = run_episode(
            config, args.mode, args.seed, scenario, seconds=args.seconds, on_tick=observer
        )
    finally:
        observer.close()
    dt = float(observer.controller.plan.dt)
    disturbance: Disturbance = observer.controller.disturbance
    pushes = disturbance.push_events(until_s=report.ticks * dt)
    outputs: dict[str, Any] = {}
    if recorder is not None:
        recorder.finish(observer.controller, report.ticks)
        if args.video is not None:
            print(f"writing {args.video} ...", file=sys.stderr, flush=True)
        outputs = recorder.save(args.video, args.frame)
    if args.json:
        record = report.to_dict()
        record["walked_s"] = report.ticks * dt
        record["push_events"] = [asdict(e) for e in pushes]
        record["provenance"] = source
        record["outputs"] = outputs
        print(json.dumps(_clean(record), indent=2))
        return 0
    print_table(
        f"biped walk: {report.mode}, {report.scenario}, seed {report.seed}, "
        f"{report.ticks * dt:.2f} s walked",
        walk_rows(report),
    )
    if scenario is not None and scenario.families:
        print_table("disturbance", _disturbance_parts(disturbance), left=DISTURBANCE_COLUMNS)
        if pushes:
            print_table(PUSH_TITLE, push_rows(pushes), left=("toward (world)", "body"))
        elif any(part["family"] == "push" for part in _disturbance_parts(disturbance)):
            print(f"no push started in the {report.ticks * dt:.2f} s walked")
    if not args.no_phases:
        columns = list(report.phases[0]) if report.phases else []
        print_table(
            "double-support phases (truth)",
            [{c: phase[c] for c in columns} for phase in report.phases],
        )
    for kind, out in outputs.items():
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
    print(provenance_line(source))
    return 0
