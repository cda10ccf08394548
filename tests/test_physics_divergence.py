"""A diverging simulation is an episode end, not a crash (issue 24, item 3).

The divergence is provoked through the ordinary scenario path: a push of 1e12 N on the 40 kg
torso (``qacc`` ~ 2.5e10 m/s², beyond MuJoCo's ``mjMAXVAL`` of 1e10) at plan time 0.05 s,
the 6th tick; or a NaN put into the state. The truth each test checks against is MuJoCo's
own: its warning counters (``data.warning[mjWARN_BADQACC / BADQPOS / BADQVEL].number``) and
the state it leaves, never the env's own flag alone. MuJoCo writes ``MUJOCO_LOG.TXT`` into
the working directory on a warning: each test runs in its own temporary directory.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest

from envs.controller import Controller
from envs.episode import RunConfig, build_controller, run_episode
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from training.experiments.aggregate import aggregate
from training.experiments.evaluate import read_records, run_episodes

PUSH_TICK = 5  # start_s 0.05 s at 100 Hz


def _blow_up(start_s: float = PUSH_TICK * 0.01, name: str = "blow_up") -> Scenario:
    return Scenario.from_mapping(
        {
            "name": name,
            "families": [
                {
                    "family": "push",
                    "force_n": 1e12,
                    "duration_s": 0.01,
                    "start_s": start_s,
                    "azimuth_deg": 0.0,
                }
            ],
        }
    )


WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
)


def _counts(data: mujoco.MjData) -> list[int]:
    """MuJoCo's divergence warning counters (bad qpos, qvel, qacc), read from MjData."""
    return [int(data.warning[int(w)].number) for w in WARNINGS]


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo's MUJOCO_LOG.TXT lands here


def test_a_diverging_step_ends_the_episode_truncated_with_the_flag(short_configs: Path) -> None:
    """The push's tick: MuJoCo flags a bad qacc and resets the state (sound-looking again);
    the env ends the episode there, truncated (not terminated: the robot did not fall), with
    ``physics_diverged``, MuJoCo's counts, the reset's info and the figures of the ticks
    before; nothing raised, the tick pays nothing, the observation is the last sound one."""
    env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid", disturbances=None)
    obs, reset_info = env.reset(options={"scenario": _blow_up(), "seed": 0})
    data = env.controller.data
    zero = np.zeros(12, np.float32)
    for _ in range(PUSH_TICK):
        obs, _, terminated, truncated, info = env.step(zero)
        assert _counts(data) == [0, 0, 0]  # MuJoCo: sound so far
        assert not (terminated or truncated) and "physics_diverged" not in info
    time_before = float(data.time)
    last, reward, terminated, truncated, info = env.step(zero)
    # MuJoCo's truth: a bad qacc, and its auto-reset took the time back and left a finite state
    assert _counts(data)[2] >= 1
    assert float(data.time) < time_before and np.all(np.isfinite(data.qpos))
    assert terminated is False and truncated is True
    assert info["physics_diverged"] is True
    assert info["physics_warnings"] == dict(
        zip(("bad_qpos", "bad_qvel", "bad_qacc"), _counts(data), strict=True)
    )
    assert info["tick"] == PUSH_TICK
    assert {k: info[k] for k in reset_info} == reset_info
    assert reward == 0.0 and all(v == 0.0 for k, v in info.items() if k.startswith("reward_"))
    assert np.array_equal(last, obs) and env.observation_space.contains(last)
    figures = info["episode_figures"]
    assert figures["physics_diverged"] is True and figures["fell"] is False
    assert figures["ticks"] == PUSH_TICK  # the diverged tick is not graded
    assert math.isfinite(figures["tilt_rms_deg"]) and figures["tilt_max_deg"] < 5.0


