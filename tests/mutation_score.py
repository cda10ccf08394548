"""The mutation score per module, from ``mutmut results --all true`` on stdin (``make mutation``).

A mutant counts as caught when a test failed on it (``killed``), it hung past mutmut's
timeout, or the type checker refused it; as missed when it ``survived``, no test reached
its function (``no tests``) or its result was unclear (``suspicious``, ``segfault``).
Mutants not run (``skipped``, ``not checked``, an interrupted check) are counted apart and
make the run incomplete. Exits 1 when the whole score is below ``--minimum`` percent.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import Counter, defaultdict

CAUGHT = {"killed", "timeout", "caught by type check"}
MISSED = {"survived", "no tests", "suspicious", "segfault"}
LINE = re.compile(r"^\s*(?P<key>\S+?): (?P<status>.+?)\s*$")
MODULE = re.compile(r"^(?P<module>.+?)\.x[_ǁ]")  # mutmut's keys: module.x_function / .xǁClassǁ


def scores(lines: list[str]) -> dict[str, Counter[str]]:
    """Status counts per module (``caught``, ``missed``, ``not run``)."""
    by_module: dict[str, Counter[str]] = defaultdict(Counter)
    for line in lines:
        found = LINE.match(line)
        if found is None:
            continue
        module = MODULE.match(found["key"])
        name = module["module"] if module else found["key"]
        status = found["status"]
        kind = "caught" if status in CAUGHT else "missed" if status in MISSED else "not run"
        by_module[name][kind] += 1
    return dict(by_module)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minimum", type=float, default=95.0, help="percent, whole run")
    args = parser.parse_args(argv)
    by_module = scores(sys.stdin.read().splitlines())
    if not by_module:
        print("no mutation results: run `mutmut run` first", file=sys.stderr)
        return 1
    total: Counter[str] = Counter()
    print(f"{'module':32} {'mutants':>8} {'caught':>7} {'missed':>7} {'not run':>8} {'score':>7}")
    for module in sorted(by_module):
        counts = by_module[module]
        total.update(counts)
        print(_row(module, counts))
    print(_row("all", total))
    judged = total["caught"] + total["missed"]
    score = 100.0 * total["caught"] / judged if judged else 0.0
    if total["not run"]:
        print(f"{total['not run']} mutants not run: the run is incomplete", file=sys.stderr)
    return 0 if score >= args.minimum else 1


def _row(name: str, counts: Counter[str]) -> str:
    judged = counts["caught"] + counts["missed"]
    score = f"{100.0 * counts['caught'] / judged:6.1f}%" if judged else "     -"
    mutants = judged + counts["not run"]
    return (
        f"{name:32} {mutants:8d} {counts['caught']:7d} {counts['missed']:7d} "
        f"{counts['not run']:8d} {score:>7}"
    )


if __name__ == "__main__":
    sys.exit(main())
