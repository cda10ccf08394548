"""Which policy a run keeps and ships, and that it runs with the observation statistics it
was trained with (training/rl/callbacks.py, training/rl/ship.py, training/experiments/evaluate.py,
training/rl/policy.py, training/rl/ppo.py).

The truth is a crafted history: validation scores given in order, best/ state files
written by hand, VecNormalize statistics set to known values. A selection that kept the
last checkpoint, kept the earlier of two tied checkpoints or a lower score, shipped the run
given last, or a saved
policy that ran without its normalisation, would each change every reported result while
every run still finished.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from envs.walk_env import BipedWalkEnv
from training.rl.callbacks import RunCallbacks, validation_score
from training.rl.policy import model_directory
from training.rl.ppo import build_model
from training.rl.run_files import (
    BEST,
    CHECKPOINT,
    MODEL_FILE,
    NORMALISATION_FILE,
    STATE_FILE,
    complete_checkpoint,
    save_atomically,
)
from training.rl.train_config import TrainConfig


def _record(fell: bool, on_plan: int, planned: int = 4) -> dict[str, Any]:
    return {"fell": fell, "steps_on_plan": on_plan, "steps_planned": planned,
            "quality": {"mutual_force_l_rms": 30.0}}  # fmt: skip


def test_validation_score_is_the_standing_share_plus_the_share_of_steps_on_plan() -> None:
    """mean(stood) + mean(on plan / planned): 1/2 stood, (4/4 + 1/4) / 2 on plan."""
    records = [_record(False, 4), _record(True, 1)]
    assert validation_score(records) == pytest.approx(0.5 + 0.625)
    assert validation_score([_record(False, 4)] * 3) == 2.0
    assert validation_score([_record(True, 0)]) == 0.0


# ------------------------------------------------------------------ best/ during a run


class _Validations:
    """Callbacks whose validation episodes return the records given, one list per
    validation; the policy is a stub that returns its (normalised) observation, and saves
    are recorded, not written."""

    def __init__(
        self,
        out: Path,
        monkeypatch: pytest.MonkeyPatch,
        records: list[list[dict[str, Any]]],
        normalize_obs: bool = True,
    ) -> None:
        cfg = TrainConfig.from_mapping(
            {"mode": "hybrid", "n_envs": 1, "normalize": {"obs": normalize_obs}}
        )
        self.saved: list[tuple[str, dict[str, Any]]] = []
        self.actions: list[np.ndarray] = []
        self.episodes: list[tuple[Any, Any, int]] = []
        self.envs_built: list[dict[str, Any]] = []
        records_left = iter(record for validation in records for record in validation)

        def episode(env: Any, act: Any, scenario: Any, seed: int) -> dict[str, Any]:
            self.actions.append(act(np.array([1.0, -2.0], np.float32)))
            self.episodes.append((env, scenario, seed))
            return next(records_left)

        def build_env(**fields: Any) -> SimpleNamespace:
            self.envs_built.append(fields)
            return SimpleNamespace(fields=fields)

        monkeypatch.setattr(
            "training.rl.callbacks.save_atomically",
            lambda model, venv, directory, state: self.saved.append((directory.name, state)),
        )
        monkeypatch.setattr("training.rl.callbacks.policy_episode", episode)
        monkeypatch.setattr("envs.walk_env.BipedWalkEnv", build_env)
        venv = SimpleNamespace(normalize_obs=lambda obs: obs * 10.0)
        self.callbacks = RunCallbacks(cfg, seed=0, out=out, venv=venv, elapsed_before=0.0)
        self.callbacks._episodes = [("flat", 5000), ("push", 5001)]  # type: ignore[list-item]
        self.callbacks.model = SimpleNamespace(predict=self._predict)  # type: ignore[assignment]

    @staticmethod
    def _predict(observation: np.ndarray, deterministic: bool) -> tuple[np.ndarray, None]:
        assert deterministic, "validation runs the deterministic policy"
        return observation, None

    def validate_at(self, steps: list[int]) -> list[float]:
        scores = []
        for step in steps:
            self.callbacks.num_timesteps = step
            scores.append(self.callbacks.validate())
        return scores


def _validation(score: float) -> list[dict[str, Any]]:
    """Two standing episodes of 10 planned steps whose validation score is ``score``."""
    on_plan = round(10 * (score - 1.0))
    return [_record(False, on_plan, 10), _record(False, on_plan, 10)]


def test_best_is_saved_on_each_improvement_and_a_tie_goes_to_the_later(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Scores 1.0, 1.5, 1.2, 1.5, 1.7 at steps 1k..5k: best/ at 1k, 2k, 4k (a tie with the
    best so far: the later checkpoint replaces it) and 5k, never at 3k (lower), each with
    its score and step."""
    validations = [_validation(s) for s in (1.0, 1.5, 1.2, 1.5, 1.7)]
    validations[0] = [_record(True, 10, 10), _record(False, 0, 10)]  # 1/2 stood + 1/2 on plan
    validations[0][1]["quality"]["mutual_force_l_rms"] = 40.0
    run = _Validations(tmp_path, monkeypatch, validations)
    scores = run.validate_at([1000, 2000, 3000, 4000, 5000])
    assert scores == pytest.approx([1.0, 1.5, 1.2, 1.5, 1.7])
    assert [(name, state["timesteps"], state["score"]) for name, state in run.saved] == [
        (BEST, 1000, pytest.approx(1.0)), (BEST, 2000, pytest.approx(1.5)),
        (BEST, 4000, pytest.approx(1.5)), (BEST, 5000, pytest.approx(1.7)),
    ]  # fmt: skip
    assert run.callbacks.best_score == pytest.approx(1.7)
    # the policy saw the training statistics' normalisation of its observation, in one eval
    # env with the episode figures on, on each validation episode's (scenario, seed)
    np.testing.assert_array_equal(run.actions[0], [10.0, -20.0])
    assert run.actions[0].dtype == np.float32
    assert len(run.envs_built) == 1 and run.envs_built[0]["episode_figures"] is True
    env = run.episodes[0][0]
    assert env.fields is run.envs_built[0]
    assert run.episodes[:2] == [(env, "flat", 5000), (env, "push", 5001)]
    rows = (tmp_path / "validation.csv").read_text().splitlines()
    assert rows[0] == (
        "timesteps,wall_s,score,fall_rate,steps_on_plan,mutual_force_l_rms,score_low,score_high"
    )
    assert [row.split(",")[0] for row in rows[1:]] == ["1000", "2000", "3000", "4000", "5000"]
    first = dict(zip(rows[0].split(","), map(float, rows[1].split(",")), strict=True))
    assert (first["score"], first["fall_rate"], first["steps_on_plan"]) == (1.0, 0.5, 5.0)
    assert first["mutual_force_l_rms"] == 35.0
    assert first["score_low"] <= first["score"] <= first["score_high"]  # episodes 2.0 and 0.0


