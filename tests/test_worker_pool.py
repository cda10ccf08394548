"""Workers that die (``training/common/worker_pool.py``, issue 24): a killed worker loses no
finished job, the jobs it interrupted run again, and a job that kills its worker each time
is reported lost while the rest finish; ``biped evaluate``'s episodes survive it."""

from __future__ import annotations

import os
import signal
from pathlib import Path

from training.common.worker_pool import survive_worker_deaths


def _square_or_die(job: tuple[int, str]) -> int:
    """``job = (n, marker)``: dies (SIGKILL) the first time n == 3 is run (the marker file
    says it has been), always for n == 5; else n²."""
    n, marker = job
    if n == 5 or (n == 3 and not Path(marker).exists()):
        if n == 3:
            Path(marker).touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return n * n


def test_a_killed_worker_loses_nothing_finished_and_the_culprit_is_named(tmp_path: Path) -> None:
    marker = str(tmp_path / "died-once")
    jobs = [(n, marker) for n in range(8)]
    outcomes = list(survive_worker_deaths(_square_or_die, jobs, workers=2))
    finished = {o.job[0]: o.result for o in outcomes if o.result is not None}
    lost = [o for o in outcomes if o.result is None]
    assert finished == {n: n * n for n in range(8) if n != 5}  # 3 died once, then finished
    assert [o.job[0] for o in lost] == [5] and "died twice" in lost[0].lost
    assert len(outcomes) == len(jobs)


def _fake_episode(job):
    """An episode's record at once; the worker of seed 2 dies."""
    mode, stored, *_, scenario, _, seed = job
    if seed == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    return {"mode": mode, "contender": stored, "scenario": scenario, "seed": seed, "fell": False}


def test_an_evaluation_survives_a_killed_worker(tmp_path: Path, monkeypatch, capsys) -> None:
    """run_episodes with a worker killed under one episode: every other episode is
    recorded, the one that kills its worker each time is reported, not recorded."""
    from envs.scenarios import Scenario
    from training.experiments import evaluate

    monkeypatch.setattr(evaluate, "_run_one", _fake_episode)
    flat = Scenario(name="flat", episodes=4)
    jobs = [("paper", flat, seed) for seed in flat.seeds]
    results = tmp_path / "episodes.jsonl"
    records = evaluate.run_episodes(jobs, results, config_dir=tmp_path, workers=2)
    assert sorted(r["seed"] for r in records) == [0, 1, 3]
    assert "paper on flat, seed 2: its worker died twice" in capsys.readouterr().out
