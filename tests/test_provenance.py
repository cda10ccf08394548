"""Provenance (config directory, commit) and the progress line of the long commands."""

from __future__ import annotations

import io
import shutil
import subprocess
from pathlib import Path

import pytest

from training.common.progress import Progress
from training.common.provenance import git_commit, provenance

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")


def _git(repo: Path, *args: str) -> str:
    command = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@example.org"]
    return subprocess.run([*command, *args], capture_output=True, text=True, check=True).stdout


def _committed_configs(repo: Path) -> str:
    """A repository with ``configs/gait.yaml`` committed; its short commit."""
    (repo / "configs").mkdir(parents=True)
    _git(repo, "init", "-q")
    (repo / "configs" / "gait.yaml").write_text("step_time: 0.6\n")
    _git(repo, "add", ".")
    _git(repo, "commit", "-q", "-m", "configs")
    return _git(repo, "rev-parse", "--short", "HEAD").strip()


@needs_git
def test_commit_of_the_config_repository_and_its_dirty_marker(tmp_path: Path) -> None:
    repo = tmp_path / "repo"
    head = _committed_configs(repo)
    assert git_commit(repo / "configs") == head
    assert provenance(repo / "configs" / "gait.yaml")["config_dir"] == str(repo / "configs")
    (repo / "configs" / "gait.yaml").write_text("step_time: 0.7\n")
    assert git_commit(repo / "configs") == f"{head}+dirty"


@needs_git
def test_a_commands_own_output_inside_the_repository_does_not_make_it_dirty(
    tmp_path: Path,
) -> None:
    """An experiment under docs/results/ writes its checkpoints into the repository: they
    are not uncommitted code; a change anywhere else still is."""
    repo = tmp_path / "repo"
    head = _committed_configs(repo)
    run = repo / "docs" / "results" / "run"
    run.mkdir(parents=True)
    (run / "checkpoint.zip").write_bytes(b"weights")
    assert git_commit(repo / "configs") == f"{head}+dirty"
    assert git_commit(repo / "configs", exclude=[run]) == head
    assert provenance(repo / "configs", exclude=[run])["commit"] == head
    assert git_commit(repo / "configs", exclude=[tmp_path / "elsewhere"]) == f"{head}+dirty"
    (repo / "configs" / "gait.yaml").write_text("step_time: 0.7\n")
    assert git_commit(repo / "configs", exclude=[run]) == f"{head}+dirty"


def test_commit_is_unknown_outside_a_repository_or_without_git(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    assert git_commit(tmp_path) == "unknown"
    assert git_commit(tmp_path / "no_such_dir") == "unknown"
    monkeypatch.setenv("PATH", str(tmp_path))  # no git executable to be found
    record = provenance(tmp_path)
    assert record["commit"] == "unknown" and record["config_dir"] == str(tmp_path.resolve())


def test_progress_in_a_log_writes_quarters_and_the_final_count() -> None:
    stream = io.StringIO()
    progress = Progress("walking", 8, "ticks", stream=stream)
    for done in range(1, 9):
        progress.update(done)
    progress.close()
    lines = stream.getvalue().splitlines()
    assert [line.split(" (")[0] for line in lines] == [
        f"walking: {n}/8 ticks" for n in (2, 4, 6, 8)
    ]
    stopped = io.StringIO()
    early = Progress("walking", 100, "ticks", stream=stopped)
    for done in range(1, 31):  # a fall at tick 30
        early.update(done)
    early.close()
    assert stopped.getvalue().splitlines()[-1].startswith("walking: 30/100 ticks")