def test_validation_without_observation_normalisation_gives_the_raw_observation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    run = _Validations(tmp_path, monkeypatch, [_validation(1.5)], normalize_obs=False)
    run.validate_at([1000])
    np.testing.assert_array_equal(run.actions[0], [1.0, -2.0])


def test_a_resumed_run_keeps_the_best_score_saved_with_best(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """best/state.json says 1.6: a later 1.5 is not saved over it, a 1.7 is."""
    (tmp_path / BEST).mkdir()
    (tmp_path / BEST / STATE_FILE).write_text(json.dumps({"timesteps": 2000, "score": 1.6}))
    run = _Validations(tmp_path, monkeypatch, [_validation(1.5), _validation(1.7)])
    assert run.callbacks.best_score == 1.6
    run.validate_at([3000, 4000])
    assert [(state["timesteps"], state["score"]) for _, state in run.saved] == [
        (4000, pytest.approx(1.7))
    ]


def test_a_best_saved_without_its_score_takes_the_best_validation_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / BEST).mkdir()
    (tmp_path / BEST / STATE_FILE).write_text(json.dumps({"timesteps": 2000}))
    (tmp_path / "validation.csv").write_text(
        "timesteps,wall_s,score,fall_rate,steps_on_plan,mutual_force_l_rms\n"
        "1000,1,1.2,0,4,30\n2000,2,1.4,0,4,30\n"
    )
    assert _Validations(tmp_path, monkeypatch, []).callbacks.best_score == 1.4


# ------------------------------------------------------------------ which run ships


def _scored_copy(template: Path, directory: Path, score: float, step: int) -> Path:
    shutil.copytree(template, directory)
    (directory / BEST / STATE_FILE).write_text(
        json.dumps({"timesteps": step, "seed": 0, "score": score})
    )
    return directory


