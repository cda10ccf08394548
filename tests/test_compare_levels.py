"""The by-level answer of the comparison (training/experiments/compare_levels.py): paired
differences against the reference, worked by hand on synthetic episode records."""

from __future__ import annotations

import numpy as np
import pytest

from training.experiments.compare_levels import level_rows, paired_differences


def _record(arm: str, model: str, scenario: str, seed: int, fell: bool, mutual: float) -> dict:
    return {"arm": arm, "mode": arm, "model": model, "scenario": scenario, "seed": seed,
            "fell": fell, "mutual_force_l_rms": mutual}  # fmt: skip


def test_paired_differences_by_hand() -> None:
    """Falls: (1 - 0) + (0 - 1) + (0 - 0) + (1 - 1) over 4 pairs = 0; mutual force only
    where both stood (seed 2): 30 - 40 = -10; the reference's unmatched episode is ignored."""
    reference = [(False, 40), (True, 99), (False, 40), (True, 50), (False, 1)]
    walked = [(True, 5), (False, 20), (False, 30), (True, 0)]
    paper = [_record("paper", "paper", "s", i, f, m) for i, (f, m) in enumerate(reference)]
    run = [_record("hybrid", "h0", "s", i, f, m) for i, (f, m) in enumerate(walked)]
    falls, mutual = paired_differences(run, paper)
    assert falls == pytest.approx(0.0)
    assert mutual == pytest.approx(-10.0)


def test_paired_differences_need_common_episodes() -> None:
    with pytest.raises(ValueError, match="no episode"):
        paired_differences([_record("h", "h0", "a", 0, False, 1.0)],
                           [_record("paper", "paper", "b", 0, False, 1.0)])  # fmt: skip


def test_level_rows_mean_over_runs_and_level_split() -> None:
    """Two runs on the severe level: Δ falls -50 and 0 pp, mean -25, each listed; the hard
    level's rows are separate; an unknown scenario's level is an error naming it."""
    levels = {"a_hard": "hard", "a_severe": "severe"}
    records = []
    for seed in (0, 1):
        records.append(_record("paper", "paper", "a_severe", seed, True, 50.0))
        records.append(_record("paper", "paper", "a_hard", seed, False, 30.0))
    for seed, fell in ((0, False), (1, True)):  # run h0: one fall fewer than paper
        records.append(_record("hybrid", "h0", "a_severe", seed, fell, 40.0))
    for seed in (0, 1):  # run h1: as many falls as paper
        records.append(_record("hybrid", "h1", "a_severe", seed, True, 0.0))
        records.append(_record("hybrid", "h1", "a_hard", seed, False, 20.0))
    rows = level_rows(records, levels, ["paper", "hybrid"], "paper", reps=200,
                      rng=np.random.default_rng(0))  # fmt: skip
    by = {(row[0], row[1]): row for row in rows}
    assert [row[0] for row in rows] == ["hard", "hard", "severe", "severe"]
    severe = by[("severe", "hybrid")]
    assert severe[2] == "2" and severe[3].startswith("3/4")
    assert severe[4].startswith("-25.0 [")  # mean of -50 and 0 pp; interval within [-50, 0]
    low, high = (float(x) for x in severe[4].split("[")[1].rstrip("]").split(","))
    assert -50.0 <= low <= -25.0 <= high <= 0.0
    assert severe[5] == "-50 +0"  # each run's Δ, sorted
    assert severe[7] == "-"  # paper fell in every severe episode: no pair stood in both
    assert by[("hard", "hybrid")][7] == "-10.0"  # one run on the hard level: no interval
    assert by[("hard", "hybrid")][5] == "-"  # one run: its Δ is the mean already
    assert by[("severe", "paper")][4] == "-"
    with pytest.raises(ValueError, match="b_flat"):
        level_rows([_record("paper", "paper", "b_flat", 0, False, 1.0)], levels, ["paper"],
                   "paper", reps=10, rng=np.random.default_rng(0))  # fmt: skip


