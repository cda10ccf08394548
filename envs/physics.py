"""The physics stage of a control tick: servo targets in, substeps, sensor means and truth out.

:class:`PhysicsStage` owns the simulated robot's ``MjData`` for an episode:

- :meth:`PhysicsStage.actuate`: position-servo targets from the joint targets, led by the
  servos' own ``kv/kp`` times the target velocity and offset by the feed-forward torque
  over the *nominal* ``kp`` (the controller does not know a gain error);
- :meth:`PhysicsStage.step`: ``control_substeps`` physics steps, keeping the tick mean of
  MuJoCo's sensor vector (what the hardware's anti-aliasing front end delivers);
- :meth:`PhysicsStage.truth`: simulator truth for grading (``envs/truth.py``), never an
  observation;
- :attr:`PhysicsStage.diverged`: whether MuJoCo has found the simulation diverged since the
  episode's reset (below).

Divergence. Each ``mj_step`` checks the state with MuJoCo's own tests: ``mj_checkPos`` and
``mj_checkVel`` before the forward pass, ``mj_checkAcc`` after it, each flagging a NaN, an inf
or a magnitude above ``mjMAXVAL`` (1e10) in ``qpos``, ``qvel`` or ``qacc``. On a bad value
MuJoCo raises the warning (``mjWARN_BADQPOS``, ``mjWARN_BADQVEL``, ``mjWARN_BADQACC``) and,
unless the model disables ``autoreset``, resets the data to the model's defaults and steps
on from there: the state then looks sound (finite, the robot back at ``qpos0``) and only the
warning's counter (``data.warning[w].number``, which the reset keeps) tells. With
``autoreset`` disabled the bad state stays and the counters rise at each check.
:attr:`diverged` reads the three counters, zero after ``mj_resetData``, so it is sticky for
the episode and costs three integer reads per tick (the counters' structs are held from
:meth:`reset`).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from envs import kernels, robot
from envs.kernels.layouts import TRUTH
from envs.kernels.physics import servo_targets, truth_gather
from envs.truth import ContactWrenches, TruthRecord

FloatArray = NDArray[np.float64]
# the compiled truth buffer, field by field (looked up once: the unpacking is per tick)
_TRUTH = {name: field.span for name, field in TRUTH.fields.items()}

# MuJoCo's warnings of a diverged state (module docstring), by the name reports give them
DIVERGENCE_WARNINGS: dict[str, mujoco.mjtWarning] = {
    "bad_qpos": mujoco.mjtWarning.mjWARN_BADQPOS,
    "bad_qvel": mujoco.mjtWarning.mjWARN_BADQVEL,
    "bad_qacc": mujoco.mjtWarning.mjWARN_BADQACC,
}


class PhysicsStage:
    """Actuation, substeps and truth of the simulated robot (module docstring).

    Parameters
    ----------
    model : the simulated robot (disturbances compiled in).
    robot_cfg : the nominal configuration: its servo gains are what the controller believes.
    tick_dt : the control period (s), ``control_substeps`` physics steps.
    """

    def __init__(self, model: mujoco.MjModel, robot_cfg: robot.RobotConfig, tick_dt: float) -> None:
        self.model = model
        self.ids = robot.RobotIds.from_model(model)
        self.cfg = robot_cfg.controller
        self.tick_dt = tick_dt
        servo = robot_cfg.servo
        self.kp_nominal = np.array(
            [[servo.kp.get(j) for j in robot.LEG_JOINTS] for _ in robot.SIDES]
        )
        kv_nominal = np.array([[servo.kv.get(j) for j in robot.LEG_JOINTS] for _ in robot.SIDES])
        self._lead = (kv_nominal / self.kp_nominal).ravel()  # kv / kp, s
        self._kp_flat = self.kp_nominal.ravel()
        # the compiled paths' index arrays (envs.kernels.physics)
        self._actuators = np.ascontiguousarray(self.ids.actuator_ids.ravel(), dtype=np.int64)
        self._sole_sites = np.ascontiguousarray(self.ids.sole_centre_sites, dtype=np.int64)
        self._fts_index = np.ascontiguousarray(self.ids.fts_index, dtype=np.int64)
        self.sensor_mean = np.zeros(model.nsensordata)
        self._data: mujoco.MjData | None = None
        self._previous_q: FloatArray | None = None
        self._divergence_counters: tuple[mujoco.MjWarningStat, ...] = ()

    @property
    def data(self) -> mujoco.MjData:
        if self._data is None:
            raise RuntimeError("PhysicsStage.reset(data) must be called before stepping")
        return self._data

    def reset(self, data: mujoco.MjData) -> None:
        """A new episode on ``data`` (reset to the model's defaults here)."""
        mujoco.mj_resetData(self.model, data)
        self._data = data
        self._previous_q = None
        self.sensor_mean[:] = 0.0
        self._divergence_counters = _live_counters(data)

    def __getstate__(self) -> dict[str, Any]:
        # the counters are views into this stage's MjData: a copy (``copy.deepcopy`` of a
        # controller, foot calibration's replays) or an unpickled stage reads its own data's
        state = self.__dict__.copy()
        state["_divergence_counters"] = ()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self._data is not None:
            self._divergence_counters = _live_counters(self._data)

    @property
    def diverged(self) -> bool:
        """Whether MuJoCo has flagged the state as diverged (a bad ``qpos``, ``qvel`` or
        ``qacc``) in any physics step since :meth:`reset`, the settling included (module
        docstring). Reads the warning counters: the auto-reset that follows a bad value
        does not clear them."""
        if not self._divergence_counters:
            raise RuntimeError("PhysicsStage.reset(data) must be called before stepping")
        qpos, qvel, qacc = self._divergence_counters
        return bool(qpos.number or qvel.number or qacc.number)

    def divergence_warnings(self) -> dict[str, int]:
        """How many times MuJoCo has raised each divergence warning since :meth:`reset`
        (``bad_qpos``, ``bad_qvel``, ``bad_qacc``; 0 for a sound episode)."""
        data = self.data
        return {name: int(data.warning[int(w)].number) for name, w in DIVERGENCE_WARNINGS.items()}

    def actuate(self, q: FloatArray, torque: FloatArray | None = None) -> None:
        """Position-servo targets (the drives' lag and gain error live in the actuators).

        With ``velocity_feedforward`` the target is led by ``(kv/kp) q̇*`` (q̇* the backward
        difference of the joint targets), so the servo force is ``kp (q* − q) + kv (q̇* − q̇)``:
        MuJoCo's position actuator damps the absolute joint velocity, which would otherwise
        make a well-damped servo lag a moving target by kv/kp seconds.
        """
        flat = q.ravel()
        if kernels.enabled() and torque is not None and self._previous_q is not None:
            # the same targets compiled (envs.kernels.physics.servo_targets, same bits)
            servo_targets(
                q, torque, self._kp_flat, self._lead, self._previous_q,
                self.cfg.velocity_feedforward, self.tick_dt, self.data.ctrl, self._actuators,
            )  # fmt: skip
            return
        offset = 0.0 if torque is None else torque.ravel() / self._kp_flat
        if self._previous_q is None:
            self._previous_q = flat.copy()
        target = flat
        if self.cfg.velocity_feedforward:
            target = flat + self._lead * (flat - self._previous_q) / self.tick_dt
        self._previous_q = flat.copy()
        self.data.ctrl[self.ids.actuator_ids.ravel()] = target + offset

    def start_drives_on_targets(self) -> None:
        """Drives with lag start at rest on their current targets (at reset)."""
        model, data = self.model, self.data
        for actuator in range(model.nu):
            adr = int(model.actuator_actadr[actuator])
            if adr >= 0:
                data.act[adr] = data.ctrl[actuator]

    def step(self) -> None:
        """``control_substeps`` physics steps; keeps the tick mean of the sensor signals.

        The hardware samples its sensors once per tick behind analog anti-aliasing filters;
        the tick mean stands for them (a single 1 kHz sample would alias the contact and
        servo vibration into the 100 Hz codes, and into R_n's integration).
        """
        model, data = self.model, self.data
        total = self.sensor_mean
        total[:] = 0.0
        # one view of MjData's sensor buffer (mj_step writes into it in place; each
        # ``data.sensordata`` read builds a new view), and the accumulation in place
        sensordata = data.sensordata
        step, add = mujoco.mj_step, np.add
        for _ in range(self.cfg.control_substeps):
            step(model, data)
            add(total, sensordata, out=total)
        total /= self.cfg.control_substeps

    def sample_sensors_now(self) -> None:
        """Take the sensor vector of the current state as the tick mean (after a reset)."""
        mujoco.mj_forward(self.model, self.data)
        self.sensor_mean[:] = self.data.sensordata

    def truth(self) -> TruthRecord:
        """Simulator truth now (grading only); its contact wrenches are solved when first
        read, which must happen before the next :meth:`step` (``envs/truth.py``)."""
        model, data, ids = self.model, self.data, self.ids
        torso = ids.torso_body
        if kernels.enabled():  # the same copies compiled into one buffer (envs.kernels.physics)
            out = np.empty(TRUTH.size)
            truth_gather(
                data.xpos, data.xmat, data.qvel, data.subtree_com, data.site_xpos,
                data.site_xmat, self.sensor_mean, torso, ids.root_qvel, self._sole_sites,
                self._fts_index, out,
            )  # fmt: skip
            field = _TRUTH
            return TruthRecord(
                time=float(data.time),
                torso_pos=out[field["torso_pos"]],
                torso_rot=out[field["torso_rot"]].reshape(3, 3),
                torso_vel=out[field["torso_vel"]],
                com=out[field["com"]],
                foot_pos=out[field["foot_pos"]].reshape(2, 3),
                foot_rot=out[field["foot_rot"]].reshape(2, 3, 3),
                fts_wrench=out[field["fts_wrench"]].reshape(2, 6),
                _contact=ContactWrenches((model, data, ids)),
            )
        return TruthRecord(
            time=float(data.time),
            torso_pos=data.xpos[torso].copy(),
            torso_rot=data.xmat[torso].reshape(3, 3).copy(),
            torso_vel=data.qvel[ids.root_qvel : ids.root_qvel + 3].copy(),
            com=data.subtree_com[torso].copy(),
            foot_pos=data.site_xpos[ids.sole_centre_sites].copy(),
            foot_rot=data.site_xmat[ids.sole_centre_sites].reshape(2, 3, 3).copy(),
            fts_wrench=-self.sensor_mean[ids.fts_index],  # = robot.fts_true_wrench per foot
            _contact=ContactWrenches((model, data, ids)),
        )


def _live_counters(data: mujoco.MjData) -> tuple[mujoco.MjWarningStat, ...]:
    """The live structs of ``data``'s divergence warnings (their ``number`` is read each
    tick; ``mj_resetData`` zeroes them)."""
    return tuple(data.warning[int(warning)] for warning in DIVERGENCE_WARNINGS.values())
