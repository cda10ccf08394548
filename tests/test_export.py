"""``biped export``: the ONNX graph against the torch policy, and an episode without torch.

The policy under test is built, not trained: a PPO actor with random (non-zero) weights, its
action net scaled up so that some actions reach the [-1, 1] clip, and ``VecNormalize``
statistics gathered from real env steps, saved the way ``biped train`` saves a model. The
comparisons are against ``SavedPolicy`` (what ``biped evaluate --model`` runs), never the
export's own output.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import write_short_configs

from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from training.rl.policy import SavedPolicy, policy_episode
from training.rl.train_config import TrainConfig

ROOT = Path(__file__).resolve().parents[1]
LANDING = Scenario.from_mapping(
    {"name": "landing_test", "families": [{"family": "landing_errors", "position_m": 0.004}]}
)
GROUPS = ["attitude", "foot_wrenches", "loading", "phase", "body_rate"]
WEIGHT_STD = 0.02
SATURATED = (0, 7)  # left foot x, right foot y


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A run directory (``final/`` + run card) of an untrained but non-trivial policy."""
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.rl.ppo import build_model
    from training.rl.run_card import write_run_card
    from training.rl.run_files import FINAL, save_atomically

    configs = write_short_configs(tmp_path_factory.mktemp("configs"))
    cfg = TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(configs), "observation": {"groups": GROUPS}},
            "n_envs": 1,
            "timesteps": 64,
            "ppo": {"n_steps": 64, "batch_size": 64},
            "policy": {"zero_init_action": False},
            "validation": None,
        }
    )
    fields = cfg.env_fields()
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**fields)]), clip_obs=3.0)
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    venv.seed(0)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(150):  # real observation statistics (VecNormalize updates while training)
        venv.step(rng.uniform(-0.2, 0.2, (1, 12)).astype(np.float32))
    with torch.no_grad():  # feedback of a few tenths of a unit, two actions held at the clip
        action_net = model.policy.action_net
        action_net.weight.normal_(0.0, WEIGHT_STD, generator=torch.Generator().manual_seed(1))
        action_net.bias[list(SATURATED)] = torch.tensor([1.5, -1.5])
    run = tmp_path_factory.mktemp("run")
    save_atomically(model, venv, run / FINAL, {"timesteps": 0, "seed": 0, "wall_s": 0.0})
    write_run_card(run, cfg, 0, status="finished")
    venv.close()
    return run


