"""``biped bench``: speed benchmarks measured side by side in one run (sim, env, train,
soak), never in timed unit tests."""
