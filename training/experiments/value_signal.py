"""An early signal of a training run (issue 22, item 7): does its critic see a fall coming?

At a decision instant, ``delay_s`` after an episode's first push starts, the run's value
function is read on the observation it is given there (its critic's input: the privileged
groups too, for an asymmetric run); the episode then walks on to its end. The signal is
the area under the ROC curve of the value as a predictor of the fall:
``AUC = P(V(falls) < V(stands))`` over every (falling, standing) pair, ties counted half
(Mann-Whitney). 0.5 is a critic that cannot tell; 1 one that ranks every falling episode
below every standing one. The credit a fall sends back to the push that decided it runs
through this value (GAE, λ·γ per tick), so a critic near 0.5 gives the actor no gradient
toward what the push needed.

Episodes are pinned (scenario, seed) pairs of the validation suite's push scenarios, never
the evaluation's seeds; an episode that fell before the instant has no reading (counted in
``fell_before``), one without a push is refused.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from envs.scenarios import Scenario


@dataclass(frozen=True)
class FallPrediction:
    """The critic's readings of a set of episodes and how well they rank the falls."""

    auc: float  # NaN without both a falling and a standing episode
    fell: list[float] = field(default_factory=list)  # values of the episodes that fell
    stood: list[float] = field(default_factory=list)  # of those that stood to the end
    fell_before: int = 0  # episodes that fell before the instant (no reading)


def ranking_auc(fell: Sequence[float], stood: Sequence[float]) -> float:
    """``P(V_fell < V_stood)`` over all pairs, ties half (module doc); NaN when a side is
    empty."""
    if not fell or not stood:
        return float("nan")
    low = np.asarray(fell, dtype=np.float64)[:, None]
    high = np.asarray(stood, dtype=np.float64)[None, :]
    return float(np.mean((low < high) + 0.5 * (low == high)))


def fall_prediction(
    model_dir: Path,
    episodes: Sequence[tuple[Scenario, int]],
    *,
    delay_s: float = 0.3,
    config_dir: Path | None = None,
) -> FallPrediction:
    """The saved policy of ``model_dir`` walks each pinned episode deterministically in the
    env it was trained on (its run card's fields); its value is read ``delay_s`` after the
    episode's first push (module doc).

    Raises
    ------
    ValueError
        A non-positive ``delay_s``; an episode whose scenario draws no push.
    """
    from envs.walk_env import BipedWalkEnv
    from training.rl.policy import SavedPolicy

    if not delay_s > 0.0:
        raise ValueError(f"delay_s must be > 0, got {delay_s}")
    policy = SavedPolicy(model_dir)
    fields = {**policy.env_fields, "mode": policy.mode, "disturbances": None}
    if config_dir is not None:
        fields["config_dir"] = str(config_dir)
    env = BipedWalkEnv(**fields, episode_figures=False)
    fell: list[float] = []
    stood: list[float] = []
    fell_before = 0
    for scenario, seed in episodes:
        policy.reset()
        obs, _ = env.reset(options={"scenario": scenario, "seed": int(seed)})
        pushes = env.controller.disturbance.push_events()
        if not pushes:
            raise ValueError(f"scenario {scenario.name!r}, seed {seed}: no push to read after")
        instant = pushes[0].start_s + delay_s
        dt = float(env.controller.plan.dt)
        value: float | None = None
        tick = 0
        while True:
            if value is None and tick * dt >= instant:
                value = policy.value(obs)
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            tick += 1
            if terminated or truncated:
                break
        if value is None:
            fell_before += 1
        elif terminated:
            fell.append(value)
        else:
            stood.append(value)
    env.close()
    return FallPrediction(
        auc=ranking_auc(fell, stood), fell=fell, stood=stood, fell_before=fell_before
    )


SIGNALS_FILE = "signals.json"
RISE_AFTER_STEPS = 200_000


def push_episodes(episodes: Sequence[tuple[Scenario, int]]) -> list[tuple[Scenario, int]]:
    """The pinned episodes among ``episodes`` whose scenario pushes (its families list a
    ``push``): the validation episodes the fall signal reads."""
    return [(s, seed) for s, seed in episodes if any(f.family == "push" for f in s.families)]


def curve_signals(
    validation: Sequence[Mapping[str, float]], metrics: Sequence[Mapping[str, float]]
) -> dict[str, float | bool | None]:
    """``rising_after_200k`` (the best validation score after 200k steps above the best up
    to then; False without scores on both sides) and the first and last rollout's
    exploration std (None where ``metrics.csv`` has no ``action_std``)."""
    early = [r["score"] for r in validation if r["timesteps"] <= RISE_AFTER_STEPS]
    late = [r["score"] for r in validation if r["timesteps"] > RISE_AFTER_STEPS]
    stds = [r["action_std"] for r in metrics if "action_std" in r]
    return {
        "rising_after_200k": bool(early and late and max(late) > max(early)),
        "action_std_first": stds[0] if stds else None,
        "action_std_last": stds[-1] if stds else None,
    }


def early_signals(
    run: Path, episodes: Sequence[tuple[Scenario, int]], *, config_dir: Path | None = None
) -> dict[str, float | int | bool | None]:
    """A run's early signals (issue 22, item 7), saved in ``run/signals.json`` and read back
    while the run's final model is unchanged (its step count):

    - ``rising_after_200k``: its best validation score after 200k steps is above its best
      up to then (``validation.csv``);
    - ``action_std_first``, ``action_std_last``: the exploration std of its first and last
      rollout (``metrics.csv``);
    - ``fall_auc`` (and how many episodes fell, stood, fell before the reading): the critic's
      fall prediction on the push episodes of ``episodes`` (:func:`fall_prediction`), None
      without them.
    """
    import json

    from training.rl.policy import checkpoint_steps, model_directory
    from training.rl.run_files import read_metrics, read_validation

    model = model_directory(run)
    steps = checkpoint_steps(model)
    saved = run / SIGNALS_FILE
    if saved.is_file():
        signals = json.loads(saved.read_text())
        if signals.get("model_steps") == steps and signals.get("model") == model.name:
            return dict(signals)
    pushes = push_episodes(episodes)
    prediction = fall_prediction(model, pushes, config_dir=config_dir) if pushes else None
    signals = {
        "model": model.name,
        "model_steps": steps,
        **curve_signals(read_validation(run), read_metrics(run)),
        "fall_auc": None if prediction is None else prediction.auc,
        "fell": None if prediction is None else len(prediction.fell),
        "stood": None if prediction is None else len(prediction.stood),
        "fell_before": None if prediction is None else prediction.fell_before,
    }
    saved.write_text(json.dumps(signals, indent=2))
    return signals
