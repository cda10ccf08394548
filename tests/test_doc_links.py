"""The documents a clone reads point only at what a clone has.

README, CONTRIBUTING and ``docs/*.md`` once linked ``../shared/DESIGN.md`` and
``SPEC.md`` outside the repository, and docstrings cited "DESIGN". Every relative link
must resolve inside the checkout, no tracked file may name ``../shared``, and every code
name ``docs/FIGURES.md`` gives for a figure must exist.
"""

from __future__ import annotations

import ast
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = [ROOT / "README.md", ROOT / "CONTRIBUTING.md", *sorted((ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"\]\(([^)\s]+)\)")
CODE = re.compile(r"`([^`\s]+)`")
PACKAGES = ("envs", "training", "estimation", "correction")


def _tracked_text() -> dict[Path, str]:
    names = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.split(b"\0")
    texts = {}
    for name in filter(None, names):
        path = ROOT / name.decode()
        if path.suffix in (".py", ".md", ".yaml", ".toml", ".cfg", ".txt") and path.is_file():
            texts[path] = path.read_text(encoding="utf-8")
    return texts


def _relative_links(text: str) -> list[str]:
    targets = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z]+:", target) or target.startswith("#"):
            continue  # a URL or an anchor in the same page
        targets.append(target.split("#", 1)[0])
    return targets


@pytest.mark.parametrize("document", DOCUMENTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves_inside_the_checkout(document: Path) -> None:
    for target in _relative_links(document.read_text(encoding="utf-8")):
        resolved = (document.parent / target).resolve()
        assert resolved.is_relative_to(ROOT), f"{document.name} links outside: {target}"
        assert resolved.exists(), f"{document.name} links a missing file: {target}"


def test_the_link_check_finds_a_link_outside() -> None:
    text = "see [the design](../shared/DESIGN.md), [spec](docs/SPEC.md) and [x](https://a.b/c)"
    assert _relative_links(text) == ["../shared/DESIGN.md", "docs/SPEC.md"]
    assert not (ROOT / "../shared/DESIGN.md").resolve().is_relative_to(ROOT)


@pytest.mark.checkout
def test_no_tracked_file_points_at_the_shared_folder() -> None:
    texts = _tracked_text()
    assert ROOT / "README.md" in texts
    offenders = [str(p.relative_to(ROOT)) for p, text in texts.items() if "../shared" in text]
    offenders = [p for p in offenders if p != "tests/test_doc_links.py"]
    assert offenders == []


@pytest.mark.checkout
def test_no_docstring_cites_a_design_document_a_clone_lacks() -> None:
    cited = {
        str(p.relative_to(ROOT))
        for p, text in _tracked_text().items()
        if p.suffix == ".py" and re.search(r"\(DESIGN\b", text) and p != Path(__file__).resolve()
    }
    assert cited == set()


def _code_names(text: str) -> list[str]:
    names = []
    for token in CODE.findall(text):
        name = token.split("(", 1)[0]
        if re.fullmatch(r"[a-z_]+(\.[A-Za-z_][A-Za-z0-9_]*)+", name) and name.startswith(
            tuple(p + "." for p in PACKAGES)
        ):
            names.append(name)
    return names


def _defined(tree: ast.Module | ast.ClassDef, name: str) -> ast.AST | None:
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name == name:
            return node
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if any(isinstance(t, ast.Name) and t.id == name for t in targets):
                return node
    return None


def _resolves(name: str) -> bool:
    """``package.module.attribute[.attribute]`` is defined in the checkout's source (read,
    not imported: importing the training modules would load torch)."""
    parts = name.split(".")
    for split in range(len(parts) - 1, 0, -1):
        source = ROOT.joinpath(*parts[:split]).with_suffix(".py")
        if not source.is_file():
            continue
        node: ast.AST | None = ast.parse(source.read_text(encoding="utf-8"))
        for attribute in parts[split:]:
            if not isinstance(node, (ast.Module, ast.ClassDef)):
                return False
            node = _defined(node, attribute)
            if node is None:
                return False
        return True
    return False


def test_figures_name_code_that_exists() -> None:
    text = (ROOT / "docs" / "FIGURES.md").read_text(encoding="utf-8")
    files = [t for t in CODE.findall(text) if re.fullmatch(r"[\w/.-]+\.(py|yaml|md)", t)]
    assert "envs/metrics.py" in files  # the check reads the page's files
    missing = [f for f in files if not (ROOT / f).is_file() and not (ROOT / "docs" / f).is_file()]
    assert missing == []
    names = _code_names(text)
    assert "training.common.intervals.binomial_ci" in names  # the check reads the page's names
    assert [n for n in names if not _resolves(n)] == []
    assert not _resolves("training.common.intervals.no_such_function")
