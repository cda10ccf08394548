"""``biped sweep``: config errors that name the field, the trial list, and (slow, with Ray
Tune installed) a tiny local sweep stopped by SIGKILL, resumed and resumed again, and the
same on a separate Ray cluster (a head node on loopback, token authentication), its driver
killed and the sweep resumed against the cluster.

The config tests need no Ray. The sweep test is skipped when ``ray[tune]`` is absent: it is
the ``sweep`` extra, not in ``dev`` (about 500 MB with pyarrow and pandas).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from conftest import write_short_configs

from envs.resources import CONFIG_DIR
from estimation.config import ConfigError, read_yaml_mapping
from training.experiments.sweep_config import SweepConfig

ROOT = Path(__file__).resolve().parents[1]


def _base(**fields: Any) -> dict[str, Any]:
    return {
        "name": "test",
        "train": {"hybrid": "train/hybrid.yaml"},
        "seeds": [0, 1],
        "timesteps": 1000,
        "parameters": {"env.residual.max_translation": {"grid": [0.002, 0.004]}},
        "resources": {"cpu": 2},
        **fields,
    }


def _load(tmp_path: Path, data: dict[str, Any]) -> SweepConfig:
    file = tmp_path / "sweep.yaml"
    file.write_text(yaml.safe_dump(data))
    return SweepConfig.load(file)


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"seed": [0]}, "seed"),  # unknown key
        ({"parameters": {"ppo.learnin_rate": {"grid": [1e-4]}}}, "parameters.ppo.learnin_rate"),
        ({"parameters": {"ppo.learning_rate": {"grid": [-1.0]}}}, "parameters.ppo.learning_rate"),
        ({"parameters": {"env.reward.falls": {"grid": [50.0]}}}, "parameters.env.reward.falls"),
        ({"parameters": {"env.residual.max_rotation": {"uniform": [-0.01, 0.02]}}}, "max_rotation"),
        ({"parameters": {"ppo.gamma": {"grid": [0.9], "uniform": [0.9, 0.99]}}}, "ppo.gamma"),
        ({"parameters": {"ppo.learning_rate": {"loguniform": [0.0, 1e-3]}}}, "loguniform"),
        ({"parameters": {"mode": {"grid": ["learned"]}}}, "parameters.mode"),
        ({"parameters": {"validation.every_steps.x": {"grid": [1]}}}, "validation.every_steps"),
        ({"modes": ["learned"]}, "modes"),
        ({"search": {"samples": 3}}, "search.samples"),
        ({"resources": {"cpu": 1}}, "resources.cpu"),  # 2 env workers in train/hybrid.yaml
        ({"train": {"hybrid": "train/nope.yaml"}}, "train.hybrid"),
        ({"overrides": {"timesteps": 5}}, "overrides"),
        ({"overrides": {"validation": None}}, "validation"),
        ({"reference": "kajita"}, "reference"),
        ({"evaluation": {"suite": "scenarios/nope.yaml"}}, "evaluation.suite"),
    ],
)
def test_a_bad_sweep_config_names_the_field(
    tmp_path: Path, change: dict[str, Any], field: str
) -> None:
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        _load(tmp_path, _base(**change))


def test_shipped_sweep_configs_load() -> None:
    for file in (CONFIG_DIR / "sweep").glob("*.yaml"):
        cfg = SweepConfig.load(file)
        assert cfg.trials() and cfg.reference in cfg.analytic


def test_trials_are_modes_x_seeds_x_configurations(tmp_path: Path) -> None:
    """The grid's product crossed with the draws; the seeds of a configuration share its
    values; draws are in their bounds and repeat with the search seed."""
    data = _base(
        train={"hybrid": "train/hybrid.yaml", "learned": "train/learned.yaml"},
        parameters={
            "env.residual.max_translation": {"grid": [0.002, 0.004]},
            "ppo.learning_rate": {"loguniform": [1e-4, 1e-3]},
            "ppo.n_epochs": {"randint": [2, 6]},
        },
        search={"samples": 3, "seed": 7},
    )
    cfg = _load(tmp_path, data)
    trials = cfg.trials()
    assert len(trials) == 2 * 3 * 2 * 2  # grid x samples x modes x seeds
    assert len({t.key for t in trials}) == len(trials)
    by_arm: dict[str, list[Any]] = {}
    for trial in trials:
        by_arm.setdefault(trial.arm, []).append(trial)
        assert 1e-4 <= trial.values["ppo.learning_rate"] <= 1e-3
        assert trial.values["ppo.n_epochs"] in (2, 3, 4, 5)
        assert trial.train["ppo"]["learning_rate"] == trial.values["ppo.learning_rate"]
        assert trial.train["timesteps"] == 1000 and trial.train["mode"] == trial.mode
    assert len(by_arm) == 12  # 6 configurations x 2 modes
    for group in by_arm.values():
        assert sorted(t.seed for t in group) == [0, 1]
        assert all(t.values == group[0].values for t in group)
    draws = {t.values["ppo.learning_rate"] for t in trials}
    assert len(draws) == 3  # one per sample, shared by the grid's configurations
    assert [t.values for t in _load(tmp_path, data).trials()] == [t.values for t in trials]


def test_a_parameter_changes_its_value_only(tmp_path: Path) -> None:
    """``env.reward.fall`` keeps the other weights of configs/env.yaml; the residual unit
    starts from corrector.yaml's; ``ppo.learning_rate`` keeps the file's other PPO fields."""
    cfg = _load(
        tmp_path,
        _base(
            parameters={
                "env.reward.fall": {"grid": [55.0]},
                "env.residual.max_translation": {"grid": [0.0025]},
                "ppo.learning_rate": {"grid": [1e-4]},
            }
        ),
    )
    (trial, *_) = cfg.trials()
    env_yaml = read_yaml_mapping(CONFIG_DIR / "env.yaml")
    corrector = read_yaml_mapping(CONFIG_DIR / "corrector.yaml")
    train = read_yaml_mapping(CONFIG_DIR / "train" / "hybrid.yaml")
    assert trial.train["env"]["reward"] == {**env_yaml["reward"], "fall": 55.0}
    assert trial.train["env"]["residual"] == {**corrector["residual"], "max_translation": 0.0025}
    ppo = trial.train["ppo"]  # resolved: the file's fields and the defaults of the others
    assert {k: ppo[k] for k in train["ppo"]} == {**train["ppo"], "learning_rate": 1e-4}
    assert trial.train["env"]["disturbances"] == train["env"]["disturbances"]


# --------------------------------------------------------------------------- slow, Ray


@pytest.fixture
def tiny_sweep(tmp_path: Path) -> Path:
    """Two trials (two action units, one seed) of 256 PPO steps on a 4-step walk, one at a
    time on 1 CPU each; evaluation: paper and the policies on one flat episode."""
    configs = write_short_configs(tmp_path / "configs")
    train = tmp_path / "train.yaml"
    train.write_text(
        yaml.safe_dump(
            {
                "mode": "hybrid",
                "env": {"config_dir": str(configs)},
                "n_envs": 1,
                "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 2},
                "validation": {"only": ["val_flat"], "episodes": 1, "every_steps": 256},
                "checkpoint_every_steps": 128,
            }
        )
    )
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(
        yaml.safe_dump(
            {
                "name": "tiny",
                "train": {"hybrid": str(train)},
                "seeds": [0],
                "timesteps": 256,
                "parameters": {"env.residual.max_translation": {"grid": [0.002, 0.004]}},
                "resources": {"cpu": 1},
                "max_concurrent": 1,
                "analytic": ["paper"],
                "evaluation": {
                    "suite": "scenarios/severe.yaml",
                    "only": ["flat"],
                    "episodes": 1,
                    "bootstrap_reps": 100,
                },
            }
        )
    )
    return sweep


def _sweep_command(config: Path, out: Path, *extra: str) -> list[str]:
    command = [sys.executable, "-m", "training.cli", "sweep", "--config", str(config)]
    return [*command, "--out", str(out), *extra]


def _session_pids(session: int) -> list[int]:
    """The live processes of a session (the sweep's, started with start_new_session)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == session and fields[0] != "Z":  # field 6 of stat: the session
            pids.append(int(stat.parent.name))
    return pids


def _kill_session(session: int) -> None:
    """SIGKILL every process of the sweep's session, as a machine stop would: the driver's
    process group (the driver, Ray's GCS and raylet) and Ray's workers, which have process
    groups of their own; then wait until none is left."""
    os.killpg(session, signal.SIGKILL)
    deadline = time.monotonic() + 60
    while (pids := _session_pids(session)) and time.monotonic() < deadline:
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        time.sleep(0.2)
    assert not _session_pids(session), "the sweep's processes outlived SIGKILL"


def _stamp(run: Path) -> dict[str, Any]:
    return {
        "model": (run / "final" / "model.zip").stat().st_mtime_ns,
        "metrics": (run / "metrics.csv").read_text(),
        "episodes": (run / "evaluation.jsonl").read_text(),
    }


@pytest.mark.slow
def test_a_tiny_sweep_stopped_and_resumed(tiny_sweep: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray.tune")
    out = tmp_path / "out"
    env = {**os.environ, "MUJOCO_GL": "egl"}
    first, second = out / "runs" / "hybrid_c0-0", out / "runs" / "hybrid_c1-0"
    # 1. start, and SIGKILL the whole sweep once the second trial is training
    process = subprocess.Popen(
        _sweep_command(tiny_sweep, out), cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 420
    while time.monotonic() < deadline and process.poll() is None:
        if (second / "run_card.json").is_file():
            break
        time.sleep(0.2)
    assert (second / "run_card.json").is_file(), "the second trial never started"
    _kill_session(process.pid)
    process.wait()
    assert (first / "evaluation.jsonl").is_file()  # the first trial finished (max_concurrent 1)
    assert not (second / "final").exists()
    finished = _stamp(first)
    # 2. resume: the first trial is kept as it was, the second finishes, the report is written
    done = subprocess.run(
        _sweep_command(tiny_sweep, out, "--resume"), cwd=ROOT, env=env,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert _stamp(first) == finished
    assert (second / "final" / "model.zip").is_file()
    report = (out / "report.md").read_text()
    assert report.startswith("# Sweep `tiny`")
    assert "## Swept values against the validation score" in report
    assert "2 of 2 trials finished" in report
    for arm in ("hybrid_c0", "hybrid_c1", "paper"):
        assert f"| {arm} |" in report
    for figure in ("learning_curves.png", "scenarios.png", "sweep.png", "report.json"):
        assert (out / figure).is_file(), figure
    rows = json.loads((out / "sweep_results.json").read_text())
    assert {r["arm"]: r["values"]["env.residual.max_translation"] for r in rows} == {
        "hybrid_c0": 0.002,
        "hybrid_c1": 0.004,
    }
    for row in rows:
        (run,) = row["runs"]
        assert 0.0 <= run["validation_score"] <= 2.0 and 0.0 <= run["task_score"] <= 1.0
    # 3. resume a finished sweep: nothing is trained or walked again
    stamps = {run: _stamp(run) for run in (first, second)}
    again = subprocess.run(
        _sweep_command(tiny_sweep, out, "--resume"), cwd=ROOT, env=env,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert again.returncode == 0, again.stdout[-3000:] + again.stderr[-3000:]
    assert {run: _stamp(run) for run in (first, second)} == stamps


def test_sweep_without_resume_refuses_a_used_directory(
    tiny_sweep: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from training import cli

    out = tmp_path / "used"
    out.mkdir()
    (out / "something").write_text("")
    code = cli.main(["sweep", "--config", str(tiny_sweep), "--out", str(out)])
    assert code == 2
    assert "pass --resume" in capsys.readouterr().err


def test_sweep_without_ray_says_which_extra(
    tiny_sweep: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch
) -> None:
    from training import cli

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray fails as if not installed
    monkeypatch.setitem(sys.modules, "ray.tune", None)
    code = cli.main(["sweep", "--config", str(tiny_sweep), "--out", str(tmp_path / "new")])
    assert code == 2
    assert ".[sweep]" in capsys.readouterr().err


# --------------------------------------------------------------------------- slow, a Ray cluster


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def _csv_steps(path: Path) -> list[int]:
    with path.open() as handle:
        return [int(float(row["timesteps"])) for row in csv.DictReader(handle)]


@pytest.fixture
def loopback_cluster(tmp_path: Path):
    """A separate Ray head node on loopback, as a user starts one with Ray >= 2.61: a token
    generated into a temporary home (``ray get-auth-token --generate`` writes
    ``~/.ray/auth_token``, where the driver then finds it), ``--node-ip-address 127.0.0.1``,
    2 CPUs, no dashboard; ``--block`` in a session of its own, so that stopping it stops
    this cluster's processes only (``ray stop`` would stop every Ray on the machine).
    Yields (address, environment for the driver)."""
    pytest.importorskip("ray.tune", reason="Ray is not installed (the sweep extra)")
    ray_cli = str(Path(sys.executable).parent / "ray")  # the venv's, beside this Python
    home = tmp_path / "home"
    home.mkdir()
    env = {**os.environ, "HOME": str(home), "MUJOCO_GL": "egl", "RAY_USAGE_STATS_ENABLED": "0"}
    subprocess.run(
        [ray_cli, "get-auth-token", "--generate"], env=env, check=True, capture_output=True,
        timeout=120,
    )  # fmt: skip
    assert (home / ".ray" / "auth_token").is_file()
    port = _free_port()
    # a short session directory: Ray's socket paths must fit in 107 characters
    session_dir = Path(tempfile.mkdtemp(prefix="ray-"))  # the system temporary root
    log = (tmp_path / "head.log").open("w")
    head = subprocess.Popen(
        [ray_cli, "start", "--head", f"--port={port}", "--num-cpus=2",
         "--node-ip-address=127.0.0.1", "--include-dashboard=false", "--disable-usage-stats",
         f"--temp-dir={session_dir}", "--block"],
        env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    address = f"127.0.0.1:{port}"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline:
        status = subprocess.run(
            [ray_cli, "status", f"--address={address}"], env=env, capture_output=True,
            text=True, timeout=120,
        )  # fmt: skip
        if status.returncode == 0 and "CPU" in status.stdout:
            break
        assert head.poll() is None, "the head node exited: " + (tmp_path / "head.log").read_text()
        time.sleep(1.0)
    else:
        _kill_session(head.pid)
        pytest.fail(f"the head node at {address} never answered")
    try:
        yield address, env
    finally:
        _kill_session(head.pid)
        head.wait()
        log.close()
        shutil.rmtree(session_dir, ignore_errors=True)


@pytest.mark.slow
def test_a_sweep_on_a_cluster_killed_and_resumed_keeps_clean_records(
    tiny_sweep: Path, tmp_path: Path, loopback_cluster: tuple[str, dict[str, str]]
) -> None:
    """The sweep joins the loopback cluster (``--address``), its driver is killed while the
    second trial trains, ``--resume`` against the still-running cluster finishes it; every
    run's ``metrics.csv`` has one row per rollout and ``validation.csv`` one per due step,
    none repeated, none missing at the resume (issue 27)."""
    address, env = loopback_cluster
    config = yaml.safe_load(tiny_sweep.read_text())
    train_file = Path(config["train"]["hybrid"])
    train = yaml.safe_load(train_file.read_text())
    train["validation"]["every_steps"] = 128  # a row at every rollout: a gap would show
    train_file.write_text(yaml.safe_dump(train))
    out = tmp_path / "out"
    second = out / "runs" / "hybrid_c1-0"
    driver = subprocess.Popen(
        _sweep_command(tiny_sweep, out, "--address", address), cwd=ROOT, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 420
    while time.monotonic() < deadline and driver.poll() is None:
        if (second / "checkpoint" / "state.json").is_file():
            break
        time.sleep(0.1)
    assert driver.poll() is None, "the sweep ended before it could be killed"
    assert (second / "checkpoint" / "state.json").is_file(), "the second trial never saved"
    os.kill(driver.pid, signal.SIGKILL)  # the driver alone: the cluster stays up
    driver.wait()
    done = subprocess.run(
        _sweep_command(tiny_sweep, out, "--address", address, "--resume"), cwd=ROOT, env=env,
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "2 of 2 trials finished" in (out / "report.md").read_text()
    for run in (out / "runs" / "hybrid_c0-0", second):
        assert _csv_steps(run / "metrics.csv") == [128, 256], run.name
        assert _csv_steps(run / "validation.csv") == [128, 256], run.name


def test_a_sweep_walks_its_evaluation_as_a_comparison_does(tmp_path: Path, monkeypatch) -> None:
    """``evaluation.episodes_by_level`` reaches both of a sweep's evaluations (a trial's model
    and the analytic modes): the severe scenario on 3 seeds, the flat one on its count of 1;
    and a sweep saved before the field existed resumes (the saved config read at defaults)."""
    from training.experiments import evaluate, sweep

    walked: list[list[tuple[str, str, int]]] = []

    def record(jobs, *args, **kwargs):
        walked.append([(c, s.name, seed) for c, s, seed in jobs])
        return []

    monkeypatch.setattr(evaluate, "run_episodes", record)
    evaluation = {"suite": "scenarios/severe.yaml", "only": ["flat", "push_severe"],
                  "episodes": 1, "episodes_by_level": {"severe": 3}}  # fmt: skip
    cfg = SweepConfig.from_mapping(_base(evaluation=evaluation, analytic=["paper"]))
    sweep._analytic_records(cfg, tmp_path)
    run = tmp_path / "run" / "final"
    run.mkdir(parents=True)
    (run / "model.zip").write_bytes(b"")
    sweep.evaluate_run(tmp_path / "run", cfg.evaluation.to_dict(), workers=1)
    for jobs in walked:
        assert [(name, seed) for _, name, seed in jobs] == [
            ("flat", 0),
            ("push_severe", 0),
            ("push_severe", 1),
            ("push_severe", 2),
        ]
    assert len(walked) == 2
    plain = SweepConfig.from_mapping(_base()).to_dict()
    saved = json.loads(json.dumps(plain))
    del saved["evaluation"]["episodes_by_level"]  # as a sweep of the version before wrote it
    (tmp_path / "sweep_config.json").write_text(json.dumps(saved))
    assert saved != plain and sweep._saved_config(tmp_path / "sweep_config.json") == plain
