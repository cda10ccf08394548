"""The asymmetric actor-critic (issue 22): the critic's privileged groups are the simulator's
truth (checked against MuJoCo's own state), the actor never reads them (scrambled truth, the
same action; no gradient from them to the action), a saved model keeps the split, the ONNX
export carries the actor alone, and without privileged groups PPO's policy is today's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from envs.privileged import PRIVILEGED_GROUPS
from envs.scenarios import Scenario
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError
from training.rl.train_config import TrainConfig

ALL = list(PRIVILEGED_GROUPS)
PUSH = Scenario.from_mapping(
    {
        "name": "push_left",
        "families": [
            {"family": "push", "force_n": 60.0, "duration_s": 0.2, "azimuth_deg": 90.0,
             "start_s": 1.0}
        ],
    }
)  # fmt: skip


def _asymmetric_run(short_configs: Path) -> TrainConfig:
    """A one-env hybrid run whose critic reads every truth group, its residual not zeroed."""
    return TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "observation": {"privileged": ALL}},
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 64},
            "policy": {"zero_init_action": False},
            "validation": None,
        }
    )


def _env(short_configs: Path, **fields) -> BipedWalkEnv:
    fields = {"observation": {"privileged": ALL}, **fields}
    return BipedWalkEnv(config_dir=str(short_configs), disturbances=None, **fields)


def test_the_privileged_groups_are_the_simulators_truth(short_configs: Path) -> None:
    env = _env(short_configs)
    structure = env.observation_structure
    assert env.actor_size == structure["loading"].stop == 20
    assert env.observation_space.shape == (20 + sum(g.size for g in PRIVILEGED_GROUPS.values()),)
    env.reset(options={"scenario": PUSH, "seed": 3})
    zero = np.zeros(env.action_space.shape, np.float32)
    pushed, previous_com = [], None
    for _ in range(160):
        observation, *_ = env.step(zero)
        controller = env.controller
        data, ids = controller.physics.data, controller.physics.ids
        sample = controller.plan_stage()
        com = data.subtree_com[ids.torso_body]
        feet = data.site_xpos[ids.sole_centre_sites]
        # independent of envs/privileged.py: MuJoCo's state and the plan, by the docstring
        np.testing.assert_allclose(
            observation[structure["com_error"]][:3], (com - sample.com) / 0.1, atol=1e-5
        )
        np.testing.assert_allclose(
            observation[structure["feet"]], ((feet - sample.foot_pos) / 0.05).ravel(), atol=1e-5
        )
        if previous_com is not None:
            velocity = (com - previous_com) / controller.plan.dt
            np.testing.assert_allclose(
                observation[structure["com_error"]][3:], velocity - sample.com_vel, atol=1e-4
            )
            dcm = com[:2] + velocity[:2] / np.sqrt(9.81 / sample.com[2])
            np.testing.assert_allclose(
                observation[structure["capture_point"]],
                ((dcm - feet[:, :2]) / 0.1).ravel(),
                atol=1e-4,
            )
        previous_com = com.copy()
        pushed.append(observation[structure["push"]].copy())
    pushed = np.array(pushed)
    during = np.flatnonzero(np.abs(pushed[:, 1] - 0.6) < 1e-6)
    assert during.size >= 15  # the 0.2 s push, +y 60 N = 0.6 x 100 N, on the torso
    assert np.all(np.abs(pushed[:, 0]) < 1e-6) and np.all(np.abs(pushed[:, 2]) < 1e-6)
    assert np.all(pushed[during.max() + 2 :] == 0.0)  # and none after it
    # the critic's truth is not the actor's: the actor's groups equal a plain env's
    plain = BipedWalkEnv(config_dir=str(short_configs), disturbances=None)
    first, _ = plain.reset(options={"scenario": PUSH, "seed": 3})
    again, _ = env.reset(options={"scenario": PUSH, "seed": 3})
    np.testing.assert_array_equal(again[:20], first)


def _model(short_configs: Path, privileged: list[str]):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ppo import build_model

    cfg = TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None,
                    "observation": {"privileged": privileged}},
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 32},
            "policy": {"zero_init_action": False},  # an actor whose output moves
        }
    )  # fmt: skip
    venv = DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())])
    return build_model(cfg, venv, 0, None), venv


def test_the_actor_never_reads_the_critics_truth(short_configs: Path, tmp_path: Path) -> None:
    import torch
    from stable_baselines3 import PPO

    from training.rl.asymmetric import AsymmetricActorCriticPolicy

    model, venv = _model(short_configs, ALL)
    policy = model.policy
    assert isinstance(policy, AsymmetricActorCriticPolicy) and policy.actor_size == 20
    observation = venv.reset()
    rng = np.random.default_rng(0)
    scrambled = observation.copy()
    scrambled[:, 20:] = rng.uniform(-5, 5, size=scrambled[:, 20:].shape)
    action, _ = model.predict(observation, deterministic=True)
    assert np.abs(action).max() > 0.0
    np.testing.assert_array_equal(model.predict(scrambled, deterministic=True)[0], action)
    # the value does read it
    with torch.no_grad():
        values = [
            policy.predict_values(policy.obs_to_tensor(o)[0]) for o in (observation, scrambled)
        ]
    assert not torch.equal(*values)
    # no gradient from the truth to the action's mean, some to the value
    tensor = torch.as_tensor(observation, dtype=torch.float32).requires_grad_(True)
    distribution = policy.get_distribution(tensor)
    distribution.distribution.mean.sum().backward()
    assert torch.all(tensor.grad[:, 20:] == 0.0) and torch.any(tensor.grad[:, :20] != 0.0)
    tensor.grad = None
    policy.predict_values(tensor).sum().backward()
    assert torch.any(tensor.grad[:, 20:] != 0.0)
    # saved and loaded, the split holds
    model.save(tmp_path / "model.zip")
    loaded = PPO.load(tmp_path / "model.zip", device="cpu")
    assert isinstance(loaded.policy, AsymmetricActorCriticPolicy)
    assert loaded.policy.actor_size == 20
    np.testing.assert_array_equal(loaded.predict(scrambled, deterministic=True)[0], action)


def test_without_privileged_groups_the_policy_is_sb3s_own(short_configs: Path) -> None:
    from stable_baselines3.common.policies import ActorCriticPolicy

    model, _ = _model(short_configs, [])
    assert type(model.policy) is ActorCriticPolicy


def test_an_unknown_privileged_group_is_a_named_config_error(short_configs: Path) -> None:
    with pytest.raises(ConfigError, match="privileged"):
        BipedWalkEnv(config_dir=str(short_configs), observation={"privileged": ["com_eror"]})


@pytest.mark.slow
def test_the_onnx_export_is_the_actor_alone(short_configs: Path, tmp_path: Path) -> None:
    """Exported, an asymmetric policy takes the actor's 20 numbers; its recorded env has no
    truth groups; and its episode equals the torch policy's in the env with them."""
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from training.rl.export import export_onnx
    from training.rl.onnx_policy import OnnxPolicy
    from training.rl.policy import SavedPolicy, policy_episode
    from training.rl.ppo import build_model
    from training.rl.run_card import write_run_card
    from training.rl.run_files import FINAL, save_atomically

    cfg = _asymmetric_run(short_configs)
    venv = VecNormalize(DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())]))
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    venv.reset()
    rng = np.random.default_rng(0)
    for _ in range(100):  # statistics of real observations
        venv.step(rng.uniform(-0.2, 0.2, (1, 12)).astype(np.float32))
    with torch.no_grad():
        model.policy.action_net.weight.normal_(
            0.0, 0.02, generator=torch.Generator().manual_seed(1)
        )
    run = tmp_path / "run"
    save_atomically(model, venv, run / FINAL, {"timesteps": 0, "seed": 0, "wall_s": 0.0})
    write_run_card(run, cfg, 0, status="finished")
    result = export_onnx(run, tmp_path / "policy.onnx")
    assert result.max_abs_difference < 1e-5
    onnx_policy = OnnxPolicy(tmp_path / "policy.onnx")
    assert "privileged" not in onnx_policy.env_fields.get("observation", {})
    torch.set_num_threads(1)
    saved = SavedPolicy(run / FINAL)
    episodes = []
    for policy in (saved, onnx_policy):
        env = BipedWalkEnv(**{**policy.env_fields, "mode": "hybrid", "disturbances": None})
        assert env.observation_space.shape == ((43,) if policy is saved else (20,))
        record = policy_episode(env, policy, PUSH, seed=3)
        record.pop("wall_time", None)
        episodes.append(record)
    assert episodes[0]["steps_on_plan"] == episodes[1]["steps_on_plan"]
    assert episodes[0]["quality"] == pytest.approx(episodes[1]["quality"], rel=1e-4, abs=1e-6)


