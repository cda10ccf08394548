"""A headless OpenGL backend when none is asked for and there is no display (envs/headless.py).

MuJoCo reads ``MUJOCO_GL`` once, at its import; unset on a machine without a display it
takes GLFW, and ``render_mode="rgb_array"`` died with ``mujoco.FatalError`` (no OpenGL
platform library loaded). A set ``MUJOCO_GL`` must never change.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from envs.headless import choose_headless_backend, headless_backend

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("environ", "platform", "expected"),
    [
        ({}, "linux", "egl"),
        ({"DISPLAY": ""}, "linux", "egl"),  # an empty DISPLAY is no display
        ({"DISPLAY": ":0"}, "linux", None),
        ({"WAYLAND_DISPLAY": "wayland-0"}, "linux", None),
        ({"MUJOCO_GL": "osmesa"}, "linux", None),
        ({"MUJOCO_GL": "glfw"}, "linux", None),
        ({"MUJOCO_GL": ""}, "linux", None),  # set, even empty: the user's choice
        ({}, "darwin", None),
        ({}, "win32", None),
    ],
)
def test_backend_only_when_unset_and_headless(
    environ: dict[str, str], platform: str, expected: str | None
) -> None:
    assert headless_backend(environ, platform) == expected


def test_choosing_sets_only_an_unset_variable() -> None:
    environ: dict[str, str] = {"PATH": "/bin"}
    if sys.platform.startswith("linux"):
        assert choose_headless_backend(environ) == "egl"
        assert environ == {"PATH": "/bin", "MUJOCO_GL": "egl"}
    kept = {"MUJOCO_GL": "osmesa"}
    assert choose_headless_backend(kept) is None
    assert kept == {"MUJOCO_GL": "osmesa"}


def _python(code: str, **extra: str) -> str:
    environ = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    environ.pop("WAYLAND_DISPLAY", None)
    result = subprocess.run(
        [sys.executable, "-c", code],
        cwd=ROOT,
        env={**environ, **extra},
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout.strip()


_BACKEND = (
    "import envs, mujoco, os\n"
    "from mujoco.rendering.classic import gl_context\n"
    "print(os.environ.get('MUJOCO_GL'), gl_context.GLContext.__module__)"
)


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the headless default is Linux's")
def test_import_envs_picks_egl_before_mujoco_and_keeps_a_set_backend() -> None:
    assert _python(_BACKEND) == "egl mujoco.egl"
    assert _python(_BACKEND, MUJOCO_GL="osmesa").split()[0] == "osmesa"
    assert _python(_BACKEND, DISPLAY=":99").split()[0] == "None"


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the headless default is Linux's")
def test_rgb_array_renders_without_mujoco_gl_or_a_display() -> None:
    code = (
        "import gymnasium as gym, numpy as np, envs\n"
        "env = gym.make('BipedWalk-v0', mode='paper', render_mode='rgb_array')\n"
        "env.reset(seed=0)\n"
        "frame = env.render()\n"
        "print(frame.shape, frame.dtype, int(frame.std() > 5))"
    )
    assert _python(code) == "(240, 320, 3) uint8 1"
