"""The OpenGL backend MuJoCo renders with when none is asked for, chosen before it is imported.

MuJoCo picks its backend from ``MUJOCO_GL`` once, when ``mujoco`` is first imported; unset,
it is GLFW, which needs a display: on a headless machine ``render_mode="rgb_array"`` then
died with MuJoCo's ``FatalError`` (no OpenGL platform library loaded). ``biped`` sets
``MUJOCO_GL=egl`` itself (``training/cli.py``); importing :mod:`envs` (which registers
``BipedWalk-v0``, so every ``gym.make`` of it) does the same on Linux when there is no
display (no ``DISPLAY`` nor ``WAYLAND_DISPLAY``). A ``MUJOCO_GL`` that is set, even
empty, is never changed, and with a display GLFW stays MuJoCo's choice. Import ``envs``
before ``mujoco`` (or set ``MUJOCO_GL`` yourself): a MuJoCo already imported keeps the
backend it chose.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, MutableMapping

HEADLESS_BACKEND = "egl"


def headless_backend(environ: Mapping[str, str], platform: str) -> str | None:
    """The ``MUJOCO_GL`` to set for this environment and ``sys.platform``, or ``None`` to
    leave MuJoCo's own choice: ``"egl"`` on Linux with no ``MUJOCO_GL`` and no display."""
    if "MUJOCO_GL" in environ or not platform.startswith("linux"):
        return None
    if environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return None
    return HEADLESS_BACKEND


def choose_headless_backend(environ: MutableMapping[str, str] | None = None) -> str | None:
    """Sets ``MUJOCO_GL`` in ``environ`` (``os.environ``) to :func:`headless_backend`'s
    choice, if any; returns what it set."""
    target = os.environ if environ is None else environ
    backend = headless_backend(target, sys.platform)
    if backend is not None:
        target["MUJOCO_GL"] = backend
    return backend