def test_ship_chooses_by_validation_score_not_by_order_or_step(
    normalised_run: Path, tmp_path: Path
) -> None:
    from training.rl.ship import ship

    finished_run = normalised_run.parent
    best = _scored_copy(finished_run, tmp_path / "a", score=1.9, step=200)
    later = _scored_copy(finished_run, tmp_path / "b", score=1.4, step=900)
    tie = _scored_copy(finished_run, tmp_path / "c", score=1.9, step=500)
    # the steps tell the runs apart: the tie goes to the first given
    card = json.loads((ship([best, later, tie], tmp_path / "out1") / "run_card.json").read_text())
    assert card["trained_in"]["validation_step"] == 200
    card = json.loads((ship([later, tie, best], tmp_path / "out2") / "run_card.json").read_text())
    assert card["trained_in"]["validation_step"] == 500


def test_a_run_directory_means_its_best_then_its_final(tmp_path: Path) -> None:
    for name in ("best", "final"):
        (tmp_path / name).mkdir()
    (tmp_path / "final" / MODEL_FILE).write_bytes(b"")
    assert model_directory(tmp_path) == (tmp_path / "final").resolve()
    (tmp_path / "best" / MODEL_FILE).write_bytes(b"")
    assert model_directory(tmp_path) == (tmp_path / "best").resolve()
    assert model_directory(tmp_path / "final") == (tmp_path / "final").resolve()
    with pytest.raises(FileNotFoundError, match=r"no model\.zip"):
        model_directory(tmp_path / "nothing")


# ------------------------------------------------------------------ saved normalisation


@pytest.fixture(scope="module")
def normalised_run(short_configs: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A saved model whose VecNormalize statistics are known: mean 0.5 + i/100, var 4."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.rl.run_card import write_run_card

    cfg = TrainConfig.from_mapping(
        {"mode": "hybrid", "env": {"config_dir": str(short_configs)}, "n_envs": 1,
         "ppo": {"n_steps": 64, "batch_size": 32}, "normalize": {"clip_obs": 3.0}}
    )  # fmt: skip
    fields = cfg.env_fields() | {"disturbances": None}
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**fields)]), clip_obs=3.0)
    size = venv.observation_space.shape[0]
    venv.obs_rms.mean = 0.5 + np.arange(size) / 100.0
    venv.obs_rms.var = np.full(size, 4.0)
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    import torch

    with torch.no_grad():  # a hybrid starts at zero action (the paper): give it a slope
        model.policy.action_net.weight.normal_(0.0, 1.0, generator=torch.Generator().manual_seed(0))
    out = tmp_path_factory.mktemp("normalised")
    save_atomically(model, venv, out / BEST, {"timesteps": 64, "seed": 0, "score": 1.0})
    write_run_card(out, cfg, 0, status="finished")
    return out / BEST


def test_a_saved_policy_normalises_with_its_training_statistics_frozen(
    normalised_run: Path,
) -> None:
    """(obs − mean) / sqrt(var + 1e-8), clipped at ±3 (the run's clip_obs); using the policy
    does not move the statistics (a frozen VecNormalize)."""
    from training.rl.policy import SavedPolicy

    policy = SavedPolicy(normalised_run)
    assert policy.timesteps == 64  # its state.json's
    size = policy.model.observation_space.shape[0]
    mean = 0.5 + np.arange(size) / 100.0
    observation = np.linspace(-9.0, 9.0, size).astype(np.float32)
    expected = np.clip((observation - mean) / math.sqrt(4.0 + 1e-8), -3.0, 3.0)
    for _ in range(3):
        np.testing.assert_allclose(policy.normalise(observation), expected, rtol=1e-6)
    normalisation = policy.normalisation
    assert normalisation is not None
    np.testing.assert_allclose(normalisation.mean, mean)
    np.testing.assert_allclose(normalisation.var, 4.0)
    assert (normalisation.epsilon, normalisation.clip) == (1e-8, 3.0)
    # the action is the actor's on the normalised observation, not on the raw one
    raw, _ = policy.model.predict(observation, deterministic=True)
    normalised, _ = policy.model.predict(expected.astype(np.float32), deterministic=True)
    np.testing.assert_array_equal(policy(observation), normalised.astype(np.float32))
    assert not np.array_equal(raw, normalised)


