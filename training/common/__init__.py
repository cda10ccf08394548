"""What every job of ``training`` shares: argument checks, portable paths, provenance,
progress lines, the worker pool, tables and figures, the statistics. Imports ``envs`` at most."""