def test_sb3_sees_a_truncation_and_the_next_episode_runs(
    short_configs: Path, tmp_path: Path
) -> None:
    """Through SB3's DummyVecEnv (what ``BatchedSubprocVecEnv`` reproduces bit for bit) and a
    training distribution of the blow-up alone: done, ``TimeLimit.truncated`` (PPO bootstraps),
    the terminal observation kept, the env reset onto a fresh, sound simulation."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    distribution = tmp_path / "blow_up.yaml"
    distribution.write_text(
        json.dumps({"name": "blow_up", "entries": [{"scenario": _blow_up().to_dict()}]})
    )
    env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid", disturbances=str(distribution))
    venv = DummyVecEnv([lambda: env])
    venv.seed(3)
    venv.reset()
    zero = np.zeros((1, 12), np.float32)
    for _ in range(PUSH_TICK):
        _, _, dones, _ = venv.step(zero)
        assert not dones[0]
    first = env.controller
    _, rewards, dones, infos = venv.step(zero)
    assert _counts(first.data)[2] >= 1  # MuJoCo flagged the episode that ended
    assert dones[0] and infos[0]["TimeLimit.truncated"] is True and rewards[0] == 0.0
    assert infos[0]["physics_diverged"] is True and "terminal_observation" in infos[0]
    assert env.controller is not first and _counts(env.controller.data) == [0, 0, 0]
    _, _, dones, _ = venv.step(zero)  # training goes on
    assert not dones[0]


def test_run_episode_records_the_divergence_as_its_own_outcome(short_configs: Path) -> None:
    """``run_episode`` stops at the diverged tick without an exception: the report says
    ``physics_diverged`` (not fell), grades the ticks before it exactly as the same episode
    cut there by ``seconds``, and MuJoCo's counter is what says so."""
    run = RunConfig.load(short_configs)
    seen: list[Controller] = []
    report = run_episode(run, "paper", 0, _blow_up(), on_tick=lambda c, _: seen.append(c))
    assert _counts(seen[0].data)[2] >= 1
    assert report.physics_diverged is True and report.fell is False
    assert report.ticks == len(seen) == PUSH_TICK
    cut = run_episode(run, "paper", 0, _blow_up(), seconds=PUSH_TICK * 0.01)
    assert cut.physics_diverged is False and cut.ticks == PUSH_TICK
    same = ("distance", "tilt_rms_deg", "tilt_max_deg", "attitude_error_rms_deg")
    assert [getattr(report, k) for k in same] == [getattr(cut, k) for k in same]


def test_a_divergence_in_the_first_tick_has_no_graded_tick(short_configs: Path) -> None:
    """Pushed in the first tick: nothing is graded; per-tick figures NaN, no exception. In
    the second: one tick graded, the CoM's own displacement in it (truth, not a stand-in)."""
    run = RunConfig.load(short_configs)
    report = run_episode(run, "paper", 0, _blow_up(0.0))
    assert report.physics_diverged is True and report.ticks == 0 and not report.fell
    assert report.distance == 0.0 and report.steps_taken == 0
    assert math.isnan(report.tilt_rms_deg) and math.isnan(report.foot_force_error_rms_pct)
    seen: list[float] = []  # the CoM x at the end of each graded tick
    controller, _, _ = build_controller(run, "paper", 0, _blow_up(0.01))
    start = float(controller.truth().com[0])
    one = run_episode(
        run, "paper", 0, _blow_up(0.01), on_tick=lambda _, r: seen.append(float(r.truth.com[0]))
    )
    assert one.physics_diverged is True and one.ticks == len(seen) == 1
    assert math.isfinite(one.tilt_rms_deg) and one.distance == seen[0] - start != 0.0


def test_a_nan_state_without_mujocos_auto_reset_is_caught_too(short_configs: Path) -> None:
    """With ``autoreset`` disabled MuJoCo leaves the NaN in the state (and counts it): the
    controller's tick says ``physics_diverged`` and the walk grader does not see the tick."""
    controller, data, _ = build_controller(RunConfig.load(short_configs), "paper", 0, _blow_up(9.0))
    controller.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)  # own model
    assert controller.tick().physics_diverged is False
    data.qvel[0] = math.nan
    result = controller.tick()
    assert not np.all(np.isfinite(data.qpos)) and _counts(data)[1] >= 1  # MuJoCo's truth
    assert result.physics_diverged is True and controller.physics_diverged
    assert result.fell is False and controller.walk_grader.fell is False


def test_a_sound_episode_ends_with_the_flag_false(short_configs: Path) -> None:
    """The plan's end of a flat walk: truncated with ``physics_diverged`` False, MuJoCo's
    counters zero, the figures say so too."""
    env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid", disturbances=None)
    env.reset(seed=0)
    zero = np.zeros(12, np.float32)
    while True:
        _, _, terminated, truncated, info = env.step(zero)
        if terminated or truncated:
            break
        assert "physics_diverged" not in info
    assert truncated and _counts(env.controller.data) == [0, 0, 0]
    assert info["physics_diverged"] is False
    assert info["episode_figures"]["physics_diverged"] is False


