"""The run card: what a training run was, written beside its outputs (and updated at its end).

Resolved config, seed, package versions, commit, wall time and steps/s; ``status`` is
``running`` until the run finishes. Written atomically (temporary file, then rename).
A run resumed across sessions may train on several commits: ``segments`` lists each start
and resume, the step it began from and the commit it ran on (a start from scratch begins
the list again). The commit ignores the run's own directory (an experiment's, for its runs),
so a run written inside the repository (under ``docs/results/``) is not ``+dirty`` by its
own checkpoints.

``robot`` is the robot a policy was trained on: the resolved robot, gait, sensor, estimator
and corrector configuration (``RunConfig``) of the run's config dir. A policy evaluated on a
robot configured otherwise (another estimator gain, say, which changes its observations) is
still evaluated, but :func:`robot_differences` names what differs, and ``biped evaluate``
prints it.

Its paths (``config.env.config_dir``, ``env_resolved.config_dir``, ``provenance.config_dir``)
are relative to the run directory (``training/common/paths.py``): :func:`read_run_card`
resolves them.
"""

from __future__ import annotations

import json
import platform
from importlib import metadata
from pathlib import Path
from typing import Any

from envs.resources import CONFIG_DIR
from training.common.atomic import write_text_atomically
from training.common.paths import loaded_config_dir, stored_config_dir
from training.common.provenance import provenance
from training.rl.train_config import TrainConfig

PACKAGES = ("biped-fts-ins", "stable-baselines3", "torch", "gymnasium", "mujoco", "numpy")


def package_versions() -> dict[str, str]:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "absent"
    versions["python"] = platform.python_version()
    return versions


def resolved_env(cfg: TrainConfig) -> dict[str, Any]:
    """The env's every field as the run resolves it (``env.yaml`` of its config dir and the
    run's overrides), with the action units (the foot residual's, the step channel's bounds)
    and the hybrid's base made explicit: what a policy was trained on."""
    from envs.env_config import EnvConfig
    from envs.episode import RunConfig

    env = EnvConfig.resolve(None, cfg.env_fields())
    correction = RunConfig.load(env.configs).correction
    residual = env.residual or correction.residual
    step = env.step or correction.step
    return {
        **env.to_dict(),
        "residual": residual.to_dict(),
        "step": step.to_dict(),
        "hybrid_base": env.hybrid_base or correction.hybrid_base,
    }


def robot_config(config_dir: Path) -> dict[str, Any]:
    """The resolved robot configuration of ``config_dir`` (the card's ``robot``), as JSON."""
    from envs.episode import RunConfig

    resolved: dict[str, Any] = json.loads(
        json.dumps(RunConfig.load(config_dir).to_dict(), default=str)
    )
    return resolved


def robot_differences(trained: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """Every leaf where two robot configurations differ, as ``path: trained -> now``.

    A section or field the trained card does not have at all is one added to the
    configuration since (the step channel's ``correction.step``, say): the card cannot
    differ on it, and it is not listed."""
    differences: list[str] = []

    def walk(a: Any, b: Any, path: str) -> None:
        if isinstance(a, dict) and isinstance(b, dict):
            for key in sorted(set(a) | set(b)):
                if key not in a:
                    continue
                walk(a.get(key), b.get(key), f"{path}.{key}" if path else str(key))
        elif a != b:
            differences.append(f"{path}: {a!r} -> {b!r}")

    walk(trained, now, "")
    return differences


def outputs_beside(own_output: Path, reads: Path) -> list[Path]:
    """What a run card's commit ignores: ``own_output``, less the branch of it that holds
    the config dir the run reads (an experiment's ``configs/`` copy, which a change must
    still mark ``+dirty``)."""
    own, reads = own_output.resolve(), reads.resolve()
    if not reads.is_relative_to(own):
        return [own]
    aside, here = [], own
    for part in reads.relative_to(own).parts:
        aside += [entry for entry in sorted(here.iterdir()) if entry.name != part]
        here = here / part
    return aside


def write_run_card(
    out: Path, cfg: TrainConfig, seed: int, *, own_output: Path | None = None,
    begins_at: int | None = None, **fields: Any,
) -> dict[str, Any]:  # fmt: skip
    """Write ``out/run_card.json`` (fields: status, wall_s, steps_per_s, best, ...);
    ``own_output`` the directory whose changes the commit ignores (default ``out``; the
    config dir the run reads, when inside it, aside: :func:`outputs_beside`);
    ``begins_at``, the step a start (0) or a resume begins from, adds a segment."""
    path = out / "run_card.json"
    previous: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
    env_dir = cfg.env.get("config_dir")
    config = cfg.to_dict()
    config["env"] = stored_config_dir(config["env"], out)
    reads = Path(env_dir) if env_dir else CONFIG_DIR
    source = provenance(reads, exclude=outputs_beside(own_output or out, reads))
    segments = list(previous.get("segments", []))
    if begins_at is not None:
        # a resume continues from its checkpoint: what ran past it was trained again
        segments = [s for s in segments if s["from_timesteps"] < begins_at] if begins_at else []
        segments.append({"from_timesteps": int(begins_at), "commit": source["commit"]})
    card = {
        **previous,
        "config": config,
        "env_resolved": stored_config_dir(resolved_env(cfg), out),
        "seed": seed,
        "packages": package_versions(),
        "provenance": stored_config_dir(source, out),
        "robot": robot_config(reads),
        "segments": segments,
        **fields,
    }
    write_text_atomically(path, json.dumps(card, indent=2, default=str))
    return card


def read_run_card(path: Path) -> dict[str, Any]:
    """A run card with its stored paths resolved against its directory (absolute)."""
    card: dict[str, Any] = json.loads(path.read_text())
    base = path.parent
    if isinstance(card.get("config", {}).get("env"), dict):
        card["config"]["env"] = loaded_config_dir(card["config"]["env"], base)
    for key in ("env_resolved", "provenance"):
        if isinstance(card.get(key), dict):
            card[key] = loaded_config_dir(card[key], base)
    return card
