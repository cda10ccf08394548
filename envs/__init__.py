"""The biped's MuJoCo side: model, sensors, gait, kinematics, the controller's stages, the
scenarios, and the Gymnasium env. Importing ``envs`` registers ``BipedWalk-v0``
(``envs/walk_env.py``), with ``max_episode_steps`` the length of the embedded default walk
(the env also truncates at its own plan's end, whatever walk ``config_dir`` holds)."""

from gymnasium.envs.registration import register, registry

from envs.gait import GaitConfig

ENV_ID = "BipedWalk-v0"

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="envs.walk_env:BipedWalkEnv",
        max_episode_steps=GaitConfig().n_ticks,
    )
