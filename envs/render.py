"""Headless frames of the walking robot from the model's tracking camera (``track``).

On a machine without a display MuJoCo needs ``MUJOCO_GL=egl`` (or ``osmesa``) before it is
imported; importing ``envs`` sets ``egl`` when ``MUJOCO_GL`` is unset and there is no display
(``envs/headless.py``), and never changes a set one. The renderer is rebuilt when the model
changes (a disturbed episode compiles its own model).
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

CAMERA = "track"


class TrackingRenderer:
    """RGB frames (height, width, 3) uint8 of ``data`` seen by the tracking camera."""

    def __init__(self, width: int = 320, height: int = 240) -> None:
        self.width, self.height = width, height
        self._renderer: mujoco.Renderer | None = None
        self._model: mujoco.MjModel | None = None

    def render(self, model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.uint8]:
        if self._renderer is None or self._model is not model:
            self.close()
            # the offscreen buffer must hold the frame (the model asks for 960x720)
            model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
            model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
            self._renderer = mujoco.Renderer(model, self.height, self.width)
            self._model = model
        self._renderer.update_scene(data, camera=CAMERA)
        return np.asarray(self._renderer.render()).copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        self._renderer = None
        self._model = None
