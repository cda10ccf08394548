"""stable-baselines3, torch and the ``biped`` command line, by job (README, "How it is built").

- :mod:`training.commands`: one module per ``biped`` command; it parses and calls.
- :mod:`training.tools`: the walk, the demo, the calibration, the benchmarks, the INS stand.
- :mod:`training.experiments`: evaluation, comparison, sweeps, baseline tuning.
- :mod:`training.rl`: PPO runs, their files, callbacks, policies, export.
- :mod:`training.common`: the helpers below all three.

Imports run one way: commands -> tools -> experiments -> rl -> common -> ``envs``
(``tests/test_import_layers.py``).
"""
