"""Simulating a measured test with the full model: settle once, replay from the settled state.

`ResponseSimulator` builds the curb or pothole test of sim.validation once (assembly, settling,
travel speed), saves the PyBullet state, and replays the response from it for every candidate
model: candidate effects that leave the static equilibrium alone (all those of
sim.loop.effects except a mass offset) then cost one response, not one settle plus a response.
Parameter changes (recalibration, mass offset) need a new simulator: `SimulatorCache` keeps
them by parameter hash.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim import analysis
from sim.assembly import settle
from sim.limits import RESPONSE_TESTS, InputError
from sim.loop.elements import ExternalTorqueProbe
from sim.model import LiftModel, ModelEffect, Record
from sim.params import LiftParams
from sim.validation import build_test

ACCEL_COLUMNS = ("accel_x_m_per_s2", "accel_y_m_per_s2", "accel_z_m_per_s2")
# The fitted model's settle runs until the kinetic energy is below this, not sim.assembly's 1e-4 J.
# At 1e-4 J the settled state, and with it the response, depends on the parameters in jumps (the
# settle stops at another 0.1 s check, the platform height takes another adjustment): trapped air
# seed 5, session 10, the model's time-step error at two points 1 % apart in the wheel stiffness
# differed by 0.021 m/s^2 rms (0.0012 between points 3 % apart elsewhere), its platform heights
# by 0.06 mm, and the final fit, its step correction moved to the first of them, ended at a
# fitted-block SSE of 2457 where 894 was reachable. At 1e-6 J the same points differ by 0.0018
# (1e-7 J alike), and the platform height is within 0.001 mm; a settle costs 0.2 s more at the
# 1 ms step and 0.4 s more at the half step (0.5 and 1.0 s before).
FIT_SETTLE_KE_TOL_J = 1e-6


@dataclass
class SimulatedResponse:
    """Platform accelerometer specific force at the model's step (sensor axes = platform axes)."""

    t_s: np.ndarray
    accel_m_per_s2: np.ndarray  # (N, 3)
    success: bool
    message: str
    wall_s: float


def zero_velocities(model: LiftModel) -> None:
    p = model.p
    p.resetBaseVelocity(model.base_id, (0, 0, 0), (0, 0, 0))
    p.resetBaseVelocity(model.scissor_id, (0, 0, 0), (0, 0, 0))
    for j in range(p.getNumJoints(model.scissor_id)):
        p.resetJointState(model.scissor_id, j, p.getJointState(model.scissor_id, j)[0], 0.0)


TILT_PROBE_TORQUE_N_M = 4000.0  # tilts the stack by a few mrad: linear (tests/sim/loop)


