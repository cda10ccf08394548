"""What the commands share: argparse types that reject bad values up front, naming the flag
(argparse adds its name), and the analytic modes a command may walk."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

from envs.correction_stage import MODES, POLICY_MODES, Mode

ANALYTIC_MODES: tuple[Mode, ...] = tuple(m for m in MODES if m not in POLICY_MODES)
MODES_NOT_YET = (
    f"{', '.join(POLICY_MODES)}: run a trained policy with biped evaluate --model DIR "
    "(biped train makes one)"
)


def nonnegative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value) or value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def nonnegative_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"must be a number >= 0, got {text}")
    return value


def frame_size(largest: tuple[int, int]) -> Callable[[str], tuple[int, int]]:
    """A type for ``WxH`` pixel sizes: even (the video codec's chroma), 16 to ``largest``."""

    def parse(text: str) -> tuple[int, int]:
        parts = text.lower().split("x")
        if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
            raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT such as 640x480, got {text!r}")
        width, height = (int(p) for p in parts)
        for name, value, limit in (("width", width, largest[0]), ("height", height, largest[1])):
            if not 16 <= value <= limit or value % 2:
                raise argparse.ArgumentTypeError(
                    f"{name} must be an even number of pixels in [16, {limit}], got {value}"
                )
        return width, height

    return parse


def analytic_mode(name: str) -> Mode:
    """``name`` as the analytic correction mode it names (``envs.correction_stage.MODES``
    without the policy modes); a ``ValueError`` listing them otherwise."""
    for mode in ANALYTIC_MODES:
        if mode == name:
            return mode
    raise ValueError(f"mode {name!r} is not an analytic mode: one of {list(ANALYTIC_MODES)}")
