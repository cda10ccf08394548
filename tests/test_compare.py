"""biped compare: its config's errors, and a tiny experiment end to end with its resume."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from envs.resources import CONFIG_DIR
from estimation.config import ConfigError
from training.experiments.compare_config import CompareConfig

BASE = {
    "name": "tiny",
    "seeds": [0, 1],
    "timesteps": 256,
    "arms": [
        {
            "name": "hybrid",
            "train": "train/hybrid.yaml",
            "overrides": {
                "n_envs": 1,
                "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 1},
                "validation": {"only": ["val_flat"], "episodes": 1, "every_steps": 256},
                "checkpoint_every_steps": 256,
            },
        }
    ],
    "analytic": ["paper", "open-loop"],
    "evaluation": {"suite": "scenarios/severe.yaml", "only": ["flat"], "episodes": 1,
                   "bootstrap_reps": 100},
    "jobs": 1,
}  # fmt: skip


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"analytic": ["hybrid"]}, "analytic"),
        ({"reference": "magic"}, "reference"),
        ({"also_against": ["kajita"]}, "also_against"),
        ({"also_against": ["paper"], "reference": "paper"}, "also_against"),
        ({"arms": [{"name": "paper", "train": "train/hybrid.yaml"}]}, "name"),
        ({"arms": [{"name": "hybrid", "train": "train/nope.yaml"}]}, "train"),
        ({"evaluation": {"suite": "scenarios/nope.yaml"}}, "evaluation.suite"),
        ({"seeds": []}, "seeds"),
        ({"timestep": 5}, "timestep"),
    ],
)
def test_bad_compare_config_names_the_field(tmp_path: Path, change: dict, field: str) -> None:
    file = tmp_path / "compare.yaml"
    file.write_text(yaml.safe_dump({**BASE, **change}))
    with pytest.raises(ConfigError, match=field.split(".")[-1]):
        CompareConfig.load(file)


@pytest.mark.slow
def test_tiny_compare_end_to_end_and_resume(tmp_path: Path, monkeypatch) -> None:
    """Two seeds of a 256-step hybrid, paper and open loop on flat ground: the report has
    every arm, the stats table, the selection check on the validation's level (flat) and
    the figures; a resume trains and walks nothing again; an episode without a record
    makes the report say it is incomplete."""
    from training.experiments.compare import compare

    file = tmp_path / "compare.yaml"
    file.write_text(yaml.safe_dump(BASE))
    cfg = CompareConfig.load(file)
    out = tmp_path / "out"
    report = compare(cfg, out)
    text = report.read_text()
    for arm in ("paper", "open-loop", "hybrid"):
        assert f"| {arm} |" in text
    assert "IQM" in text and "P(arm > paper)" in text
    assert "## By level" in text and "| nominal | hybrid | 2 |" in text
    assert (out / "learning_curves.png").stat().st_size > 0
    assert (out / "scenarios.png").stat().st_size > 0
    assert (out / "configs" / "robot.yaml").read_text() == (CONFIG_DIR / "robot.yaml").read_text()
    episodes = (out / "evaluation" / "episodes.jsonl").read_text().splitlines()
    assert len(episodes) == 2 + 2  # paper, open loop, two hybrid runs, one episode each
    summary = json.loads((out / "report.json").read_text())
    assert summary["arms"]["hybrid"]["runs"] == 2
    assert summary["selection"]["scenarios"] == ["flat"]  # val_flat's level, nominal
    assert summary["selection"]["arms"]["hybrid"]["runs"] == 2
    assert "Incomplete" not in text
    stamps = {p: p.stat().st_mtime for p in out.rglob("model.zip")}
    compare(cfg, out)
    assert {p: p.stat().st_mtime for p in out.rglob("model.zip")} == stamps
    assert len((out / "evaluation" / "episodes.jsonl").read_text().splitlines()) == 4
    from training.experiments import compare as experiment

    walked = experiment.run_episodes  # as if a worker had lost one episode
    monkeypatch.setattr(experiment, "run_episodes", lambda *a, **k: walked(*a, **k)[:-1])
    text = compare(cfg, out).read_text()
    assert "Incomplete: 1 of the evaluation's 4 episodes have no record" in text


@pytest.mark.parametrize("path", sorted((CONFIG_DIR / "compare").glob("*.yaml")), ids=str)
def test_every_shipped_experiment_loads_with_its_arms_training_configs(path: Path) -> None:
    """A shipped experiment is valid as written: its arms' training configs resolve with
    their overrides and the budget, and the suites and validation files it names exist."""
    cfg = CompareConfig.load(path)
    assert cfg.arms
    for arm in cfg.arms:
        train = cfg.train_config(arm)
        assert train.timesteps == cfg.timesteps
        assert train.mode == arm.name.split("_")[0]
        assert train.processes >= 1 and train.ppo.n_steps * train.n_envs >= train.ppo.batch_size


def test_a_run_from_before_a_new_nested_field_still_resumes(tmp_path: Path) -> None:
    """A run card written before ``ppo`` gained fields (gSDE, the schedule) is the same config
    when the new fields are at their defaults; a changed value is still refused, named."""
    from training.experiments.compare import _check_same_config
    from training.rl.train_config import TrainConfig

    cfg = TrainConfig.from_mapping({"mode": "hybrid", "ppo": {"learning_rate": 2e-4}})
    old = cfg.to_dict()
    for added in ("use_sde", "sde_sample_freq", "lr_schedule"):
        del old["ppo"][added]
    (tmp_path / "run_card.json").write_text(json.dumps({"config": old}))
    _check_same_config(tmp_path, cfg)  # accepted
    other = TrainConfig.from_mapping({"mode": "hybrid", "ppo": {"learning_rate": 3e-4}})
    with pytest.raises(ValueError, match=r"fields \['ppo'\]"):
        _check_same_config(tmp_path, other)


def test_report_only_fields_may_change_on_resume_and_training_fields_may_not(
    tmp_path: Path,
) -> None:
    """A further baseline to pair against (``also_against``) or a new description changes
    only the report: the experiment resumes; a changed budget is refused, named."""
    from training.experiments.compare import EXPERIMENT_FILE, check_experiment

    saved = CompareConfig.from_mapping(BASE)
    (tmp_path / EXPERIMENT_FILE).write_text(json.dumps(saved.to_dict()))
    check_experiment(tmp_path, CompareConfig.from_mapping(
        {**BASE, "also_against": ["open-loop"], "description": "with open loop paired"}
    ))  # fmt: skip
    with pytest.raises(ValueError, match="timesteps: saved 256, now 512"):
        check_experiment(tmp_path, CompareConfig.from_mapping({**BASE, "timesteps": 512}))


def test_the_evaluation_may_change_until_its_first_episode_is_recorded(tmp_path: Path) -> None:
    """No training run reads ``evaluation``: an experiment resumes with it changed while no
    evaluation episode is recorded, and is refused once one is (no evaluation extended or cut
    after its results can be seen)."""
    from training.experiments.compare import EXPERIMENT_FILE, check_experiment

    (tmp_path / EXPERIMENT_FILE).write_text(json.dumps(CompareConfig.from_mapping(BASE).to_dict()))
    more = {**BASE, "evaluation": {**BASE["evaluation"], "episodes_by_level": {"nominal": 3}}}
    check_experiment(tmp_path, CompareConfig.from_mapping(more))  # accepted: nothing recorded
    (tmp_path / "evaluation").mkdir()
    (tmp_path / "evaluation" / "episodes.jsonl").write_text('{"mode": "paper"}\n')
    with pytest.raises(ValueError, match=r"evaluation\.episodes_by_level.*1 evaluation episodes"):
        check_experiment(tmp_path, CompareConfig.from_mapping(more))
    reps = {**BASE, "evaluation": {**BASE["evaluation"], "bootstrap_reps": 500}}
    check_experiment(tmp_path, CompareConfig.from_mapping(reps))  # the report's alone: free
    with pytest.raises(ValueError, match="timesteps"):  # training fields: refused throughout
        check_experiment(tmp_path, CompareConfig.from_mapping({**BASE, "timesteps": 512}))


def test_episodes_by_level_walks_more_seeds_at_those_levels_only() -> None:
    """The suite's severe scenarios on seeds 0-23 (their first_seed + i), every other scenario
    on its own count; an unknown level or a zero count is a named config error."""
    from envs.scenarios import load_suite

    suite = load_suite(CONFIG_DIR / "scenarios" / "suite.yaml")
    evaluation = {"suite": "scenarios/suite.yaml", "episodes_by_level": {"severe": 24}}
    cfg = CompareConfig.from_mapping({**BASE, "evaluation": evaluation})
    jobs = cfg.evaluation.episodes_to_walk(suite, ["paper"])  # what compare and sweep walk
    for scenario in suite.scenarios:
        seeds = [seed for _, s, seed in jobs if s.name == scenario.name]
        count = 24 if scenario.level == "severe" else scenario.episodes
        assert seeds == [scenario.first_seed + i for i in range(count)]
    assert {s.level for s in suite.scenarios} >= {"severe", "hard", "nominal"}
    for bad in ({"extreme": 24}, {"severe": 0}):
        with pytest.raises(ConfigError, match="episodes_by_level"):
            CompareConfig.from_mapping({**BASE, "evaluation": {"episodes_by_level": bad}})
