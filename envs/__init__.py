"""The biped's MuJoCo side: model, sensors, gait, kinematics, the controller's stages, the
scenarios, and the Gymnasium env. Importing ``envs`` registers ``BipedWalk-v0``
(``envs/walk_env.py``), with ``max_episode_steps`` the length of the embedded default walk
(the env also truncates at its own plan's end, whatever walk ``config_dir`` holds).

Importing ``envs`` first picks a headless OpenGL backend (``MUJOCO_GL=egl``) when none is
set and there is no display (``envs/headless.py``), before any of its modules imports
MuJoCo."""

from envs.headless import choose_headless_backend

choose_headless_backend()

from gymnasium.envs.registration import register, registry  # noqa: E402 (after the backend)

from envs.gait import GaitConfig  # noqa: E402

ENV_ID = "BipedWalk-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="envs.walk_env:BipedWalkEnv",
        max_episode_steps=GaitConfig().n_ticks,
    )