@pytest.fixture(scope="module")
def exported(saved_run: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    from training import cli

    path = tmp_path_factory.mktemp("onnx") / "policy.onnx"
    assert cli.main(["export", "--model", str(saved_run), "--onnx", str(path)]) == 0
    return path


@pytest.fixture(scope="module")
def torch_episode(saved_run: Path) -> tuple[dict[str, Any], np.ndarray, np.ndarray]:
    """The torch policy's episode on the short walk: its record, observations and actions
    (torch at one thread, as training and evaluation run it: its float32 sums depend on the
    thread count, which earlier tests in the session may have changed)."""
    import torch

    torch.set_num_threads(1)
    policy = SavedPolicy(saved_run / "final")
    env = BipedWalkEnv(**{**policy.env_fields, "mode": policy.mode, "disturbances": None})
    observations: list[np.ndarray] = []
    actions: list[np.ndarray] = []

    def act(obs: np.ndarray) -> np.ndarray:
        action = policy(obs)
        observations.append(obs.copy())
        actions.append(action)
        return action

    record = policy_episode(env, act, LANDING, seed=3)
    return record, np.stack(observations), np.stack(actions)


@pytest.mark.slow
def test_metadata_describes_the_env(exported: Path, saved_run: Path) -> None:
    import onnx

    from training.rl.onnx_policy import OnnxPolicy

    model = onnx.load(str(exported))
    assert model.opset_import[0].version >= 17
    (graph_input,) = model.graph.input
    assert graph_input.name == "observation"
    policy = OnnxPolicy(exported)
    env = BipedWalkEnv(**policy.env_fields, disturbances=None)
    assert policy.observation_structure == env.observation_structure  # from the env itself
    assert list(policy.observation_structure) == GROUPS
    assert policy.observation_size == env.observation_space.shape[0]
    assert policy.mode == "hybrid"
    assert policy.residual == {"max_translation": 0.003, "max_rotation": 0.015}
    # the action's groups, as the env makes them (issue 21)
    assert policy.metadata["action_structure"] == {
        name: [where.start, where.stop] for name, where in env.action_structure.items()
    }
    assert int(policy.metadata["action_size"]) == env.action_space.shape[0]
    card = json.loads((saved_run / "run_card.json").read_text())
    assert policy.metadata["commit"] == card["provenance"]["commit"]
    assert policy.metadata["normalisation"]["clip_obs"] == 3.0
    policy.check_structure(env.observation_structure)
    with pytest.raises(ValueError, match="observation groups"):
        policy.check_structure(BipedWalkEnv(disturbances=None).observation_structure)
    with pytest.raises(ValueError, match="shape"):
        policy(np.zeros(3, np.float32))


@pytest.mark.slow
def test_onnxruntime_agrees_with_the_torch_policy_on_recorded_observations(
    exported: Path, torch_episode: tuple[dict[str, Any], np.ndarray, np.ndarray]
) -> None:
    from training.rl.onnx_policy import OnnxPolicy

    _, observations, actions = torch_episode
    policy = OnnxPolicy(exported)
    batch = policy(observations)
    assert batch.shape == actions.shape == (len(observations), 12)
    np.testing.assert_allclose(batch, actions, rtol=0, atol=1e-5)
    one_by_one = np.stack([policy(o) for o in observations[::25]])
    np.testing.assert_allclose(one_by_one, actions[::25], rtol=0, atol=1e-5)
    # the fixture reaches both the clip and the inside of the box, and normalises for real
    assert np.any(np.abs(actions) == 1.0) and np.any(np.abs(actions) < 0.5)
    assert np.all(np.abs(batch) <= 1.0)


EPISODE_SCRIPT = """
import json, sys
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from training.rl.onnx_policy import OnnxPolicy
from training.rl.policy import policy_episode

policy = OnnxPolicy(sys.argv[1])
env = BipedWalkEnv(**policy.env_fields, disturbances=None)
policy.check_structure(env.observation_structure)
scenario = Scenario.from_mapping(json.loads(sys.argv[2]))
record = policy_episode(env, policy, scenario, seed=3)
print(json.dumps({"record": record, "torch": "torch" in sys.modules,
                  "sb3": "stable_baselines3" in sys.modules}))
"""


@pytest.mark.slow
def test_an_episode_with_the_onnx_policy_needs_no_torch_and_matches(
    exported: Path, torch_episode: tuple[dict[str, Any], np.ndarray, np.ndarray]
) -> None:
    done = subprocess.run(
        [sys.executable, "-c", EPISODE_SCRIPT, str(exported), json.dumps(LANDING.to_dict())],
        cwd=ROOT, env={**os.environ, "MUJOCO_GL": "egl"}, capture_output=True, text=True,
        timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["torch"] is False and result["sb3"] is False
    onnx_record, (torch_record, _, _) = result["record"], torch_episode
    _assert_same_figures(onnx_record, {k: v for k, v in torch_record.items() if k != "wall_time"})


# single-tick extremes and per-phase details: where the chaotic growth shows first
CHAOTIC = frozenset(
    {"phases", "mutual_force_l_peak", "tilt_max_deg", "attitude_error_max_deg", "heading_deg"}
)


def _assert_same_figures(got: Any, expected: Any, where: str = "record") -> None:
    """Counts, flags and names equal; real-valued figures to 5 % (the actions differ by
    ~1e-7 between the two runtimes' float32 kernels, and by as much between thread
    settings of either; the closed loop's contacts grow that chaotically: measured up to
    1.5e-3 relative on most figures and 3.4 % on the sub-degree heading of the short walk.
    The action parity itself is checked to 1e-5 on the same observations above)."""
    if isinstance(expected, dict):
        for key, value in expected.items():
            if key in CHAOTIC:
                continue
            _assert_same_figures(got[key], value, f"{where}.{key}")
    elif isinstance(expected, list):
        assert len(got) == len(expected), where
        for k, (a, b) in enumerate(zip(got, expected, strict=True)):
            _assert_same_figures(a, b, f"{where}[{k}]")
    elif isinstance(expected, float):
        assert got == pytest.approx(expected, rel=5e-2, abs=1e-3, nan_ok=True), where
    else:
        assert got == expected, where


def test_a_file_from_before_the_action_groups_has_the_foot_group() -> None:
    from training.rl.onnx_policy import KEYS, PREFIX, read_metadata

    props = {PREFIX + key: "{}" for key in KEYS} | {PREFIX + "format": "1"}
    assert read_metadata(props)["action_structure"] == {"foot": [0, 12]}
    props[PREFIX + "action_structure"] = '{"foot": [0, 12], "step": [12, 15]}'
    assert read_metadata(props)["action_structure"]["step"] == [12, 15]


def test_a_file_without_the_metadata_is_refused(tmp_path: Path) -> None:
    from training.rl.onnx_policy import read_metadata

    with pytest.raises(ValueError, match=r"biped\.observation_structure"):
        read_metadata({"biped.format": "1"})
    with pytest.raises(FileNotFoundError, match="no ONNX file"):
        from training.rl.onnx_policy import OnnxPolicy

        OnnxPolicy(tmp_path / "missing.onnx")


def test_export_of_a_directory_without_a_model_names_it(tmp_path: Path, capsys) -> None:
    from training import cli

    code = cli.main(["export", "--model", str(tmp_path), "--onnx", str(tmp_path / "p.onnx")])
    assert code == 2
    assert "no model.zip" in capsys.readouterr().err
