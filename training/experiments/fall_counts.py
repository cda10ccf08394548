"""Fall counts of a few episodes, with what they can and cannot tell (``biped demo``).

A demo runs 2 episodes per scenario and contender; a fall rate of 1/2 against 2/2 reads as
"50 % against 100 %" but is no evidence of a difference. This module puts beside each
count its Wilson score interval (:func:`training.common.intervals.binomial_ci`), the paired counts
against a reference contender (every contender walks the same (scenario, seed) episodes,
so "both fell", "only the reference fell", "only this one fell"), and one sentence on what
``n`` episodes a scenario allow (:func:`what_n_allows`).

"Told apart" here is the simple, conservative reading: two counts are told apart when
their 95 % intervals do not overlap.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from training.common.intervals import Estimate, binomial_ci


def _percent(value: float) -> str:
    return f"{100.0 * value:.0f} %"


def interval_text(estimate: Estimate) -> str:
    """``[low, high]`` of a rate in whole per cent."""
    return f"[{_percent(estimate.low)}, {_percent(estimate.high)}]"


def _disjoint(a: Estimate, b: Estimate) -> bool:
    return a.high < b.low or b.high < a.low


def smallest_told_apart(trials: int, confidence: float = 0.95) -> int | None:
    """The fewest falls ``k`` whose interval at ``k/trials`` is disjoint from that of
    ``0/trials`` (the most favourable pair of counts); ``None`` when no count of ``trials``
    episodes is told apart from any other."""
    zero = binomial_ci(0, trials, confidence)
    for k in range(1, trials + 1):
        if _disjoint(zero, binomial_ci(k, trials, confidence)):
            return k
    return None


def episodes_to_tell_half_from_all(confidence: float = 0.95, limit: int = 1000) -> int:
    """The fewest (even) episodes ``n`` for which ``n/2`` falls and ``n/n`` falls have
    disjoint intervals: what telling 50 % from 100 % falls needs."""
    for n in range(2, limit + 1, 2):
        if _disjoint(binomial_ci(n // 2, n, confidence), binomial_ci(n, n, confidence)):
            return n
    raise ValueError(f"no n <= {limit} tells 50 % from 100 % at confidence {confidence}")


def what_n_allows(trials: int, confidence: float = 0.95) -> str:
    """One line on what ``trials`` episodes per scenario can show about a fall rate."""
    level = f"{100.0 * confidence:g} %"
    half = binomial_ci(trials // 2, trials, confidence) if trials >= 2 else None
    needed = episodes_to_tell_half_from_all(confidence)
    head = f"{trials} episode{'s' if trials != 1 else ''} per scenario"
    if half is not None:
        head += f": {trials // 2}/{trials} falls has the {level} interval {interval_text(half)}"
    apart = smallest_told_apart(trials, confidence)
    if apart is None:
        body = (
            "no two fall counts of so few episodes have disjoint intervals, so an interval "
            "this wide cannot tell 50 % from 100 % (nor 0 % from 100 %)"
        )
    else:
        body = (
            f"even 0/{trials} is told from a count only at {apart}/{trials} or more "
            "(disjoint intervals); a smaller difference is not evidence"
        )
    if trials < needed:
        body += f"; telling 50 % from 100 % falls needs {needed} episodes per scenario"
    return f"{head}; {body}."


def fall_rows(
    records: Sequence[dict[str, Any]], reference: str = "paper", confidence: float = 0.95
) -> list[dict[str, str]]:
    """Per scenario and contender (``mode``): falls ``k/n`` with the Wilson interval, and,
    against ``reference`` on the same seeds, the paired counts (both fell / only the
    reference / only this one). Rows in the records' order of scenarios and contenders."""
    falls: dict[tuple[str, str], dict[int, bool]] = {}
    scenarios: list[str] = []
    modes: list[str] = []
    for record in records:
        scenario, mode = str(record["scenario"]), str(record["mode"])
        if scenario not in scenarios:
            scenarios.append(scenario)
        if mode not in modes:
            modes.append(mode)
        falls.setdefault((scenario, mode), {})[int(record["seed"])] = bool(record["fell"])
    ordered = ([reference] if reference in modes else []) + [m for m in modes if m != reference]
    rows = []
    for scenario in scenarios:
        base = falls.get((scenario, reference), {})
        for mode in ordered:
            episodes = falls.get((scenario, mode))
            if episodes is None:
                continue
            k, n = sum(episodes.values()), len(episodes)
            row = {
                "scenario": scenario,
                "contender": mode,
                "falls": f"{k}/{n}",
                f"Wilson {100.0 * confidence:g} %": interval_text(binomial_ci(k, n, confidence)),
            }
            shared = sorted(set(episodes) & set(base))
            if mode == reference or not shared:
                row["paired vs " + reference] = "-"
            else:
                both = sum(episodes[s] and base[s] for s in shared)
                only_ref = sum(base[s] and not episodes[s] for s in shared)
                only_this = sum(episodes[s] and not base[s] for s in shared)
                row["paired vs " + reference] = (
                    f"both {both}, only {reference} {only_ref}, only this {only_this}"
                    f" (of {len(shared)})"
                )
            rows.append(row)
    return rows


def episodes_per_scenario(records: Sequence[dict[str, Any]]) -> int:
    """The fewest episodes any (scenario, contender) has: what the line on ``n`` is about."""
    counts: dict[tuple[str, str], int] = {}
    for record in records:
        key = (str(record["scenario"]), str(record["mode"]))
        counts[key] = counts.get(key, 0) + 1
    if not counts:
        raise ValueError("no episode records")
    return min(counts.values())
