"""Selection says what it chose: a model contender's label and record carry its run and the
step count its checkpoint was trained to (its ``state.json``); a validation prints its
progress (the final one runs after the training line's 100 %)."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from envs.scenarios import Scenario
from training.experiments.contenders import contender_label
from training.rl.policy import checkpoint_steps


def test_a_model_label_names_its_run_and_its_checkpoint_step() -> None:
    assert contender_label("model:/x/runs/hybrid-2/best", "hybrid", 8192) == "hybrid:hybrid-2@8,192"
    assert contender_label("model:/x/models/learned", "learned", 400_000) == (
        "learned:learned@400,000"
    )
    assert contender_label("model:/x/runs/hybrid-2/final", "hybrid") == "hybrid:hybrid-2"
    assert contender_label("paper", "hybrid", 8192) == "paper"  # an analytic mode as it is


def test_the_checkpoint_step_is_read_from_its_state(tmp_path: Path) -> None:
    (tmp_path / "best").mkdir()
    (tmp_path / "best" / "state.json").write_text(json.dumps({"timesteps": 24576, "seed": 0}))
    assert checkpoint_steps(tmp_path / "best") == 24576
    assert checkpoint_steps(tmp_path) is None  # no state.json: unknown, not 0


def test_a_policy_record_carries_its_checkpoint_and_step(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The record ``biped evaluate --model`` writes for a run's best/ trained to 8,192
    steps (the policy and its episode stubbed: the bookkeeping is what is tested)."""
    import training.experiments.evaluate as evaluate
    import training.rl.policy as policy_module

    model = tmp_path / "runs" / "hybrid-0" / "best"
    policy = SimpleNamespace(mode="hybrid", timesteps=8192)
    monkeypatch.setitem(evaluate._POLICIES, str(model), (policy, object()))

    def episode(env: Any, act: Any, scenario: Scenario, seed: int) -> dict[str, Any]:
        return {"scenario": scenario.name, "seed": seed}

    monkeypatch.setattr(policy_module, "policy_episode", episode)
    flat = Scenario.from_mapping({"name": "flat"})
    record = evaluate._policy_record(
        f"model:{model}", "model:../runs/hybrid-0/best", "configs", False, flat, 3
    )
    assert record["mode"] == "hybrid:hybrid-0@8,192"
    assert (record["checkpoint"], record["checkpoint_steps"]) == ("best", 8192)
    assert record["model"] == "../runs/hybrid-0/best"


def test_a_validation_prints_its_progress(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Three validation episodes at 24,576 steps (episodes stubbed, saves not written):
    stderr counts them to 3/3 under the step count."""
    from training.rl.callbacks import RunCallbacks
    from training.rl.train_config import TrainConfig

    record = {"fell": False, "steps_on_plan": 4, "steps_planned": 4,
              "quality": {"mutual_force_l_rms": 30.0}}  # fmt: skip
    monkeypatch.setattr("training.rl.callbacks.policy_episode", lambda *_: record)
    monkeypatch.setattr("training.rl.callbacks.save_atomically", lambda *_: None)
    cfg = TrainConfig.from_mapping({"mode": "hybrid", "n_envs": 1})
    venv = SimpleNamespace(normalize_obs=lambda obs: obs)
    callbacks = RunCallbacks(cfg, seed=0, out=tmp_path, venv=venv, elapsed_before=0.0)
    callbacks._episodes = [(None, 0), (None, 1), (None, 2)]  # type: ignore[list-item]
    callbacks._eval_env = object()
    callbacks.model = SimpleNamespace(predict=lambda obs, deterministic: (obs, None))  # type: ignore[assignment]
    callbacks.num_timesteps = 24576
    assert callbacks.validate() == 2.0
    progress = capsys.readouterr().err
    assert "validation at 24,576 steps: 3/3 (100%" in progress


def test_a_table_never_cuts_a_label(capsys: pytest.CaptureFixture[str]) -> None:
    """A row wider than 160 columns (the evaluation table with a model's label): every
    cell printed whole."""
    from training.common.display import print_table

    label, scenario = "hybrid:hybrid_curriculum_half_unit-1@400,384", "val_landing_errors_severe"
    print_table(
        "t",
        [
            {
                "scenario": scenario,
                "mode": label,
                **{f"figure {i}": "12.34 ± 5.67" for i in range(12)},
            }
        ],
    )
    out = capsys.readouterr().out
    assert label in out and scenario in out
    assert max(len(line) for line in out.splitlines()) > 160  # wider than the old cap
