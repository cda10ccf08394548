"""Smoke test of ``biped bench sim --quick --json``: every field present, rates sane."""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path
from typing import Any

import pytest

from envs.env_config import EnvConfig
from training.cli import main
from training.rl.train_config import TrainConfig
from training.tools.benchmarks import simulation as bench


@pytest.fixture(scope="module")
def result() -> dict[str, Any]:
    """One ``biped bench sim --quick --json`` through the CLI (the few-second version)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "sim", "--quick", "--json"]) == 0
    parsed: dict[str, Any] = json.loads(out.getvalue())
    return parsed


def _positive_finite(value: float) -> bool:
    return math.isfinite(value) and value > 0.0


def test_cli_prints_one_json_object(result: dict[str, Any]) -> None:
    assert set(result) >= {"physics", "modes", "humanoid_v5", "overhead_goal_met", "wall_s"}
    assert set(result["modes"]) == set(bench.MODES)
    assert result["overhead_goal_met"] == all(
        m["overhead_goal_met"] for m in result["modes"].values()
    )


def test_every_field_is_there_and_positive(result: dict[str, Any]) -> None:
    physics = result["physics"]
    for key in ("mj_step_us", "mj_step_per_s", "tick_limit_per_s", "realtime_factor"):
        assert _positive_finite(physics[key]), key
    assert physics["tick_limit_per_s"] == pytest.approx(
        physics["mj_step_per_s"] / physics["substeps"]
    )
    for mode in bench.MODES:
        m = result["modes"][mode]
        assert set(m["stages_us"]) == set(bench.STAGES)
        for key in ("tick_us", "ticks_per_s", "ratio_to_physics_limit", "physics_us"):
            assert _positive_finite(m[key]), (mode, key)
        assert math.isfinite(m["overhead"]) and isinstance(m["overhead_goal_met"], bool)
        assert math.isfinite(m["overhead_same_ticks"]) and m["overhead_same_ticks"] > -1.0
        # every measured stage ran; the untimed "rest" may be tiny but the total adds up
        for stage in bench.STAGES[:-1]:
            assert _positive_finite(m["stages_us"][stage]), (mode, stage)
        assert sum(m["stages_share"].values()) == pytest.approx(1.0, rel=1e-6)
        assert m["overhead_goal_met"] == (m["overhead"] < bench.OVERHEAD_GOAL)
        assert not m["fell"]
    humanoid = result["humanoid_v5"]
    for key in ("env_step_us", "env_steps_per_s", "mj_step_per_s"):
        assert _positive_finite(humanoid[key]), key
    assert humanoid["frame_skip"] == 5


def test_stage_timers_are_removed_after_the_bench() -> None:
    from envs.episode import RunConfig, build_controller

    controller, _, _ = build_controller(RunConfig.load(), "paper", 0)
    timers = bench.StageTimers()
    with timers.installed(controller):
        assert "torso_target" in vars(controller.mapping)
        controller.tick()
    assert "torso_target" not in vars(controller.mapping)
    assert "sample_codes" not in vars(controller.sensing)
    assert timers.seconds["physics"] > 0.0 and timers.seconds["sensors"] > 0.0


def test_env_bench_prints_its_ratios() -> None:
    """``biped bench env --quick --json``: the env beside the bare tick and the physics."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "env", "--quick", "--json"]) == 0
    result = json.loads(out.getvalue())
    for key in ("physics_tick_us", "controller_tick_us", "env_step_us", "reset_flat_s"):
        assert _positive_finite(result[key]), key
    assert result["env_overhead"] == pytest.approx(
        result["env_step_us"] / result["controller_tick_us"] - 1.0
    )
    # no timing inequality here: the machines are noisy, the ratios are the bench's to print
    assert 0.0 < result["reset_share_flat"] < 1.0
    assert result["reset_share_goal_met"] == (
        max(result["reset_share_flat"], result["reset_share_training"]) <= 0.05
    )
    prepared = result["reset_prepared_s"]
    assert _positive_finite(prepared)
    assert result["reset_share_prepared"] == pytest.approx(
        prepared / (prepared + result["episode_ticks"] * 1e-6 * result["env_step_us"])
    )