def test_the_report_pairs_every_arm_with_each_further_baseline() -> None:
    """``also_against``: a by-level table per further baseline, each Δ against its own
    episodes: the run fell in 1 of 2 severe episodes, paper in 2 (Δ -50 pp), open loop in
    none (Δ +50 pp)."""
    from training.experiments.compare_config import CompareConfig
    from training.experiments.compare_report import _level_sections

    cfg = CompareConfig.from_mapping({
        "name": "pairs", "seeds": [0], "timesteps": 1,
        "arms": [{"name": "hybrid", "train": "train/hybrid.yaml"}],
        "analytic": ["paper", "open-loop"], "also_against": ["open-loop"],
        "evaluation": {"bootstrap_reps": 100},
    })  # fmt: skip
    records = []
    for seed in (0, 1):
        records.append(_record("paper", "paper", "a_severe", seed, True, 1.0))
        records.append(_record("open-loop", "open-loop", "a_severe", seed, False, 1.0))
        records.append(_record("hybrid", "h0", "a_severe", seed, seed == 1, 1.0))
    for record in records:  # the task score's other half, read by the score tables
        record.update(steps_on_plan=4, steps_planned=8)
    arms = ["paper", "open-loop", "hybrid"]
    by_arm = {arm: [r for r in records if r["arm"] == arm] for arm in arms}
    lines = _level_sections(cfg, records, by_arm, arms, ["a_severe"],
                            {"a_severe": "severe"}, np.random.default_rng(0), {})  # fmt: skip
    text = "\n".join(lines)
    first, second = text.split("## By level: against open-loop on the same episodes")
    assert "## By level: against paper on the same episodes" in first
    hybrid_rows = [line for line in (first, second) for line in line.splitlines()
                   if line.startswith("| severe | hybrid |")]  # fmt: skip
    assert "| -50.0 |" in hybrid_rows[0] and "| +50.0 |" in hybrid_rows[1]


def test_the_report_says_how_many_seeds_a_level_was_walked_on(tmp_path) -> None:
    """``evaluation.episodes_by_level`` is named in the report's opening paragraph (the
    records here are hand-made, 2 seeds of one severe scenario, and the level's count is
    theirs)."""
    from training.experiments.compare_config import CompareConfig
    from training.experiments.compare_report import write_report

    cfg = CompareConfig.from_mapping({
        "name": "seeds", "seeds": [0], "timesteps": 1,
        "arms": [{"name": "hybrid", "train": "train/hybrid.yaml"}],
        "analytic": ["paper"],
        "evaluation": {"bootstrap_reps": 100, "episodes_by_level": {"severe": 2}},
    })  # fmt: skip
    from training.experiments.aggregate import FIGURES

    figures = {**dict.fromkeys(FIGURES, 1.0), "steps_on_plan": 4, "steps_planned": 8}
    records = [
        {**figures, **_record(arm, run, "a_severe", seed, fell, 1.0)}
        for seed in (0, 1)
        for arm, run, fell in (("paper", "paper", True), ("hybrid", "h0", seed == 1))
    ]
    report = write_report(cfg, tmp_path, records, {"hybrid": []}, wall_s=1.0,
                          levels={"a_severe": "severe"})  # fmt: skip
    text = report.read_text()
    assert "seeds: 2 a scenario at the severe level" in text
    assert "| severe | hybrid | 1 | 1/2 (50%" in text


def test_a_diverged_episode_is_no_standing_walk_in_any_pair() -> None:
    """A simulation that diverged is neither a fall nor a walk (envs/grading.py): the pair
    it belongs to is left out, whichever side diverged. Paper fell on seed 0, stood on 1-2
    and diverged on 3 (its RMS over a cut window: 0 N); the run diverged on seed 0 and stood
    on 1-3. Counted as stands they would give -25 pp and a mutual mean of (-10 - 10 + 30) / 3;
    the graded pairs (seeds 1, 2) give 0 pp and 30 - 40 = -10 N."""
    paper = [_record("paper", "paper", "s", i, i == 0, 40.0) for i in range(4)]
    paper[3].update(physics_diverged=True, mutual_force_l_rms=0.0)
    run = [_record("hybrid", "h0", "s", i, False, 30.0) for i in range(4)]
    run[0]["physics_diverged"] = True
    falls, mutual = paired_differences(run, paper)
    assert falls == pytest.approx(0.0)
    assert mutual == pytest.approx(-10.0)
    with pytest.raises(ValueError, match="graded"):
        paired_differences(run[:1], paper)


def test_a_run_without_a_pair_that_stood_is_counted_out_of_the_mutual_mean_aloud() -> None:
    """Three runs; in h2's only episode it fell: it has no Δ mutual F_l, and the mean over
    h0 (-10) and h1 (+20) says it is over 2 of the 3 runs."""
    records = [_record("paper", "paper", "a_hard", 0, False, 40.0)]
    records += [_record("hybrid", "h0", "a_hard", 0, False, 30.0),
                _record("hybrid", "h1", "a_hard", 0, False, 60.0),
                _record("hybrid", "h2", "a_hard", 0, True, 0.0)]  # fmt: skip
    rows = level_rows(records, {"a_hard": "hard"}, ["paper", "hybrid"], "paper", reps=200,
                      rng=np.random.default_rng(0))  # fmt: skip
    hybrid = next(row for row in rows if row[1] == "hybrid")
    assert hybrid[2] == "3"
    assert hybrid[7].startswith("+5.0 [") and hybrid[7].endswith("] (2 of 3 runs)")


