"""Evaluations and comparisons of contenders (analytic modes, trained policies) on the same
episodes: suites, paired intervals, comparisons over seeds, sweeps, baseline tuning."""