def test_evaluate_records_and_counts_divergence_apart(short_configs: Path, tmp_path: Path) -> None:
    """``biped evaluate``'s library side: the diverged episode's record says so, the run
    goes on to the next episode, and the aggregate counts it apart: not a fall, not a
    standing episode, out of the figures' means."""
    flat = Scenario.from_mapping({"name": "flat", "families": []})
    results = tmp_path / "out" / "episodes.jsonl"
    results.parent.mkdir()
    jobs = [("paper", _blow_up(), 0), ("paper", flat, 0)]
    run_episodes(jobs, results, config_dir=short_configs, seconds=0.2, workers=1)
    records = {r["scenario"]: r for r in read_records(results)}
    assert records["blow_up"]["physics_diverged"] is True and records["blow_up"]["fell"] is False
    assert records["flat"]["physics_diverged"] is False
    rows = {r["scenario"]: r for r in aggregate(list(records.values()))}
    assert rows["blow_up"]["physics_diverged"] == 1 and math.isnan(rows["blow_up"]["fall_rate"])
    assert math.isnan(rows["blow_up"]["tilt_rms_deg"])
    assert rows["flat"]["physics_diverged"] == 0 and rows["flat"]["fall_rate"] == 0.0


def _record(fell: bool, steps: float, diverged: bool | None) -> dict[str, Any]:
    record: dict[str, Any] = {"scenario": "s", "mode": "paper", "fell": fell}
    record |= {figure: steps for figure in ("steps_taken", "steps_on_plan", "tilt_rms_deg")}
    record |= {
        figure: 0.0
        for figure in (
            "attitude_error_rms_deg", "mutual_force_l_rms", "mutual_force_l_peak",
            "twist_l_rms", "moment_n_rms", "rocking_rms_deg", "slip_m",
        )
    }  # fmt: skip
    if diverged is not None:  # None: a record written before the field existed
        record["physics_diverged"] = diverged
    return record


def test_the_aggregate_leaves_diverged_episodes_out_of_falls_and_figures() -> None:
    """Hand-worked: a fall (2 steps), a standing walk (4 steps, an old record without the
    field) and a divergence (9 steps): fall rate 1/2, steps 3 ± √2, one diverged."""
    rows = aggregate(
        [_record(True, 2.0, False), _record(False, 4.0, None), _record(False, 9.0, True)]
    )
    (row,) = rows
    assert row["episodes"] == 3 and row["physics_diverged"] == 1
    assert row["fall_rate"] == 0.5
    assert row["steps_taken"] == 3.0 and row["steps_taken_std"] == pytest.approx(math.sqrt(2.0))


def test_the_table_shows_a_diverged_column_only_when_an_episode_diverged() -> None:
    """The printed table: with a diverged episode a ``diverged`` column (the count) and the
    fall rate of a row whose episodes all diverged is n/a; without one, the columns as ever."""
    from training.experiments.aggregate import table_rows

    sound = aggregate([_record(False, 4.0, False)])
    assert "diverged" not in table_rows(sound)[0]
    mixed = aggregate([_record(False, 4.0, False), {**_record(False, 9.0, True), "mode": "kajita"}])
    rows = {r["mode"]: r for r in table_rows(mixed)}
    assert rows["paper"]["diverged"] == "0" and rows["paper"]["falls"] == "0%"
    assert rows["kajita"]["diverged"] == "1" and rows["kajita"]["falls"] == "n/a"


def test_a_copied_controller_reads_its_own_simulations_warnings(short_configs: Path) -> None:
    """``copy.deepcopy`` of a controller (foot calibration replays copies) diverges on its
    own: MuJoCo flags the copy's data, the copy says so, the original stays sound."""
    import copy

    controller, data, _ = build_controller(RunConfig.load(short_configs), "paper", 0)
    controller.tick()
    twin = copy.deepcopy(controller)
    assert twin.data is not data
    twin.data.qvel[0] = math.nan
    assert twin.tick().physics_diverged is True and _counts(twin.data)[1] >= 1
    assert controller.tick().physics_diverged is False and _counts(data) == [0, 0, 0]


def test_a_record_torn_by_a_kill_does_not_take_the_next_one_with_it(
    short_configs: Path, tmp_path: Path
) -> None:
    """A kill mid-write leaves a torn last line; the next invocation's first record starts
    on a line of its own, so it is read, and only the torn episode is walked again."""
    flat = Scenario.from_mapping({"name": "flat", "families": []})
    results = tmp_path / "out" / "episodes.jsonl"
    results.parent.mkdir()
    run_episodes([("paper", flat, 0)], results, config_dir=short_configs, seconds=0.2, workers=1)
    whole = results.read_text()
    results.write_text(whole + whole[: len(whole) // 2])  # seed 0's record again, cut short
    jobs = [("paper", flat, 0), ("paper", flat, 1)]
    records = run_episodes(jobs, results, config_dir=short_configs, seconds=0.2, workers=1)
    assert sorted(r["seed"] for r in records) == [0, 1]
    assert len(results.read_text().splitlines()) == 3  # seed 0, the torn line, seed 1
