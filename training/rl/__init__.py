"""PPO on ``BipedWalk-v0``: one run (:mod:`.ppo`), its directory (:mod:`.run_files`), its
callbacks, its policy, and what is made of a finished run (ship, export)."""