@pytest.mark.slow
def test_train_bench_json_has_the_ratio() -> None:
    """``biped bench train --quick --json``: every layout's rate, the ratios of the batched
    layout to Walker2d-v5's and to one process."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["bench", "train", "--quick", "--json", "--envs", "4"]) == 0
    result = json.loads(out.getvalue())
    for key in ("biped_steps_per_s", "walker2d_steps_per_s", "biped_one_worker_steps_per_s"):
        assert _positive_finite(result[key]), key
    assert result["ratio"] == pytest.approx(
        result["biped_steps_per_s"] / result["walker2d_steps_per_s"]
    )
    assert result["worker_gain"] == pytest.approx(
        result["biped_steps_per_s"] / result["biped_one_worker_steps_per_s"]
    )
    layouts = result["layouts"]
    assert result["physics_share"] == pytest.approx(
        result["biped_steps_per_s"] / layouts["biped_physics_batched"]["steps_per_s"]
    )
    assert result["physics_ceiling"] == pytest.approx(
        layouts["biped_physics_batched"]["steps_per_s"] / result["walker2d_steps_per_s"]
    )
    assert 1.0 < result["worker_gain_bound"] <= 2.0  # two workers
    assert all(0.0 < layout["env_share"] < 1.0 for layout in layouts.values())
    assert result["prepared_resets_gain"] == pytest.approx(
        result["biped_steps_per_s"] / layouts["biped_inline_resets"]["steps_per_s"]
    )
    # None: no episode ended in the quick run
    assert layouts["biped_inline_resets"]["prepared_reset_share"] in (0.0, None)
    assert layouts["walker2d_batched"]["prepared_reset_share"] is None
    assert layouts["biped_batched"]["n_envs"] == 4 and layouts["biped_batched"]["workers"] == 2
    assert layouts["biped_sb3"]["workers"] is None and result["n_steps"] == 64
    for ratio, layout in (
        ("privileged_critic_speed", "biped_privileged"),
        ("memory_speed", "biped_memory"),
        ("recurrent_speed", "biped_recurrent"),
    ):
        assert result[ratio] == pytest.approx(
            layouts[layout]["steps_per_s"] / result["biped_steps_per_s"]
        ), ratio  # fmt: skip
    assert all(_positive_finite(layout["steps_per_s"]) for layout in layouts.values())


def test_train_bench_figures_from_the_layouts_rates(monkeypatch: pytest.MonkeyPatch) -> None:
    """The train bench's ratios and goals from each layout's rates (PPO replaced by fixed
    rates: no timing here), every layout measured in each round after its warm-up; each
    ratio is the median of the rounds' own ratios (here 0.5, not the medians' 1000/2400),
    with their range."""
    from training.tools.benchmarks import training_speed as bench_train

    rates = {
        "biped_batched": [1200.0, 600.0, 1000.0], "walker2d_batched": [2400.0, 1000.0, 2500.0],
        "biped_one_process": [700.0, 350.0, 700.0], "biped_inline_resets": [1000.0, 500.0, 1000.0],
        "biped_sb3": [720.0, 360.0, 720.0], "walker2d_sb3": [1500.0, 750.0, 1500.0],
        "biped_physics_batched": [1600.0, 1000.0, 2000.0],
        "walker2d_one_process": [3000.0, 1250.0, 2500.0],
        "biped_privileged": [1080.0, 480.0, 1000.0], "biped_memory": [960.0, 540.0, 700.0],
        "biped_recurrent": [600.0, 240.0, 400.0],
    }  # fmt: skip
    calls: list[tuple[str, int]] = []

    class FakeRun:
        def __init__(self, layout: bench_train.Layout, cfg: Any, seed: int) -> None:
            self.layout, self.rollout = layout, cfg.ppo.n_steps * layout.n_envs
            self.rates: list[float] = []
            self.wall_s, self.cpu_s = 1.0, 0.25
            # in one process 0.8 of the time in the envs: Amdahl's bound over 3 workers 1/(0.2
            # + 0.8/3) = 2.14
            self.env_s = 0.8 if layout.key == "biped_one_process" else 0.5

        def learn(self, timesteps: int) -> None:
            calls.append((self.layout.key, timesteps))
            if timesteps:
                self.rates.append(rates[self.layout.key][len(self.rates)])

        def prepared_share(self) -> float | None:
            return 0.5 if self.layout.key == "biped_batched" else None

        def close(self) -> None:
            calls.append((self.layout.key, -1))

    monkeypatch.setattr(bench_train, "_Run", FakeRun)
    result = bench_train.measure(timesteps=3000, envs=6, workers=3, repetitions=3)
    assert [key for key, steps in calls if steps == 0] == list(rates)  # one warm-up each
    assert sum(steps == 1000 for _, steps in calls) == 3 * len(rates)
    assert sum(steps == -1 for _, steps in calls) == len(rates)  # every layout closed
    assert result["ratio"] == pytest.approx(0.5) and not result["ratio_goal_met"]
    assert result["ranges"]["ratio"] == pytest.approx([0.4, 0.6])
    assert result["worker_gain"] == pytest.approx(1200 / 700) and result["worker_gain_goal_met"]
    assert result["ranges"]["worker_gain"] == pytest.approx([1000 / 700, 1200 / 700])
    assert result["biped_steps_per_s"] == 1000.0 and result["steps_goal_met"]
    assert result["speedup_over_sb3"] == pytest.approx(1200 / 720)
    assert result["ratio_to_walker2d_sb3"] == pytest.approx(0.8)
    layouts = result["layouts"]
    assert layouts["biped_batched"]["label"] == "biped, 6 envs over 3 workers"
    assert layouts["biped_one_process"]["label"] == "biped, 6 envs in-process"
    assert layouts["walker2d_sb3"]["label"] == "Walker2d-v5, SubprocVecEnv, 2 workers"
    assert layouts["biped_inline_resets"]["label"] == "biped, 6 envs over 3 workers, resets inline"
    assert result["prepared_resets_gain"] == pytest.approx(1.2)
    assert layouts["biped_batched"]["prepared_reset_share"] == 0.5
    assert layouts["biped_batched"]["main_cpu_share"] == 0.25
    assert layouts["biped_batched"]["env_share"] == 0.5
    assert result["worker_gain_bound"] == pytest.approx(1 / (0.2 + 0.8 / 3))
    assert result["physics_share"] == pytest.approx(0.6)  # rounds 0.75, 0.6, 0.5
    assert result["ranges"]["physics_share"] == pytest.approx([0.5, 0.75])
    assert result["physics_ceiling"] == pytest.approx(0.8)  # rounds 0.667, 1.0, 0.8
    assert result["walker2d_worker_gain"] == pytest.approx(0.8)  # rounds 0.8, 0.8, 1.0
    assert layouts["biped_physics_batched"]["label"] == (
        "biped physics only (replayed), 6 envs over 3 workers"
    )
    assert result["privileged_critic_speed"] == pytest.approx(0.9)  # rounds 0.9, 0.8, 1.0
    assert layouts["biped_privileged"]["label"] == "biped, 6 envs over 3 workers, privileged critic"
    assert result["memory_speed"] == pytest.approx(0.8)  # rounds 0.8, 0.9, 0.7
    assert result["recurrent_speed"] == pytest.approx(0.4)  # rounds 0.5, 0.4, 0.4
    assert result["ranges"]["recurrent_speed"] == pytest.approx([0.4, 0.5])
    assert layouts["biped_recurrent"]["label"] == (
        "biped, 6 envs over 3 workers, privileged critic, LSTM 64 each"
    )
    rows = bench_train.report_rows(result)
    assert rows[0]["value"] == "1000 (25%, 50%)" and len(rows) == len(rates) + 13
    assert rows[len(rates)]["value"] == "0.50 (0.40-0.60)"


def test_the_train_benchs_learners_are_the_learning_changes() -> None:
    """Each compared learner (issue 22) is the training config with its change alone: the
    critic's truth groups; with them the actor's body rate, last action and 3 frames; or
    the truth with an LSTM for the actor and one for the critic."""
    from envs.privileged import PRIVILEGED_GROUPS
    from training.tools.benchmarks import training_speed as bench_train

    cfg = TrainConfig.load(bench_train.DEFAULT_CONFIG)
    configs = {name: bench_train.learner_config(cfg, name) for name in bench_train.LEARNERS}
    assert configs["plain"] == cfg
    for name in ("privileged", "memory", "recurrent"):
        observation = configs[name].env["observation"]
        assert observation["privileged"] == list(PRIVILEGED_GROUPS), name
        assert configs[name].ppo == cfg.ppo and configs[name].timesteps == cfg.timesteps
    memory = configs["memory"].env["observation"]
    assert memory["history"] == 3 and {"body_rate", "last_action"} <= set(memory["groups"])
    assert set(EnvConfig.resolve(None, {}).observation.groups) <= set(memory["groups"])
    assert configs["recurrent"].policy.recurrent is not None
    assert all(configs[n].policy.recurrent is None for n in ("plain", "privileged", "memory"))


def test_the_online_plans_figures_are_measured(result: dict[str, Any]) -> None:
    """A rebuild's cost and a walk that rebuilds at its steps (issue 21), beside the one
    that does not: the same span of the same walk, both ticked."""
    replan = result["replan"]
    for key in ("rebuild_us", "first_step_rebuild_us", "steady_tick_us", "stepping_tick_us"):
        assert _positive_finite(replan[key]), key
    assert replan["plan_ticks"] > replan["ticks"] > 0
    # every swing of the span rebuilt at least once (the command alternates every step)
    assert replan["rebuilds"] >= replan["steps_adjusted"] >= 2
    assert replan["overhead_goal_met"] == (replan["stepping_overhead"] < bench.OVERHEAD_GOAL)


def test_soak_smoke_reports_memory_and_speed_per_chunk(tmp_path) -> None:
    out = io.StringIO()
    rows = tmp_path / "soak.jsonl"
    with contextlib.redirect_stdout(out):
        code = main(
            [
                "bench",
                "soak",
                "--quick",
                "--steps",
                "600",
                "--chunks",
                "2",
                "--json",
                "--out",
                str(rows),
            ]
        )
    result = json.loads(out.getvalue())
    # each chunk was kept as it ended (a long soak stopped keeps them)
    kept = [json.loads(line) for line in rows.read_text().splitlines()]
    assert [row["steps_so_far"] for row in kept] == [300, 600]
    assert [row["rss_mb"] for row in kept] == [row["rss_mb"] for row in result["chunks"]]
    assert code == (0 if result["memory_holds"] else 1)
    assert result["steps"] == 600 and len(result["chunks"]) == 2
    assert result["rss_start_mb"] == result["chunks"][0]["rss_mb"] > 50.0
    assert result["rss_growth_mb"] == pytest.approx(result["rss_end_mb"] - result["rss_start_mb"])
    assert result["memory_holds"] == (result["rss_growth_mb"] < result["max_growth_mb"])
    assert all(_positive_finite(row["steps_per_s"]) for row in result["chunks"])
    # the summary beside the chunks: the same figures, and no machine path in it
    summary = json.loads((tmp_path / "soak.summary.json").read_text())
    assert summary["rss_growth_mb"] == result["rss_growth_mb"]
    stored = summary["provenance"]["config_dir"]
    assert not Path(stored).is_absolute()
    assert (tmp_path / stored).resolve() == Path(result["provenance"]["config_dir"]).resolve()


def test_resident_memory_sees_an_allocation() -> None:
    """RSS, the soak's measure, against a known allocation: 200 MB written to grows it by
    about that much, and freeing it gives it back."""
    import numpy as np

    from training.tools.benchmarks.soak import resident_mb

    before = resident_mb()
    block = np.ones(200 * 2**20 // 8)
    grown = resident_mb()
    del block
    assert 190.0 < grown - before < 215.0
    assert resident_mb() < grown - 150.0
