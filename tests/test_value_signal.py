"""The critic's fall-prediction signal (issue 22, item 7; training/experiments/value_signal.py):
the ranking AUC worked by hand, and the reading taken in the run's own env after a push."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from envs.scenarios import Scenario
from training.experiments.value_signal import fall_prediction, ranking_auc

PUSH = Scenario.from_mapping(
    {
        "name": "push_signal",
        "families": [
            {"family": "push", "force_n": 150.0, "duration_s": 0.1, "azimuth_deg": 90.0,
             "start_s": 1.0}
        ],
    }
)  # fmt: skip


def test_the_auc_counts_the_pairs_ranked_right_and_ties_half() -> None:
    # pairs (fell, stood): (.1,.3) (.1,.5) (.1,.9) right; (.5,.3) wrong; (.5,.5) tie; (.5,.9)
    assert ranking_auc([0.1, 0.5], [0.3, 0.5, 0.9]) == pytest.approx(4.5 / 6)
    assert ranking_auc([0.3, 0.5, 0.9], [0.1, 0.5]) == pytest.approx(1 - 4.5 / 6)
    assert ranking_auc([-1.0, -2.0], [3.0]) == 1.0
    assert ranking_auc([2.0], [1.0, 0.0]) == 0.0
    assert math.isnan(ranking_auc([], [1.0])) and math.isnan(ranking_auc([1.0], []))


@pytest.mark.slow
def test_the_value_is_read_after_the_push_in_the_runs_own_env(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """An asymmetric run's critic is read once an episode, on its full input (actor and
    truth groups), at the first tick 0.3 s or more after the push began; a scenario without
    a push is a named error."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from envs.walk_env import BipedWalkEnv
    from training.rl.ppo import build_model
    from training.rl.run_card import write_run_card
    from training.rl.run_files import FINAL, save_atomically
    from training.rl.train_config import TrainConfig

    cfg = TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {
                "config_dir": str(short_configs),
                "observation": {"privileged": ["com_error", "push"]},
            },
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 64},
            "validation": None,
        }
    )
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())]))
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    run = tmp_path / "run"
    save_atomically(model, venv, run / FINAL, {"timesteps": 0, "seed": 0, "wall_s": 0.0})
    write_run_card(run, cfg, 0, status="finished")

    read: list[tuple[int, int]] = []  # (ticks since the reset, input size) of each reading
    original = BipedWalkEnv.step
    ticks = {"n": 0}

    def counting_step(self: BipedWalkEnv, action: np.ndarray):  # type: ignore[no-untyped-def]
        ticks["n"] += 1
        return original(self, action)

    reset = BipedWalkEnv.reset

    def counting_reset(self: BipedWalkEnv, **kwargs):  # type: ignore[no-untyped-def]
        ticks["n"] = 0
        return reset(self, **kwargs)

    monkeypatch.setattr(BipedWalkEnv, "step", counting_step)
    monkeypatch.setattr(BipedWalkEnv, "reset", counting_reset)
    from training.rl.asymmetric import AsymmetricActorCriticPolicy

    predict = AsymmetricActorCriticPolicy.predict_values

    def recording(self, obs):  # type: ignore[no-untyped-def]
        read.append((ticks["n"], int(obs.shape[-1])))
        return predict(self, obs)

    monkeypatch.setattr(AsymmetricActorCriticPolicy, "predict_values", recording)
    episodes = [(PUSH, 3), (PUSH, 4)]
    result = fall_prediction(run / FINAL, episodes)
    assert len(result.fell) + len(result.stood) + result.fell_before == 2
    assert len(read) == len(result.fell) + len(result.stood) == 2
    # the readings: 20 actor numbers + 6 + 3 truth, at the first tick 0.3 s after 1.0 s
    assert [size for _, size in read] == [29] * len(read)
    assert [tick for tick, _ in read] == [130, 130]
    assert all(math.isfinite(v) for v in result.fell + result.stood)
    with pytest.raises(ValueError, match="no push"):
        fall_prediction(run / FINAL, [(Scenario.from_mapping({"name": "flat"}), 0)])


def test_the_curve_signals_read_the_rise_after_200k_and_the_exploration_std() -> None:
    from training.experiments.value_signal import curve_signals

    def scores(*pairs: tuple[int, float]) -> list[dict[str, float]]:
        return [{"timesteps": float(t), "score": s} for t, s in pairs]

    metrics = [{"timesteps": 1024.0, "action_std": 0.135}, {"timesteps": 2048.0},
               {"timesteps": 3072.0, "action_std": 0.114}]  # fmt: skip
    # the pilot's plain hybrid, seed 0: 1.48 at 100k, never as high again
    flat = curve_signals(scores((100_352, 1.48), (200_704, 1.10), (300_032, 1.27)), metrics)
    assert flat == {"rising_after_200k": False, "action_std_first": 0.135,
                    "action_std_last": 0.114}  # fmt: skip
    rising = curve_signals(scores((100_000, 1.0), (200_000, 1.1), (400_000, 1.2)), [])
    assert rising == {"rising_after_200k": True, "action_std_first": None,
                      "action_std_last": None}  # fmt: skip
    # 200k itself counts as early; nothing after it is no rise
    assert not curve_signals(scores((100_000, 1.0), (200_000, 1.3)), [])["rising_after_200k"]
    assert not curve_signals(scores((300_000, 1.3)), [])["rising_after_200k"]