class ResponseSimulator:
    """One settled test (curb or pothole) that can be replayed with different effects."""

    def __init__(
        self,
        test: str,
        params: LiftParams,
        speed_m_per_s: float = 0.29,
        time_step_s: float = 1e-3,
        duration_s: float = 6.0,
        settle_ke_tol_j: float = 1e-4,
        tilt_stiffness_N_m_per_rad: float | None = None,
    ):
        """`tilt_stiffness_N_m_per_rad`: what `tilt_stiffness()` measured on an identical build
        (same test, parameters, speed and step), so it is not probed again."""
        if test not in RESPONSE_TESTS:
            raise InputError("test", test, "curb or pothole")
        self.test, self.params, self.duration_s = test, params, duration_s
        self.time_step_s = time_step_s
        self.model = build_test(
            test, params, speed_m_per_s, time_step_s, settle_ke_tol_j=settle_ke_tol_j
        )
        self._state = self.model.p.saveState()
        self._piston = self.model.piston
        self._stick = list(getattr(self.model, "stick_anchor", []))  # Python-side contact state
        self._drive = None if self.model.drive is None else dataclasses.replace(self.model.drive)
        self.runs = 0
        self._tilt_stiffness: dict[float, float] = {}  # N m/rad by probe torque, N m
        if tilt_stiffness_N_m_per_rad is not None:
            self._tilt_stiffness[TILT_PROBE_TORQUE_N_M] = tilt_stiffness_N_m_per_rad

    @property
    def measured_tilt_stiffness(self) -> float | None:
        """The tilt stiffness at the default probe torque once probed (or handed in), N m/rad;
        None before."""
        return self._tilt_stiffness.get(TILT_PROBE_TORQUE_N_M)

    def run(self, effects: Sequence[ModelEffect] = ()) -> SimulatedResponse:
        started = time.perf_counter()
        model = self.model
        self._restore()
        model.effects = tuple(effects)
        model.record = Record()
        steps = int(round(self.duration_s / self.time_step_s))
        check_every = max(1, int(round(0.1 / self.time_step_s)))
        message = "ok"
        for i in range(steps):
            model.step()
            if i % check_every == 0:
                height = model.platform_height()
                if not math.isfinite(height) or height < 0.5:
                    message = "simulation diverged or collapsed"
                    break
        series = model.record.arrays()
        model.effects = ()
        model.record = None
        self.runs += 1
        t = series["t_s"]
        vel = np.column_stack([series["sensor_vx"], series["sensor_vy"], series["sensor_vz"]])
        quat = np.column_stack([series["qx"], series["qy"], series["qz"], series["qw"]])
        ok = message == "ok" and bool(np.all(np.isfinite(vel)))
        accel = (
            analysis.accelerometer(t, vel, quat, np.array(model.gravity))
            if ok
            else np.zeros((len(t), 3))
        )
        return SimulatedResponse(
            t, accel, ok, message if ok else "simulation diverged", time.perf_counter() - started
        )

    def _restore(self) -> None:
        model = self.model
        model.p.restoreState(stateId=self._state)
        model.t, model.piston, model.piston_rate = 0.0, self._piston, 0.0
        if self._stick:
            model.stick_anchor = list(self._stick)
        model.drive = None if self._drive is None else dataclasses.replace(self._drive)

    def tilt_stiffness(self, torque_N_m: float = TILT_PROBE_TORQUE_N_M) -> float:
        """Static stiffness of the stack's tilt relative to the chassis, N m/rad: apply a torque
        pair of +-torque_N_m from the settled state, settle, and difference the tilts (probed
        once per torque)."""
        if torque_N_m not in self._tilt_stiffness:
            tilts = []
            for sign in (1.0, -1.0):
                probe = ExternalTorqueProbe(sign * torque_N_m)
                model = self.model
                self._restore()
                zero_velocities(model)
                model.effects = (probe,)
                settle(model, 1.5, ke_tol_j=1e-5)
                model.effects = ()
                tilts.append(probe.tilts_rad[-1])
            self._tilt_stiffness[torque_N_m] = 2 * torque_N_m / (tilts[0] - tilts[1])
        return self._tilt_stiffness[torque_N_m]

    def close(self) -> None:
        self.model.p.removeState(self._state)
        self.model.close()


class SimulatorCache:
    """Settled simulators by parameter hash (a recalibration revisits a handful of sets), the
    `size` most recently used kept; a rebuilt simulator is the same settled state (the build is
    deterministic), and the tilt stiffness it measured is kept past its eviction."""

    def __init__(
        self,
        test: str,
        speed_m_per_s: float,
        time_step_s: float,
        duration_s: float,
        settle_ke_tol_j: float = FIT_SETTLE_KE_TOL_J,
        size: int = 6,
    ):
        self.test, self.speed, self.dt, self.duration = test, speed_m_per_s, time_step_s, duration_s
        self.settle_ke_tol_j = settle_ke_tol_j
        self.size = size
        self._sims: dict[str, ResponseSimulator] = {}
        self._tilt: dict[str, float] = {}  # tilt stiffness by parameter hash, N m/rad
        self.settles = 0

    def get(self, params: LiftParams) -> ResponseSimulator:
        sim = self._sims.pop(params.hash, None)
        if sim is None:
            if len(self._sims) >= self.size:  # keep memory bounded: drop the least recently used
                self._evict(next(iter(self._sims)))
            sim = ResponseSimulator(
                self.test, params, self.speed, self.dt, self.duration, self.settle_ke_tol_j,
                tilt_stiffness_N_m_per_rad=self._tilt.get(params.hash),
            )  # fmt: skip
            self.settles += 1
        self._sims[params.hash] = sim  # (re)inserted last: the most recently used
        return sim

    def _evict(self, key: str) -> None:
        sim = self._sims.pop(key)
        if sim.measured_tilt_stiffness is not None:
            self._tilt[key] = sim.measured_tilt_stiffness
        sim.close()

    def close(self) -> None:
        for sim in self._sims.values():
            sim.close()
        self._sims.clear()