def test_a_checkpoint_is_complete_only_with_its_three_files(
    normalised_run: Path, tmp_path: Path
) -> None:
    checkpoint = tmp_path / CHECKPOINT
    shutil.copytree(normalised_run, checkpoint)
    assert complete_checkpoint(checkpoint)
    for name in (MODEL_FILE, NORMALISATION_FILE, STATE_FILE):
        partial = tmp_path / f"without-{name}"
        shutil.copytree(checkpoint, partial)
        (partial / name).unlink()
        assert not complete_checkpoint(partial), name


def test_a_save_replaces_the_old_one_and_leaves_no_partial(
    normalised_run: Path, tmp_path: Path
) -> None:
    class _Saver:
        def __init__(self, text: str) -> None:
            self.text = text

        def save(self, path: Any) -> None:
            Path(path).write_text(self.text)

    target = tmp_path / BEST
    save_atomically(_Saver("old"), _Saver("old stats"), target, {"timesteps": 1})
    save_atomically(_Saver("new"), _Saver("new stats"), target, {"timesteps": 2})
    assert (target / MODEL_FILE).read_text() == "new"
    assert (target / NORMALISATION_FILE).read_text() == "new stats"
    assert json.loads((target / STATE_FILE).read_text()) == {"timesteps": 2}
    assert sorted(p.name for p in tmp_path.iterdir()) == [BEST]


@pytest.mark.parametrize(
    ("text", "kept"),
    [("timesteps,score\n", "timesteps,score\n"),  # the header alone: nothing to drop
     ("timesteps,score\n4096,1.5\n", "timesteps,score\n"),  # one row, after the checkpoint
     ("timesteps,score\n1024,1.0\n", "timesteps,score\n1024,1.0\n")],  # one row, kept
)  # fmt: skip
def test_a_resume_keeps_the_rows_up_to_its_checkpoint(tmp_path: Path, text: str, kept: str) -> None:
    from training.rl.callbacks import _truncate_after

    path = tmp_path / "metrics.csv"
    path.write_text(text)
    _truncate_after(path, 2048)
    assert path.read_text().replace("\r\n", "\n") == kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.csv"]
    _truncate_after(tmp_path / "absent.csv", 2048)  # a run that never wrote one
    assert not (tmp_path / "absent.csv").exists()


def test_a_saved_policy_without_statistics_acts_on_the_raw_observation(
    normalised_run: Path, tmp_path: Path
) -> None:
    """A run saved without VecNormalize (normalize.obs off) has no vecnormalize.pkl: its
    observations reach the actor as they are."""
    from training.rl.policy import SavedPolicy

    run = tmp_path / "run"
    shutil.copytree(normalised_run.parent, run)
    (run / BEST / NORMALISATION_FILE).unlink()
    policy = SavedPolicy(run / BEST)
    observation = np.linspace(-2.0, 2.0, policy.model.observation_space.shape[0])
    observation = observation.astype(np.float32)
    assert policy.normalisation is None
    np.testing.assert_array_equal(policy.normalise(observation), observation)
    raw, _ = policy.model.predict(observation, deterministic=True)
    np.testing.assert_array_equal(policy(observation), raw)


def test_ship_names_what_it_cannot_choose_from(normalised_run: Path, tmp_path: Path) -> None:
    from training.rl.ship import ship

    with pytest.raises(ValueError, match=r"^ship: give at least one run directory$"):
        ship([], tmp_path / "out")
    for name in (MODEL_FILE, NORMALISATION_FILE):
        unfinished = tmp_path / f"without-{name}"
        shutil.copytree(normalised_run.parent, unfinished)
        (unfinished / BEST / name).unlink()
        with pytest.raises(FileNotFoundError, match=f"without-{name}: not a finished run"):
            ship([unfinished], tmp_path / "out")
    unscored = tmp_path / "unscored"
    shutil.copytree(normalised_run.parent, unscored)
    (unscored / BEST / STATE_FILE).unlink()
    with pytest.raises(ValueError, match=r"state\.json: no validation score, so no best model"):
        ship([unscored], tmp_path / "out")