def test_the_report_leaves_diverged_episodes_out_and_counts_them(tmp_path) -> None:
    """Paper fell in both severe episodes; the run stood in one and diverged in the other:
    its falls are 0 of 1 graded episode, its Δ -100 pp over the one pair, and the report
    names the divergence."""
    from training.experiments.aggregate import FIGURES
    from training.experiments.compare_config import CompareConfig
    from training.experiments.compare_report import write_report

    cfg = CompareConfig.from_mapping({
        "name": "diverged", "seeds": [0], "timesteps": 1,
        "arms": [{"name": "hybrid", "train": "train/hybrid.yaml"}],
        "analytic": ["paper"], "evaluation": {"bootstrap_reps": 100},
    })  # fmt: skip
    figures = {**dict.fromkeys(FIGURES, 1.0), "steps_on_plan": 4, "steps_planned": 8}
    records = [{**figures, **_record("paper", "paper", "a_severe", seed, True, 1.0)}
               for seed in (0, 1)]  # fmt: skip
    records += [
        {**figures, **_record("hybrid", "h0", "a_severe", 0, False, 1.0)},
        {**figures, **_record("hybrid", "h0", "a_severe", 1, False, 1.0),
         "physics_diverged": True},
    ]  # fmt: skip
    text = write_report(cfg, tmp_path, records, {"hybrid": []}, wall_s=1.0,
                        levels={"a_severe": "severe"}).read_text()  # fmt: skip
    assert "simulation diverged" in text and "hybrid 1." in text
    assert "| severe | hybrid | 1 | 0/1 (0%" in text
    assert "| -100.0 |" in text


def test_a_run_diverged_wherever_it_walked_is_counted_out_not_a_crash(tmp_path) -> None:
    """h1 diverged in both severe episodes: it has no graded pair (no Δ, said as 1 of 2
    runs) and no graded episode in the scenario, which the task score then leaves out,
    saying so, instead of failing the whole report."""
    from training.experiments.aggregate import FIGURES
    from training.experiments.compare_config import CompareConfig
    from training.experiments.compare_report import write_report

    cfg = CompareConfig.from_mapping({
        "name": "diverged", "seeds": [0, 1], "timesteps": 1,
        "arms": [{"name": "hybrid", "train": "train/hybrid.yaml"}],
        "analytic": ["paper"], "evaluation": {"bootstrap_reps": 100},
    })  # fmt: skip
    figures = {**dict.fromkeys(FIGURES, 1.0), "steps_on_plan": 4, "steps_planned": 8}
    records = []
    for seed in (0, 1):
        for scenario in ("a_severe", "b_severe"):
            records.append({**figures, **_record("paper", "paper", scenario, seed, True, 1.0)})
            records.append({**figures, **_record("hybrid", "h0", scenario, seed, False, 1.0)})
        records.append({**figures, **_record("hybrid", "h1", "b_severe", seed, False, 1.0)})
        records.append({**figures, **_record("hybrid", "h1", "a_severe", seed, False, 1.0),
                        "physics_diverged": True})  # fmt: skip
    levels = {"a_severe": "severe", "b_severe": "severe"}
    text = write_report(cfg, tmp_path, records, {"hybrid": []}, wall_s=1.0,
                        levels=levels).read_text()  # fmt: skip
    assert "Left out of the task score (some run has no graded episode there): ['a_severe']" in (
        text
    )
    assert "task score over the severe scenarios (1 of 2, every run graded there)" in text
    # h0 -100 pp on 4 pairs, h1 -100 pp on its 2 graded pairs (b_severe): 0 of 6 graded falls
    assert "| severe | hybrid | 2 | 0/6 (0%, 0%-39%) | -100.0 [-100.0, -100.0] | -100 -100 |" in (
        text
    )
    only_diverged = [r for r in records if r["model"] != "h1" or r["scenario"] == "a_severe"]
    rows = level_rows(only_diverged, levels, ["paper", "hybrid"], "paper", reps=100,
                      rng=np.random.default_rng(0))  # fmt: skip
    hybrid = next(row for row in rows if row[1] == "hybrid")
    assert hybrid[4] == "-100.0 (1 of 2 runs)"
