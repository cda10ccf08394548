"""A resume continues what was started or refuses: ``biped evaluate --resume`` into an
``--out`` saved with other settings names the setting and both values; ``biped compare
--resume`` into a folder that is not an experiment of the same config says how to start
one. Nothing is run or rewritten by a refusal."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import pytest
import yaml

from training import cli
from training.experiments.aggregate import FIGURES


def _fake_episodes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """``run_episodes`` replaced by one that writes one graded record per job without
    walking (the refusals come before any episode; the physics is not what is tested)."""
    import training.experiments.evaluate as evaluate

    calls: list[int] = []

    def run_episodes(jobs: Any, results: Path, **_: Any) -> list[dict[str, Any]]:
        done = evaluate.read_records(results)
        with results.open("a") as sink:
            for mode, scenario, seed in jobs[len(done) :]:
                record = {"contender": mode, "mode": mode, "scenario": scenario.name}
                record |= {"seed": seed, "fell": False, **dict.fromkeys(FIGURES, 1.0)}
                sink.write(json.dumps(record) + "\n")
        calls.append(len(jobs) - len(done))
        return evaluate.read_records(results)

    monkeypatch.setattr(evaluate, "run_episodes", run_episodes)
    return calls


def _evaluate(out: Path, config_dir: Path, *extra: str) -> list[str]:
    return [
        "evaluate", "--mode", "paper", "--only", "flat", "--episodes", "1", "--seconds", "0.5",
        "--jobs", "1", "--config-dir", str(config_dir), "--out", str(out), "--json", *extra,
    ]  # fmt: skip


def test_evaluate_resume_refuses_other_settings_naming_them(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    calls = _fake_episodes(monkeypatch)
    configs = tmp_path / "configs"
    shutil.copytree(short_configs, configs)
    out = tmp_path / "evaluation"
    assert cli.main(_evaluate(out, configs)) == 0
    saved = {name: (out / name).read_bytes() for name in ("episodes.jsonl", "config.json")}
    capsys.readouterr()

    # the sensors' errors off: every episode would differ from the saved ones
    assert cli.main(_evaluate(out, configs, "--resume", "--ideal-sensors")) == 2
    error = capsys.readouterr().err
    assert "ideal_sensors (--ideal-sensors): saved False, now True" in error

    # another config dir, even one with the same files
    other = tmp_path / "other_configs"
    shutil.copytree(configs, other)
    assert cli.main(_evaluate(out, other, "--resume")) == 2
    error = capsys.readouterr().err
    assert f"config_dir (--config-dir): saved {str(configs)!r}, now {str(other)!r}" in error

    # the same dir with an edited file: the field and both values
    estimation = yaml.safe_load((configs / "estimation.yaml").read_text())
    gain = estimation["attitude"]["vertical_gain"]
    estimation["attitude"]["vertical_gain"] = 2 * gain
    (configs / "estimation.yaml").write_text(yaml.safe_dump(estimation))
    assert cli.main(_evaluate(out, configs, "--resume")) == 2
    error = capsys.readouterr().err
    assert f"attitude.vertical_gain: {gain!r} -> {2 * gain!r}" in error
    # another walk length
    estimation["attitude"]["vertical_gain"] = gain
    (configs / "estimation.yaml").write_text(yaml.safe_dump(estimation))
    assert cli.main([*_evaluate(out, configs, "--resume"), "--seconds", "0.7"]) == 2
    assert "seconds (--seconds): saved 0.5, now 0.7" in capsys.readouterr().err

    # nothing ran, nothing was rewritten; the saved settings resume with nothing to do
    assert calls == [1]
    assert {name: (out / name).read_bytes() for name in saved} == saved
    assert cli.main(_evaluate(out, configs, "--resume")) == 0
    assert calls == [1, 0]


def test_evaluate_saves_its_paths_relative_to_its_folder(
    short_configs: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``config.json``'s config dir is relative to the evaluation's folder (moved with the
    configs it names, it resumes); an absolute one from before the rule still compares."""
    _fake_episodes(monkeypatch)
    root = tmp_path / "first"
    shutil.copytree(short_configs, root / "configs")
    assert cli.main(_evaluate(root / "evaluation", root / "configs")) == 0
    saved = json.loads((root / "evaluation" / "config.json").read_text())
    assert saved["settings"]["config_dir"] == "../configs"
    assert saved["args"]["config_dir"] == "../configs"
    assert saved["provenance"]["config_dir"] == "../configs"
    moved = tmp_path / "second"
    shutil.move(root, moved)
    assert cli.main(_evaluate(moved / "evaluation", moved / "configs", "--resume")) == 0


def test_compare_resume_refuses_what_is_not_its_experiment(tmp_path: Path, capsys) -> None:
    """A folder of unrelated files, and an experiment of another config: refused before any
    training, with the way to start one."""
    config = Path(__file__).resolve().parents[1] / "configs" / "compare" / "quick.yaml"
    unrelated = tmp_path / "unrelated"
    unrelated.mkdir()
    (unrelated / "notes.txt").write_text("not an experiment")
    assert cli.main(["compare", "--config", str(config), "--out", str(unrelated), "--resume"]) == 2
    error = capsys.readouterr().err
    assert "not an experiment" in error and "compare.json" in error
    assert f"biped compare --config {config} --out" in error  # how to start one
    assert sorted(p.name for p in unrelated.iterdir()) == ["notes.txt"]

    other = tmp_path / "other"
    other.mkdir()
    mapping = yaml.safe_load(config.read_text())
    saved = {**mapping, "timesteps": mapping["timesteps"] * 2}
    (other / "compare.json").write_text(json.dumps(saved))
    assert cli.main(["compare", "--config", str(config), "--out", str(other), "--resume"]) == 2
    error = capsys.readouterr().err
    assert f"timesteps: saved {saved['timesteps']!r}, now {mapping['timesteps']!r}" in error
    assert sorted(p.name for p in other.iterdir()) == ["compare.json"]