def test_ship_records_the_checkpoint_and_replaces_a_half_written_copy(
    normalised_run: Path, tmp_path: Path
) -> None:
    """An earlier ship killed half-way left ``<to>.partial`` and an old ``<to>``: both go, the
    new model directory is whole, and its card says which checkpoint it holds."""
    from training.rl.ship import ship

    to = tmp_path / "models" / "hybrid"
    (tmp_path / "models" / "hybrid.partial").mkdir(parents=True)
    (tmp_path / "models" / "hybrid.partial" / "stale").write_text("from a killed ship")
    to.mkdir()
    (to / "old").write_text("the model shipped before")
    ship([normalised_run.parent], to)
    assert sorted(p.name for p in (tmp_path / "models").iterdir()) == ["hybrid"]
    assert {"model.zip", "vecnormalize.pkl", "state.json", "run_card.json"} <= {
        p.name for p in to.iterdir()
    }
    assert not (to / "old").exists()
    card = json.loads((to / "run_card.json").read_text())
    assert card["trained_in"]["checkpoint"] == BEST


def test_a_shipped_model_carries_its_robot_and_disturbance_files_and_names_them_relatively(
    normalised_run: Path, short_configs: Path, tmp_path: Path
) -> None:
    """The card's env reads the copy beside it (``configs``), what the run read is recorded
    relative to the model directory, and the copy is the run's files byte for byte: the
    robot's top-level files and the training disturbance file at its relative path."""
    from training.rl.policy import SavedPolicy
    from training.rl.ship import ship

    to = ship([normalised_run.parent], tmp_path / "models" / "hybrid")
    card = json.loads((to / "run_card.json").read_text())
    assert card["config"]["env"]["config_dir"] == "configs"
    assert card["env_resolved"]["config_dir"] == "configs"
    assert (to / card["provenance"]["config_dir"]).resolve() == short_configs.resolve()
    for file in short_configs.glob("*.yaml"):
        assert (to / "configs" / file.name).read_bytes() == file.read_bytes(), file.name
    disturbances = card["env_resolved"]["disturbances"]
    assert disturbances and not Path(disturbances).is_absolute()
    copied = to / "configs" / disturbances
    assert copied.read_bytes() == (short_configs / disturbances).read_bytes()
    fields = SavedPolicy(to).env_fields
    assert Path(fields["config_dir"]).resolve() == (to / "configs").resolve()


def test_a_directory_without_a_model_or_a_card_is_named(
    normalised_run: Path, tmp_path: Path
) -> None:
    from training.rl.policy import SavedPolicy

    with pytest.raises(FileNotFoundError, match=f"^no model\\.zip in {re.escape(str(tmp_path))}$"):
        SavedPolicy(tmp_path)
    lone = tmp_path / "lone"
    lone.mkdir()
    shutil.copy2(normalised_run / MODEL_FILE, lone / MODEL_FILE)
    with pytest.raises(
        FileNotFoundError, match=r"policy's mode and observation groups are unknown$"
    ):
        SavedPolicy(lone)


def test_worker_seeds_start_at_seed_times_envs_and_a_resume_draws_its_own_block() -> None:
    """training/rl/ppo.py worker_seed: ``seed · n_envs`` from the start (its docstring), so
    seeds 0, 1, 2 with 4 workers start at 0, 4, 8; a resume's block is a function of (seed,
    steps done): the same twice, another at other steps, an int the env accepts as a seed."""
    from training.rl.ppo import worker_seed

    assert [worker_seed(seed, 4) for seed in range(3)] == [0, 4, 8]
    assert worker_seed(2, 4, 0) == 8
    resumed = worker_seed(2, 4, 50_000)
    assert isinstance(resumed, int) and resumed >= 0 and resumed % 4 == 0
    assert resumed == worker_seed(2, 4, 50_000) != worker_seed(2, 4, 60_000)
    assert worker_seed(2, 4, 1) != 8


def test_a_save_clears_what_a_killed_save_left(tmp_path: Path) -> None:
    """A save killed half-way leaves ``best.partial`` (being written) or ``best.previous``
    (the old one moved aside): the next save clears both."""

    class _Saver:
        def save(self, path: Any) -> None:
            Path(path).write_text("saved")

    for stale in ("best.partial", "best.previous"):
        (tmp_path / stale).mkdir()
        (tmp_path / stale / "left").write_text("by a killed save")
    save_atomically(_Saver(), _Saver(), tmp_path / BEST, {"timesteps": 3})
    assert sorted(p.name for p in tmp_path.iterdir()) == [BEST]
    assert json.loads((tmp_path / BEST / STATE_FILE).read_text()) == {"timesteps": 3}


