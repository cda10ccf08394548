"""One place per disturbance family (issue 23, item 3): a family declared once, in its own
module, is known to the scenario files, the distributions and the env.

The family here is made up by this test alone (a constant sideways force on the torso) and
registered only while a test needs it: it loads from a scenario file with the schema's named
errors, is drawn from a distribution with its magnitude scaled (and vanishes at a factor of
0, as it declares), and acts on the simulated robot in an env episode, without a line of
the project changed for it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
import pytest
from pydantic import Field

from envs.distribution import DisturbanceDistribution
from envs.disturbances import Disturbance, Family, FamilyConfig, register, unregister
from envs.robot import TORSO_BODY
from envs.scenarios import Scenario, load_suite
from envs.walk_env import BipedWalkEnv
from estimation.config import ConfigError


class SteadyPushConfig(FamilyConfig):
    """A constant force toward +y (left) on a body, the whole episode."""

    family: Literal["steady_push"] = "steady_push"
    force_n: float = Field(ge=0.0, description="N; force magnitude")
    body: str = TORSO_BODY


class SteadyPush(Disturbance):
    """Holds its force in ``xfrc_applied`` at every tick (only its own part: it composes)."""

    family = "steady_push"

    def __init__(self, config: SteadyPushConfig) -> None:
        self.config = config
        self.body_id = -1
        self.applied_n = 0.0

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        self.body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.config.body)
        self.applied_n = 0.0

    def before_substeps(self, data: mujoco.MjData, t: float) -> None:
        data.xfrc_applied[self.body_id, 1] += self.config.force_n - self.applied_n
        self.applied_n = self.config.force_n

    def describe(self) -> str:
        return f"steady push {self.config.force_n:g} N on {self.config.body}"


STEADY_PUSH = Family(
    name="steady_push",
    config=SteadyPushConfig,
    build=lambda config, rng: SteadyPush(config),
    magnitudes=("force_n",),
    vanishing=True,
    kind="single",
)


@pytest.fixture
def steady_push() -> Iterator[Family[SteadyPushConfig]]:
    """The made-up family, registered for one test."""
    register(STEADY_PUSH)
    try:
        yield STEADY_PUSH
    finally:
        unregister(STEADY_PUSH.name)


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_a_new_family_loads_from_a_scenario_file(
    tmp_path: Path, steady_push: Family[SteadyPushConfig]
) -> None:
    entry = "      - family: steady_push\n        force_n: 40.0\n"
    path = _write(
        tmp_path / "s.yaml", f"name: s\nscenarios:\n  - name: lean\n    families:\n{entry}"
    )
    (scenario,) = load_suite(path).scenarios
    assert scenario.families == [SteadyPushConfig(force_n=40.0)]
    assert load_suite(path).to_dict()["scenarios"][0]["families"] == [
        {"family": "steady_push", "force_n": 40.0, "body": TORSO_BODY}
    ]
    typo = _write(tmp_path / "t.yaml", path.read_text().replace("force_n", "force"))
    with pytest.raises(ConfigError, match=r"t\.yaml.*families\.0\.steady_push\.force"):
        load_suite(typo)
    twice = [{"family": "steady_push", "force_n": 1.0}] * 2
    with pytest.raises(ConfigError, match="'steady_push' given 2 times"):  # kind="single"
        Scenario.from_mapping({"name": "x", "families": twice})
    with pytest.raises(ConfigError, match=r"expected tags: .*'steady_push'"):
        Scenario.from_mapping({"name": "x", "families": [{"family": "steady_pull"}]})


def test_an_unregistered_family_is_unknown_again() -> None:
    with pytest.raises(ConfigError, match="'steady_push' found using 'family' does not match"):
        Scenario.from_mapping({"name": "x", "families": [{"family": "steady_push", "force_n": 1}]})


def _distribution(tmp_path: Path, scale: tuple[float, float]) -> Path:
    return _write(
        tmp_path / f"lean_{scale[0]:g}.yaml",
        f"name: lean\nentries:\n  - scale: [{scale[0]}, {scale[1]}]\n    scenario:\n"
        "      name: lean\n      families:\n        - family: steady_push\n"
        "          force_n: 40.0\n        - family: push\n          force_n: 30.0\n"
        "          duration_s: 0.1\n",
    )


def test_a_new_family_is_drawn_with_its_magnitude_scaled(
    tmp_path: Path, steady_push: Family[SteadyPushConfig]
) -> None:
    half = DisturbanceDistribution.load(_distribution(tmp_path, (0.5, 0.5)))
    scenario, factor = half.draw(np.random.default_rng(3))
    assert factor == 0.5
    steady, push = scenario.families
    assert steady == SteadyPushConfig(force_n=20.0)
    assert push.to_dict()["force_n"] == 15.0  # the shipped families scale alongside
    none = DisturbanceDistribution.load(_distribution(tmp_path, (0.0, 0.0)))
    scenario, factor = none.draw(np.random.default_rng(3))
    assert factor == 0.0
    assert [f.family for f in scenario.families] == ["push"]  # vanishing=True: absent at 0


def test_a_new_family_acts_in_an_env_episode(
    short_configs: Path, tmp_path: Path, steady_push: Family[SteadyPushConfig]
) -> None:
    file = _distribution(tmp_path, (0.5, 0.5))
    env = BipedWalkEnv(config_dir=str(short_configs), mode="hybrid", disturbances=str(file))
    zero = np.zeros(env.action_space.shape, np.float32)
    _, info = env.reset(seed=5)
    assert info["scale"] == 0.5
    assert "steady push 20 N on torso" in info["description"]
    torso = mujoco.mj_name2id(env.controller.model, mujoco.mjtObj.mjOBJ_BODY, TORSO_BODY)
    lateral = []
    for _ in range(30):  # before the push's earliest start (2 s): the steady force alone
        env.step(zero)
        np.testing.assert_array_equal(env.controller.data.xfrc_applied[torso], [0, 20, 0, 0, 0, 0])
    lateral.append(float(env.controller.data.xpos[torso, 1]))
    env.reset(options={"scenario": Scenario(name="flat"), "seed": info["episode_seed"]})
    for _ in range(30):
        env.step(zero)
    lateral.append(float(env.controller.data.xpos[torso, 1]))
    # the same seed's walk without it (the episode's own draws are the same: each family
    # draws from a child stream): 20 N for 0.3 s moved the torso ~5 mm toward +y
    assert lateral[0] - lateral[1] > 1e-3


def test_a_family_declaration_names_what_is_wrong(
    steady_push: Family[SteadyPushConfig],
) -> None:
    with pytest.raises(ValueError, match="registered already"):
        register(STEADY_PUSH)
    build = STEADY_PUSH.build
    with pytest.raises(ValueError, match=r'family: Literal\["lean"\] = "lean"'):
        Family(name="lean", config=SteadyPushConfig, build=build, magnitudes=())
    with pytest.raises(ValueError, match=r"no fields \['force'\]"):
        Family(name="steady_push", config=SteadyPushConfig, build=build, magnitudes=("force",))
