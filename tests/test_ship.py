"""biped ship: the best-validated run as a model dir that carries the robot it was trained
on, and the evaluation's note when the robot it walks is configured otherwise."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from envs.walk_env import BipedWalkEnv
from training.rl.train_config import TrainConfig


def _finished_run(directory: Path, configs: Path, score: float, step: int) -> Path:
    """A run directory as ``train()`` leaves it: ``best/`` (model, statistics, state with its
    validation score) and a finished run card."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.rl.ppo import build_model
    from training.rl.run_card import write_run_card
    from training.rl.run_files import save_atomically

    cfg = TrainConfig.from_mapping(
        {"mode": "hybrid", "env": {"config_dir": str(configs)}, "n_envs": 1,
         "ppo": {"n_steps": 64, "batch_size": 32}}
    )  # fmt: skip
    fields = cfg.env_fields() | {"disturbances": None}
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**fields)]))
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    save_atomically(model, venv, directory / "best", {"timesteps": step, "seed": 0, "score": score})
    write_run_card(directory, cfg, 0, status="finished")
    _CONFIGS_OF[directory] = configs.resolve()
    return directory


_CONFIGS_OF: dict[Path, Path] = {}  # the config dir each run was trained on


@pytest.fixture(scope="module")
def two_runs(short_configs: Path, tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    root = tmp_path_factory.mktemp("runs")
    return [
        _finished_run(root / "hybrid-0", short_configs, score=1.5, step=100),
        _finished_run(root / "hybrid-1", short_configs, score=1.8, step=300),
    ]


def test_ship_takes_the_best_validated_run(two_runs: list[Path], tmp_path: Path) -> None:
    from training.rl.policy import SavedPolicy
    from training.rl.ship import ship

    # deeper than the runs: a path left as the run stored it would name another directory
    shipped = ship(two_runs, tmp_path / "project" / "models" / "hybrid")
    card = json.loads((shipped / "run_card.json").read_text())
    # every path relative to the model directory (training/common/paths.py), naming the same runs
    trained_in = card["trained_in"]
    assert not Path(trained_in["run"]).is_absolute()
    assert (shipped / trained_in["run"]).resolve() == two_runs[1].resolve()
    assert {(shipped / run).resolve() for run in trained_in["chosen_among"]} == {
        run.resolve() for run in two_runs
    }
    assert card["config"]["env"]["config_dir"] == card["env_resolved"]["config_dir"] == "configs"
    assert not Path(card["provenance"]["config_dir"]).is_absolute()  # portable: relative
    assert (shipped / card["provenance"]["config_dir"]).resolve() == _CONFIGS_OF[two_runs[1]]
    assert card["trained_in"]["validation_score"] == 1.8
    assert card["trained_in"]["validation_step"] == 300
    assert set(card["trained_in"]["chosen_among"].values()) == {1.5, 1.8}
    for name in ("model.zip", "vecnormalize.pkl", "state.json"):
        assert (shipped / name).read_bytes() == (two_runs[1] / "best" / name).read_bytes()
    assert SavedPolicy(shipped).mode == "hybrid"
    # the robot's files come along: walking on them is walking on the trained robot
    assert SavedPolicy(shipped).robot_differences(shipped / "configs") == []


def test_robot_differences_name_the_changed_field(
    two_runs: list[Path], short_configs: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The same config dir: no difference; one estimator gain changed: exactly that field,
    with both values; a card from before ``robot`` was recorded gets it from its config dir."""
    from training.rl.policy import SavedPolicy
    from training.rl.ship import ship

    card_file = two_runs[0] / "run_card.json"
    card = json.loads(card_file.read_text())
    card.pop("robot")  # as the cards written before the field
    card_file.write_text(json.dumps(card))
    shipped = ship(two_runs[:1], tmp_path / "model")
    policy = SavedPolicy(shipped)
    assert policy.robot_differences(short_configs) == []

    other = tmp_path / "other_configs"
    shutil.copytree(short_configs, other)
    estimation = yaml.safe_load((other / "estimation.yaml").read_text())
    trained_gain = estimation["attitude"]["vertical_gain"]
    estimation["attitude"]["vertical_gain"] = trained_gain * 2
    (other / "estimation.yaml").write_text(yaml.safe_dump(estimation))
    differences = policy.robot_differences(other)
    assert len(differences) == 1
    assert "attitude.vertical_gain" in differences[0]
    assert f"{trained_gain!r} -> {trained_gain * 2!r}" in differences[0]
    from training.rl.policy import trained_robot_differences

    # the card alone, as biped evaluate reads it before loading any policy
    assert trained_robot_differences(shipped, other) == differences
    from training.experiments.evaluate import _note_robot_differences

    _note_robot_differences(shipped, other)
    assert "trained on a robot configured otherwise" in capsys.readouterr().out


def test_ship_refuses_what_is_not_a_finished_run(two_runs: list[Path], tmp_path: Path) -> None:
    from training.rl.ship import ship

    with pytest.raises(FileNotFoundError, match="not a finished run"):
        ship([tmp_path], tmp_path / "out")
    unfinished = tmp_path / "running"
    shutil.copytree(two_runs[1], unfinished)
    card = json.loads((unfinished / "run_card.json").read_text())
    (unfinished / "run_card.json").write_text(json.dumps({**card, "status": "running"}))
    with pytest.raises(ValueError, match=r"not finished.*running \('running'\)"):
        ship([unfinished], tmp_path / "out")
    # nor among finished ones, though it validates lower and would not be chosen (it
    # still counts in its arm's mean, and may yet validate higher)
    lower = tmp_path / "running_lower"
    shutil.copytree(two_runs[0], lower)
    card = json.loads((lower / "run_card.json").read_text())
    (lower / "run_card.json").write_text(json.dumps({**card, "status": "interrupted"}))
    with pytest.raises(ValueError, match="not finished") as refused:
        ship([two_runs[1], lower], tmp_path / "out")
    assert f"{lower} ('interrupted')" in str(refused.value)
    assert str(two_runs[1]) not in str(refused.value)
    assert not (tmp_path / "out").exists()


def test_a_field_added_since_training_is_no_difference() -> None:
    from training.rl.run_card import robot_differences

    trained = {"correction": {"residual": {"max_translation": 0.003}}}
    now = {"correction": {"residual": {"max_translation": 0.002}, "step": {"max_timing": 0.1}}}
    assert robot_differences(trained, now) == [
        "correction.residual.max_translation: 0.003 -> 0.002"
    ]
    # a field the card has and the configuration dropped is still a difference
    assert robot_differences(now, trained) == [
        "correction.residual.max_translation: 0.002 -> 0.003",
        "correction.step: {'max_timing': 0.1} -> None",
    ]


def test_the_shipped_configs_hold_a_distribution_and_the_files_it_includes(tmp_path: Path) -> None:
    """A model trained on ``training_faults.yaml`` (which includes ``training.yaml``) ships
    both: the copy loads to the same distribution as the config dir it was trained on."""
    from envs.distribution import DisturbanceDistribution
    from envs.resources import CONFIG_DIR
    from training.rl.ship import copy_robot_files

    name = "disturbances/training_faults.yaml"
    copy_robot_files(CONFIG_DIR, name, tmp_path / "configs")
    for file in ("robot.yaml", "gait.yaml", "disturbances/training.yaml"):
        assert (tmp_path / "configs" / file).is_file(), file
    shipped = DisturbanceDistribution.load(tmp_path / "configs" / name)
    assert shipped.entries == DisturbanceDistribution.load(CONFIG_DIR / name).entries


def test_by_arm_chooses_the_arm_by_its_mean_then_its_best_run(
    short_configs: Path, tmp_path: Path
) -> None:
    """hybrid_step validates 1.5 and 1.4 (mean 1.45), hybrid_foot 1.6 and 1.2 (mean 1.4):
    by arm, hybrid_step-0 ships although hybrid_foot-0 has the single best score (which a
    plain ship takes); a run not named <arm>-<seed> is refused by arm."""
    from training.rl.ship import ship

    scores = {"hybrid_step-0": 1.5, "hybrid_step-1": 1.4, "hybrid_foot-0": 1.6,
              "hybrid_foot-1": 1.2}  # fmt: skip
    runs = [_finished_run(tmp_path / n, short_configs, s, 100) for n, s in scores.items()]
    card = json.loads((ship(runs, tmp_path / "by_arm", by_arm=True) / "run_card.json").read_text())
    assert Path(card["trained_in"]["run"]).name == "hybrid_step-0"
    assert card["trained_in"]["arm_means"] == pytest.approx({"hybrid_step": 1.45,
                                                             "hybrid_foot": 1.4})  # fmt: skip
    plain = json.loads((ship(runs, tmp_path / "plain") / "run_card.json").read_text())
    assert Path(plain["trained_in"]["run"]).name == "hybrid_foot-0"
    assert "arm_means" not in plain["trained_in"]
    odd = _finished_run(tmp_path / "best_one", short_configs, 1.9, 100)
    with pytest.raises(ValueError, match="<arm>-<seed>"):
        ship([*runs, odd], tmp_path / "odd", by_arm=True)