def test_exploration_and_schedule_options_reach_ppo(short_configs: Path) -> None:
    """gSDE and the linear learning-rate schedule (issue 22, item 4) are SB3's own: the
    model explores state-dependently, and its rate falls linearly to 0 over the budget."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.ppo import build_model

    cfg = TrainConfig.from_mapping(
        {
            "mode": "hybrid",
            "env": {"config_dir": str(short_configs), "disturbances": None},
            "n_envs": 1,
            "ppo": {"n_steps": 64, "batch_size": 32, "learning_rate": 4e-4, "use_sde": True,
                    "sde_sample_freq": 8, "lr_schedule": "linear"},
        }
    )  # fmt: skip
    model = build_model(cfg, DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())]), 0, None)
    assert model.use_sde and model.sde_sample_freq == 8
    assert model.lr_schedule(1.0) == pytest.approx(4e-4)  # progress remaining: all of it
    assert model.lr_schedule(0.25) == pytest.approx(1e-4)
    with pytest.raises(ConfigError, match="lr_schedule"):
        TrainConfig.from_mapping({"ppo": {"lr_schedule": "cosine"}})


def test_the_actors_memory_is_its_last_frames_oldest_first(short_configs: Path) -> None:
    """``observation.history`` (issue 22, item 2): the actor's vector at tick k is a plain
    env's observations of ticks k-2, k-1, k (the first frame standing for the ticks before
    the episode), the groups' slices name the newest frame, and the critic's truth comes
    after the whole memory."""
    plain = BipedWalkEnv(config_dir=str(short_configs), disturbances=None)
    memory = _env(short_configs, observation={"history": 3, "privileged": ["push"]})
    assert memory.actor_size == 60 and memory.observation_space.shape == (63,)
    assert memory.observation_structure["history"] == slice(0, 40)
    assert memory.observation_structure["attitude"] == slice(40, 46)
    assert memory.observation_structure["push"] == slice(60, 63)
    frames = [plain.reset(options={"scenario": PUSH, "seed": 5})[0]]
    stacked = [memory.reset(options={"scenario": PUSH, "seed": 5})[0]]
    zero = np.zeros(12, np.float32)
    for _ in range(30):
        frames.append(plain.step(zero)[0])
        stacked.append(memory.step(zero)[0])
    padded = [frames[0], frames[0], *frames]
    for k, observation in enumerate(stacked):
        np.testing.assert_array_equal(observation[:60], np.concatenate(padded[k : k + 3]))
    # a new episode starts its memory afresh
    again = memory.reset(options={"scenario": PUSH, "seed": 5})[0]
    np.testing.assert_array_equal(again, stacked[0])


def test_the_capture_reward_is_the_true_dcm_against_the_plans(short_configs: Path) -> None:
    """The ``capture`` term (issue 22, item 3), from MuJoCo's state independently of
    ``envs/privileged.py``: sat(|ξ − ξ_plan| / 0.05 m); small on the walk as planned, large
    from the tick the push acts; weight 0 by default (today's reward)."""
    env = BipedWalkEnv(config_dir=str(short_configs), disturbances=None, reward={"capture": 1.0})
    env.reset(options={"scenario": PUSH, "seed": 3})
    zero = np.zeros(12, np.float32)
    terms, previous = [], None
    for _ in range(160):
        *_, info = env.step(zero)
        controller = env.controller
        com = controller.physics.data.subtree_com[controller.physics.ids.torso_body].copy()
        sample = controller.plan.sample(controller.tick_index - 1)  # the tick just run
        velocity = sample.com_vel if previous is None else (com - previous) / controller.plan.dt
        omega = np.sqrt(9.81 / sample.com[2])
        error = (com[:2] + velocity[:2] / omega) - (sample.com[:2] + sample.com_vel[:2] / omega)
        expected = -(1.0 - np.exp(-((np.hypot(*error) / 0.05) ** 2)))
        assert info["reward_capture"] == pytest.approx(expected, abs=1e-9)
        terms.append(info["reward_capture"])
        previous = com
    before, after = np.array(terms[:95]), np.array(terms[100:130])
    assert before.min() > -0.1 and after.min() < -0.3  # a 60 N push of 0.2 s
    plain = BipedWalkEnv(config_dir=str(short_configs), disturbances=None)
    plain.reset(options={"scenario": PUSH, "seed": 3})
    assert all(plain.step(zero)[4]["reward_capture"] == 0.0 for _ in range(120))


def test_a_model_saved_before_the_move_loads_with_its_policy_class(
    short_configs: Path, tmp_path: Path
) -> None:
    """A model pickled when the policy lived at ``training.asymmetric`` (the pilot's
    checkpoints, issue 22) loads through ``moved_classes`` as today's class, with the same
    weights: its actions equal the model's before it was saved."""
    import base64
    import json
    import zipfile

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from training.rl.asymmetric import AsymmetricActorCriticPolicy
    from training.rl.ppo import build_model
    from training.rl.run_files import moved_classes

    cfg = _asymmetric_run(short_configs)
    venv = DummyVecEnv([lambda: BipedWalkEnv(**cfg.env_fields())])
    model = build_model(cfg, venv, seed=0, tensorboard=None)
    observations = np.random.default_rng(2).normal(size=(5, 43)).astype(np.float32)
    expected, _ = model.predict(observations, deterministic=True)
    saved = tmp_path / "model.zip"
    model.save(saved)
    # the archive as it was written before the move: the class by its old module path
    old = tmp_path / "old.zip"
    module, name = b"training.asymmetric", b"AsymmetricActorCriticPolicy"
    pickled = (
        b"\x80\x05\x8c" + bytes([len(module)]) + module + b"\x94\x8c"
        + bytes([len(name)]) + name + b"\x94\x93\x94."
    )  # fmt: skip
    with zipfile.ZipFile(saved) as source, zipfile.ZipFile(old, "w") as target:
        for item in source.infolist():
            content = source.read(item)
            if item.filename == "data":
                data = json.loads(content)
                data["policy_class"][":serialized:"] = base64.b64encode(pickled).decode()
                content = json.dumps(data).encode()
            target.writestr(item, content)
    assert moved_classes(saved) == {}  # today's path needs nothing
    assert moved_classes(old) == {"policy_class": AsymmetricActorCriticPolicy}
    loaded = PPO.load(old, device="cpu", custom_objects=moved_classes(old))
    assert type(loaded.policy) is AsymmetricActorCriticPolicy
    actions, _ = loaded.predict(observations, deterministic=True)
    np.testing.assert_array_equal(actions, expected)
