"""The tilt table's and the lateral push's lift-off as static equilibria of the two-rigid-body
model (sim.modes): an independent check of the scenarios' ramp readings (docs/model.md,
"Static lift-off, two ways").

The scenarios read their thresholds off one slow ramp of the PyBullet multibody. Here the same
lift, held by the same stick anchors, is brought through a sequence of static equilibria of
`TwoBodyForces` (base and stack as rigid bodies on the force elements: no joint, solver, time
step, damping or ramp rate), each from the last, until the high-side (+Y) wheels' summed load
reaches zero:

- equilibrium: Powell's hybrid method (scipy.optimize.root) on the twelve displacements, with
  the Jacobian by central differences; where it stalls at a kink (a wheel leaving the road, a
  tyre anchor reaching mu N), Levenberg-Marquardt from the same start;
- the march: a secant step on the high-side load towards its zero, at most `max_step`, halved
  where no equilibrium is found (past lift-off the compliant lift has none: it rolls over);
- the threshold: the secant zero of the last two equilibria, once their spacing is below `tol`.

The road friction is ADAMS's law, which is zero at zero slip, so a static roller carries no
tangential force; the tyres' stick anchors carry theirs up to mu N.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from sim import iso16368
from sim.model import LiftModel
from sim.modes import TwoBodyForces, rigid_bodies

RESIDUAL_N = 1e-3  # an equilibrium: every generalised force below this (N, N m)
HIGH_SIDE = (0, 2)  # fl, rl: the +Y wheels


@dataclass(frozen=True)
class StaticLiftOff:
    threshold: float  # deg (tilt) or N (lateral)
    equilibria: int  # static solves that converged
    last_high_side_load_N: float  # at the last equilibrium before the secant zero


class _March:
    def __init__(self, forces: TwoBodyForces):
        self.forces = forces
        self.q = np.zeros(12)
        self.solved = 0

    def equilibrium(self) -> np.ndarray | None:
        f = self.forces
        eye = np.eye(12) * 1e-6

        def jac(q: np.ndarray) -> np.ndarray:
            return np.column_stack([(f(q + eye[j]) - f(q - eye[j])) / 2e-6 for j in range(12)])

        sol = optimize.root(f, self.q, jac=jac, method="hybr", options={"xtol": 1e-12})
        if not sol.success:
            sol = optimize.root(
                f,
                self.q,
                jac=jac,
                method="lm",
                options={"xtol": 1e-14, "ftol": 1e-14, "maxiter": 100},
            )
        if not np.all(np.isfinite(sol.x)) or np.max(np.abs(f(sol.x))) > RESIDUAL_N:
            return None
        self.solved += 1
        return np.asarray(sol.x)

    def high_side_N(self, q: np.ndarray) -> float:
        loads = self.forces.wheel_normal_N(q)
        return float(sum(loads[i] for i in HIGH_SIDE))

    def lift_off(
        self, set_load: Callable[[float], None], start: float, max_step: float, tol: float
    ) -> StaticLiftOff:
        """March the load `set_load(x)` sets from `start` to the high-side wheels' lift-off."""
        points: list[tuple[float, float]] = []
        x, step = start, max_step
        while True:
            set_load(x)
            q = self.equilibrium()
            load = self.high_side_N(q) if q is not None else -1.0
            if q is not None and load > 0.0:
                self.q = q
                points.append((x, load))
            elif not points:
                raise ValueError(f"no equilibrium with the high-side wheels down at {start:g}")
            else:
                step = 0.5 * (x - points[-1][0])  # past lift-off: back off
                if step < tol:
                    break
                x = points[-1][0] + step
                continue
            if len(points) >= 2:
                (x0, l0), (x1, l1) = points[-2], points[-1]
                zero = x1 - l1 * (x1 - x0) / (l1 - l0) if l1 != l0 else x1 + max_step
                if abs(zero - x1) < tol:
                    break
                x = x1 + min(max(zero - x1, tol), max_step)
            else:
                x = x + step
        if len(points) < 2:
            raise ValueError(f"lift-off within {tol:g} of the first equilibrium at {start:g}")
        (x0, l0), (x1, l1) = points[-2], points[-1]
        threshold = x1 - l1 * (x1 - x0) / (l1 - l0) if l1 != l0 else x1
        return StaticLiftOff(threshold, self.solved, l1)


def _forces(model: LiftModel) -> TwoBodyForces:
    base, stack = rigid_bodies(model)
    return TwoBodyForces(model, base, stack)


def tilt_lift_off_deg(model: LiftModel, tol_deg: float = 1e-3) -> StaticLiftOff:
    """The road angle about X (gravity turned the other way, as sim.scenarios.tilt turns it) at
    which the settled, tyre-held lift's +Y wheels unload."""
    forces = _forces(model)
    g = model.params.gravity
    rigid = iso16368.slope_overturning_deg(model.params, model.platform_height())

    def tilt(angle_deg: float) -> None:
        a = math.radians(angle_deg)
        forces.g = np.array([0.0, -g * math.sin(a), -g * math.cos(a)])

    return _March(forces).lift_off(tilt, 0.6 * rigid, 0.1 * rigid, tol_deg)


def lateral_lift_off_n(
    model: LiftModel, point_on_platform_m: tuple[float, float, float], tol_n: float = 0.1
) -> StaticLiftOff:
    """The horizontal -Y force at a platform-fixed point (as sim.scenarios.lateral pushes) at
    which the settled, tyre-held lift's +Y wheels unload."""
    forces = _forces(model)
    plat = model.platform_state()
    at, _ = plat.point(point_on_platform_m)
    forces.push_at = forces.stack_point(np.array(at))
    total_weight = model.params.gravity * sum(p["mass_kg"] for p in model.params.parts.values())
    start = 0.02 * total_weight  # ~280 N: well inside the stable range

    def push(force_n: float) -> None:
        forces.push = np.array([0.0, -force_n, 0.0])

    return _March(forces).lift_off(push, start, 0.005 * total_weight, tol_n)
