"""One docstring style, NumPy's (issue 23, item 5): a docstring's sections are NumPy's
("Parameters" underlined with dashes), never Google's ("Args:"). Read with ``ast`` from every
module, function and class of the project's packages."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("envs", "estimation", "correction", "training", "tests")
SECTIONS = ("Parameters", "Returns", "Yields", "Raises", "Warns", "Attributes", "Notes",
            "Examples", "References", "See Also", "Other Parameters")  # fmt: skip
DOCUMENTED = (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)
GOOGLE = re.compile(r"^\s*(Args|Arguments|Returns|Yields|Raises|Attributes|Note|Example)s?:\s*$")


def _style_faults(name: str, docstring: str) -> list[str]:
    faults = []
    lines = docstring.splitlines()
    for i, line in enumerate(lines):
        if GOOGLE.match(line):
            faults.append(f"{name}: Google-style section {line.strip()!r}")
        title = line.strip()
        if title in SECTIONS and i + 1 < len(lines):
            rule = lines[i + 1].strip()
            if not (set(rule) == {"-"} and len(rule) == len(title)):
                faults.append(f"{name}: section {title!r} not underlined by {len(title)} dashes")
    return faults


def _docstrings() -> list[tuple[str, str]]:
    found = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            tree = ast.parse(path.read_text())
            where = path.relative_to(ROOT).as_posix()
            nodes = [tree, *ast.walk(tree)]
            for node in nodes:
                if isinstance(
                    node, ast.Module | ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef
                ):
                    text = ast.get_docstring(node, clean=True)
                    if text:
                        found.append((f"{where}:{getattr(node, 'name', '<module>')}", text))
    return found


def test_every_docstring_is_in_numpy_style() -> None:
    found = _docstrings()
    assert len(found) > 500  # the reader sees the project's docstrings
    faults = [fault for name, text in found for fault in _style_faults(name, text)]
    assert faults == []


def test_the_check_finds_google_sections_and_bad_underlines() -> None:
    google = "Walk once.\n\nArgs:\n    seed: the episode's seed.\n"
    short_rule = "Walk once.\n\nParameters\n------\nseed : int\n"
    numpy = "Walk once.\n\nParameters\n----------\nseed : int\n    The episode's seed.\n"
    assert _style_faults("g", google) == ["g: Google-style section 'Args:'"]
    assert _style_faults("s", short_rule) == ["s: section 'Parameters' not underlined by 10 dashes"]
    assert _style_faults("n", numpy) == []