def test_the_validation_score_has_its_own_interval() -> None:
    """Issue 22, item 6: each validation row carries the score's 95 % bootstrap interval over
    its episodes: a point when every episode scores alike, about the mean otherwise, and
    none from one episode."""
    import math

    from training.rl.callbacks import validation_interval, validation_score

    def record(fell: bool, steps: int) -> dict:
        return {"fell": fell, "steps_on_plan": steps, "steps_planned": 10}

    same = [record(False, 10)] * 6
    assert validation_interval(same) == (2.0, 2.0)
    mixed = [record(False, 10)] * 3 + [record(True, 4)] * 3  # scores 2.0 and 0.4
    low, high = validation_interval(mixed)
    assert validation_score(mixed) == pytest.approx(1.2)
    assert 0.4 <= low < 1.2 < high <= 2.0
    assert high - low > 0.5  # six episodes of two outcomes: a wide interval, as it should be
    assert all(math.isnan(v) for v in validation_interval([record(False, 10)]))


def test_the_report_checks_selection_within_each_arm_on_the_validations_level(
    tmp_path: Path,
) -> None:
    """The report's rank check (issue 22, item 6), like for like: within an arm (what
    selection chooses is which run ships), each run's validation score against its task
    score on the evaluation's scenarios at the validation's level. Three runs stand 1, 2
    and 4 of 4 severe episodes (task scores 0.625, 0.75, 1.0): validated in that order τ
    is +1 and the run shipped ranks 1st; reversed, -1 and 3rd. A flat scenario ordering the
    runs the other way is left out of the check; with it, the order is gone."""
    import json

    from training.experiments.compare_report import selection_agreement

    def experiment(validation: list[float], stood: list[int]) -> tuple[dict, dict]:
        runs, records = {"hybrid": []}, {"hybrid": []}
        root = tmp_path / f"{len(list(tmp_path.iterdir()))}"
        for seed, (score, standing) in enumerate(zip(validation, stood, strict=True)):
            run = root / f"hybrid-{seed}"
            (run / "best").mkdir(parents=True)
            (run / "best" / "state.json").write_text(json.dumps({"score": score, "timesteps": 10}))
            runs["hybrid"].append(run)
            model = f"../runs/hybrid-{seed}/best"
            for episode in range(4):  # ``standing`` of 4 severe episodes stood, all on plan
                records["hybrid"].append(
                    {"model": model, "scenario": "push_severe", "fell": episode >= standing,
                     "steps_on_plan": 10, "steps_planned": 10}
                )  # fmt: skip
            for episode in range(4):  # on flat, the reverse: the fewer severe stands, the more
                records["hybrid"].append(
                    {"model": model, "scenario": "flat", "fell": episode >= 5 - standing,
                     "steps_on_plan": 10, "steps_planned": 10}
                )  # fmt: skip
        return runs, records

    severe = ["push_severe"]
    _, agree = selection_agreement(*experiment([1.0, 1.5, 1.9], [1, 2, 4]), scenarios=severe)
    assert agree["arms"]["hybrid"] == {
        "runs": 3,
        "kendall_tau": pytest.approx(1.0),
        "ships": "hybrid-2",
        "evaluation_rank": 1,
    }
    assert [r["evaluation"] for r in agree["runs"]] == pytest.approx([0.625, 0.75, 1.0])
    lines, reverse = selection_agreement(*experiment([1.9, 1.5, 1.0], [1, 2, 4]), scenarios=severe)
    assert reverse["arms"]["hybrid"]["kendall_tau"] == pytest.approx(-1.0)
    assert reverse["arms"]["hybrid"]["ships"] == "hybrid-0"
    assert reverse["arms"]["hybrid"]["evaluation_rank"] == 3
    assert "| hybrid | 3 | -1.00 | hybrid-0 | 3 of 3 |" in "\n".join(lines)
    _, everywhere = selection_agreement(*experiment([1.0, 1.5, 1.9], [1, 2, 4]))
    assert everywhere["arms"]["hybrid"]["kendall_tau"] is None  # every run scores 0.8125
    lines, few = selection_agreement(*experiment([1.0], [1]), scenarios=severe)
    assert lines == [] and few["arms"] == {}
