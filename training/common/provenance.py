"""Where a run's figures came from: the config directory, its repository's commit, the version.

Every command that prints or saves figures records :func:`provenance` with them, so a
table or a JSON file can be traced back to the configuration and the code that made it.
The commit is ``git rev-parse --short HEAD`` of the repository holding the configuration,
with ``+dirty`` when that working tree has uncommitted changes (tracked or untracked files
outside ``.gitignore``), or ``"unknown"`` when git is absent, fails or the directory is in
no repository: recording provenance never makes a run fail. A command whose outputs lie
inside the repository (an experiment under ``docs/results/``) names them in ``exclude``:
its own checkpoints are not uncommitted code.
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from importlib import metadata
from pathlib import Path

DISTRIBUTION = "biped-fts-ins"
UNKNOWN = "unknown"
GIT_TIMEOUT_S = 10.0


def package_version() -> str:
    """The installed version of the ``biped-fts-ins`` distribution, or ``"unknown"``."""
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return UNKNOWN


def _git(directory: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(directory), *args],
            capture_output=True,
            text=True,
            timeout=GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def git_commit(path: str | Path, *, exclude: Sequence[str | Path] = ()) -> str:
    """Short commit of the repository holding ``path`` (``+dirty`` if modified, changes
    under the paths of ``exclude`` aside), or unknown."""
    directory = Path(path)
    if directory.is_file():
        directory = directory.parent
    head = _git(directory, "rev-parse", "--short", "HEAD")
    if head is None or not head.strip():
        return UNKNOWN
    # the whole tree, from its top, whatever directory inside it the config is
    pathspec = [":/"]
    top = _git(directory, "rev-parse", "--show-toplevel")
    tree = Path(top.strip()).resolve() if top else None
    for path_aside in exclude:
        outside = Path(path_aside).resolve()
        if tree is not None and outside.is_relative_to(tree):  # else git refuses the spec
            pathspec.append(f":(exclude){outside}")
    status = _git(directory, "status", "--porcelain", "--", *pathspec)
    if status is None:
        return f"{head.strip()}+unknown-status"
    return head.strip() + ("+dirty" if status.strip() else "")


def provenance(config: str | Path, *, exclude: Sequence[str | Path] = ()) -> dict[str, str]:
    """``config_dir`` (resolved), ``commit`` of its repository and the package ``version``.

    ``config`` is a configuration directory or file (a file's directory is recorded);
    ``exclude`` paths whose changes do not make the commit dirty (the command's own output).
    """
    path = Path(config).resolve()
    directory = path.parent if path.is_file() else path
    return {
        "config_dir": str(directory),
        "commit": git_commit(directory, exclude=exclude),
        "version": package_version(),
    }


def provenance_line(record: dict[str, str]) -> str:
    """One line for the end of a printed report."""
    return (
        f"config: {record['config_dir']}, commit {record['commit']}, "
        f"{DISTRIBUTION} {record['version']}"
    )
