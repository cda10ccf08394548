"""Every place a foot wrench changes its point, against the contact solver's own wrench.

The sensing stage (``Estimates.wrench_world``, what D3-D8 and the Kajita stabiliser act on)
and the graders (``envs.grading.sole_wrenches_world``) carry each foot's wrench from the
sensor centre down to the sole centre: ``M_sole = R M_sensor + (R o) × F`` (SPEC F4 with the
pole at the sole centre, ``estimation.fts.wrench_about_sole``). With the sensor 6 cm above
the sole, a lever of the wrong sign is off by 2 × 0.06 m × the shear: these tests load the
feet with shear and would fail with it.
"""

from __future__ import annotations

import numpy as np
import pytest

from envs import robot
from envs.controller import Controller
from envs.episode import RunConfig, build_controller
from envs.gait import GaitConfig
from envs.grading import sole_wrenches_world
from envs.sensing import SensingConfig
from estimation.fts import wrench_about_sole

STANDING = GaitConfig.from_mapping({"settle_time": 4.0, "n_steps": 2})
SPREAD_M = 0.01  # each foot pushed 1 cm outwards: the feet shear against each other


@pytest.fixture(scope="module")
def sheared() -> Controller:
    """The standing robot, ideal sensors, feet pushed apart (the shear then creeps down
    slowly: the contact's tangential force is partly viscous)."""
    run = RunConfig(gait=STANDING, sensing=SensingConfig(ideal=True))
    controller, _, _ = build_controller(run, "open-loop", seed=3)
    spread = np.zeros((2, 6))
    spread[0, 1], spread[1, 1] = SPREAD_M, -SPREAD_M  # left foot +y, right foot -y
    for _ in range(15):  # the step response of the spread rings out in ~0.12 s
        controller.tick(foot_correction=spread)
    controller.spread = spread  # type: ignore[attr-defined]
    return controller


def _lever_term(controller: Controller, wrench_world: np.ndarray) -> float:
    """|(R o) × F| summed over the feet: what a reversed lever would get wrong, twice."""
    offsets = robot.sensor_offsets(controller.model, controller.ids)
    truth = controller.truth()
    return float(
        sum(
            np.linalg.norm(np.cross(truth.foot_rot[j] @ offsets[j], wrench_world[j, :3]))
            for j in range(2)
        )
    )


def test_sensing_stage_sole_moments_match_the_contact_solver(sheared: Controller) -> None:
    """Estimated world wrenches about each sole centre vs the solver's, same instant.

    The estimate of tick k is made from the sensors of tick k-1, so it is compared with
    the solver's wrench at the end of tick k-1 (standing, the shear creeping by ~1 N a
    tick, which the F1 filter's lag follows within ~2 N). The FTS sits above the 0.5 kg
    sole plate: the ground carries its weight too (added back), the lever of its CoM stays
    in the moment tolerance (0.5 N·m)."""
    controller = sheared
    model, data, ids = controller.model, controller.data, controller.ids
    sole_weight = float(model.body_mass[ids.sole_bodies[0]]) * 9.81
    for _ in range(10):
        true_world = robot.contact_wrenches(model, data, ids, about="sole_centre", frame="world")
        result = controller.tick(foot_correction=controller.spread)  # type: ignore[attr-defined]
        estimated = result.estimates.wrench_world.copy()
        estimated[:, 2] += sole_weight
        assert abs(true_world[0, 1]) > 25.0  # the feet really are sheared sideways
        np.testing.assert_allclose(estimated[:, :3], true_world[:, :3], atol=3.0)
        np.testing.assert_allclose(estimated[:, 3:], true_world[:, 3:], atol=0.5)
    # a reversed lever would be off by twice this, far outside the tolerance
    assert 2.0 * _lever_term(controller, true_world) > 5.0


def test_sensing_stage_float_path_is_f4_about_the_sole(sheared: Controller) -> None:
    """The sensing stage's inline frame change = ``wrench_about_sole`` of its own inputs."""
    result = sheared.tick(foot_correction=sheared.spread)  # type: ignore[attr-defined]
    est = result.estimates
    offsets = robot.sensor_offsets(sheared.model, sheared.ids)
    for j in range(2):
        expected = wrench_about_sole(est.sole_rot[j], est.feet[j].wrench, offsets[j])
        np.testing.assert_allclose(est.wrench_world[j], expected, rtol=1e-12, atol=1e-9)


def test_grader_sole_wrenches_are_the_solvers_about_the_sole_centre(sheared: Controller) -> None:
    """The graders' shift (quality meter, reward) vs the solver asked for the sole centre."""
    result = sheared.tick(foot_correction=sheared.spread)  # type: ignore[attr-defined]
    model, data, ids = sheared.model, sheared.data, sheared.ids
    offsets = robot.sensor_offsets(model, ids)
    graded = sole_wrenches_world(result.truth, offsets)
    solver = robot.contact_wrenches(model, data, ids, about="sole_centre", frame="world")
    np.testing.assert_allclose(graded, solver, rtol=1e-9, atol=1e-9)
    assert abs(graded[0, 1]) > 25.0
