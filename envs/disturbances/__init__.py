"""Disturbances of the walk, the paper's list (SPEC intro), as small composable objects.

The paper names four reasons a programmed walk goes wrong: the trajectory planner uses a
simplified dynamics model, unmodelled external forces act, the support surface is shaped
unlike the model, and the drives have limited dynamic accuracy; its double-support corrector
exists because a landing is never exact (SPEC D). Each becomes a family here, one module of
this package per family, plus the sensors failing (issue 24):

==================  ======================  ==============================================
family              module                  how it acts
==================  ======================  ==============================================
``mass_errors``     ``mass_errors.py``      torso mass / CoM / inertia edited in the
                                            ``MjSpec`` before compile (plan, IK nominal)
``push``            ``push.py``             force on the torso CoM through
                                            ``data.xfrc_applied`` during given ticks
``drive_errors``    ``drive_errors.py``     ``RobotConfig`` overrides (servo lag, kp)
``landing_errors``  ``landing_errors.py``   6-D offset added to a swing foot's commanded
                                            pose, unknown to the plan and the corrector
``tiles``,          ``tiles.py``,           geoms / hfield added to the world body (what
``heightfield``     ``heightfield.py``      the two share: ``terrain.py``)
``sensor_fault``    ``sensor_fault.py``     raw codes changed before the estimators
                                            (a stuck, saturated or drifting channel)
==================  ======================  ==============================================

A family is declared once, in its module: the parameter class (a
:class:`~envs.disturbances.family.FamilyConfig`, validated on load), the episode's
:class:`Disturbance`, and at the end ``FAMILY = Family(...)`` (``family.py``): its name,
how it is built, which parameters a distribution's magnitude factor scales, whether a
factor of 0 means none, and how often a scenario may list it. Importing this package
registers the ``FAMILY`` of every module in it; the scenario schema (``envs/scenarios.py``)
and the distributions (``envs/distribution.py``) read the registry. A new family is one new
module here plus the scenario file(s) that use it (``configs/scenarios/README.md``).

Life cycle of one episode (the controller loop drives it; every hook is a no-op where the
family has nothing to do)::

    rng = np.random.default_rng(seed)
    disturbance = build_disturbance(scenario, rng)          # envs.scenarios
    real_cfg = apply_robot_overrides(robot_cfg, disturbance.robot_overrides())
    spec = build_spec(real_cfg)                             # envs.robot
    disturbance.apply_to_spec(spec, rng)                    # terrain, mass errors
    model = spec.compile(); data = mujoco.MjData(model)
    controller: nominal robot_cfg and nominal model (plan, IK, CoM mapping, feed-forward)
    controller.reset(data, rng)                             # mj_resetData: before the next
    disturbance.reset(model, data, rng)                     # ids by name; pushes, landings
    each control tick at plan time t, with the plan sample s:
        disturbance.before_substeps(data, t)                # pushes set/clear xfrc_applied
        commanded foot poses += disturbance.foot_offset(s)  # (2, 6), world frame
        ... physics substeps ...

(``envs.episode.build_controller`` is this sequence, with the ``envs.controller.Controller``
of the episode's mode.)

Randomness comes only from the generator handed down: the same seed gives the same terrain,
pushes, landing errors and drive values, bit for bit. :class:`CompositeDisturbance` gives each
part its own child stream (``Generator.spawn``), so one family's draws do not shift another's.
Truth for grading (never for the controller): :meth:`Disturbance.ground_height` and
:meth:`Disturbance.ground_normal` (flat floor at z = 0 unless a terrain family is present).
"""

from __future__ import annotations

import importlib
import pkgutil

from envs.disturbances.base import (
    KP_SCALE_FIELD,
    SERVO_LAG_FIELD,
    CompositeDisturbance,
    Disturbance,
    PushEvent,
    apply_robot_overrides,
)
from envs.disturbances.family import (
    Family,
    FamilyConfig,
    FamilyEntry,
    FamilyKind,
    family_named,
    family_of,
    register,
    registered,
    unregister,
)

__all__ = [
    "KP_SCALE_FIELD",
    "SERVO_LAG_FIELD",
    "CompositeDisturbance",
    "Disturbance",
    "Family",
    "FamilyConfig",
    "FamilyEntry",
    "FamilyKind",
    "PushEvent",
    "apply_robot_overrides",
    "family_named",
    "family_of",
    "register",
    "registered",
    "unregister",
]


def _register_family_modules() -> None:
    """Import every module of this package and register the ``FAMILY`` each one declares.

    Modules in name order (the registry's order: known families are listed in it); the
    shared ones (``base``, ``family``, ``terrain``) declare none.
    """
    for module_info in sorted(pkgutil.iter_modules(__path__), key=lambda info: info.name):
        module = importlib.import_module(f"{__name__}.{module_info.name}")
        family = getattr(module, "FAMILY", None)
        if isinstance(family, Family):
            register(family)


_register_family_modules()  # last: the family modules import the names above
