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
(:mod:`training.common.provenance`).
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from envs.disturbances import Disturbance, PushEvent
from envs.episode import RunConfig, run_episode
from envs.grading import EpisodeReport
from envs.resources import CONFIG_DIR
from envs.scenarios import Scenario, load_suite
from training.common.args import analytic_mode
from training.common.progress import Progress
from training.common.provenance import provenance

VIDEO_FPS = 50  # every other 100 Hz tick
DEFAULT_SIZE = "320x240"
MAX_SIZE = (3840, 2160)
PUSH_TITLE = "pushes (plan time; world azimuth: 0 = +x, the walking direction, 90 = left)"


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


class WalkRecorder:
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


class WalkObserver:
    """Sees every tick (``run_episode``'s ``on_tick``): progress, frames, the controller."""

    def __init__(
        self, seconds: float | None, recorder: WalkRecorder | None, progress: bool
    ) -> None:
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


def disturbance_parts(disturbance: Disturbance) -> list[dict[str, str]]:
    """One row per family of the episode's disturbance, with what was drawn for it."""
    parts = getattr(disturbance, "parts", None)
    chosen = list(parts) if parts is not None else [disturbance]
    return [dict(zip(DISTURBANCE_COLUMNS, (p.family, p.describe()), strict=True)) for p in chosen]


def json_ready(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list):
        return [json_ready(v) for v in value]
    return value


@dataclass(frozen=True)
class Walk:
    """One walk of :func:`walk_once`: its report, what disturbed it, what was written."""

    report: EpisodeReport
    scenario: Scenario | None
    disturbance: Disturbance
    pushes: list[PushEvent]  # the pushes that started in the time walked
    walked_s: float
    outputs: dict[str, Any]  # ``video`` and ``frame``: path, size, frames, plan time
    source: dict[str, Any]  # provenance of the config dir


def walk_once(
    *,
    config_dir: Path = CONFIG_DIR,
    ideal_sensors: bool = False,
    mode: str = "open-loop",
    seed: int = 0,
    scenario_file: Path | None = None,
    scenario_name: str | None = None,
    seconds: float | None = None,
    video: Path | None = None,
    frame: Path | None = None,
    frame_time: float | None = None,
    size: tuple[int, int] = (320, 240),
) -> Walk:
    """``biped walk``'s job: one seeded episode (module doc), optionally filmed (``video``,
    an mp4) or photographed (``frame``, a png at plan time ``frame_time``); a progress line
    goes to stderr while it films or when stderr is a terminal.

    Raises
    ------
    ValueError
        ``frame_time`` without ``frame``; a bad config, scenario file or name.
    """
    if frame_time is not None and frame is None:
        raise ValueError("--frame-time needs --frame FILE.png")
    config = RunConfig.load(config_dir, ideal_sensors=ideal_sensors)
    source = provenance(config_dir)
    scenario = pick_scenario(scenario_file, scenario_name)
    rendering = video is not None or frame is not None
    recorder = (
        WalkRecorder(size, video is not None, frame_time, frame is not None) if rendering else None
    )
    interactive = bool(getattr(sys.stderr, "isatty", lambda: False)())
    observer = WalkObserver(seconds, recorder, progress=rendering or interactive)
    try:
        report = run_episode(
            config, analytic_mode(mode), seed, scenario, seconds=seconds, on_tick=observer
        )
    finally:
        observer.close()
    walked_s = report.ticks * float(observer.controller.plan.dt)
    disturbance: Disturbance = observer.controller.disturbance
    outputs: dict[str, Any] = {}
    if recorder is not None:
        recorder.finish(observer.controller, report.ticks)
        if video is not None:
            print(f"writing {video} ...", file=sys.stderr, flush=True)
        outputs = recorder.save(video, frame)
    return Walk(
        report=report,
        scenario=scenario,
        disturbance=disturbance,
        pushes=list(disturbance.push_events(until_s=walked_s)),
        walked_s=walked_s,
        outputs=outputs,
        source=source,
    )
