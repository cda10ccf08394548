"""A file written whole or not at all: beside its place first, then renamed into it.

A state file a resume reads (an experiment's ``compare.json``, a run card) must never be
left half-written by a kill: a torn one would make every later ``--resume`` refuse.
"""

from __future__ import annotations

import os
from pathlib import Path


def write_text_atomically(path: Path, text: str) -> None:
    """``text`` into ``path`` by a temporary file beside it and a rename."""
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    os.replace(partial, path)
