"""Force elements that candidate effects add to the full model (sim.model.ModelEffect objects).

Each element is called once per step by `LiftModel.step` and adds forces through the
accumulators, or replaces the actuator's force law. They come in two fidelities:

- the *library* forms (smooth: tanh dead zone, tanh Coulomb, second-order gas law), which the
  diagnosis fits;
- the *generator* forms used only by `sim.loop.synth` (hard gap, LuGre friction, Dahl tyre
  hysteresis, exact polytropic gas spring, a stiffening secondary mode), so that a synthetic
  dataset is never fitted by the very law that made it.

The stack's tilt is the platform's pitch relative to the chassis (the scissor keeps the platform
parallel to its base, so this is the rotation the pins and rollers allow); pin and roller effects
act on it as an internal torque pair between platform and chassis, which adds no net force or
moment to the lift.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim.model import Accumulator, BodyState, LiftModel

SMOOTHING = 0.2  # corner rounding of the library's dead zone, in gaps


def tilt_of(base: BodyState, plat: BodyState) -> tuple[float, float]:
    """Platform pitch relative to the chassis (small-angle, rad) and its rate (rad/s)."""
    rb, rp = base.R, plat.R
    r02 = rb[0] * rp[2] + rb[3] * rp[5] + rb[6] * rp[8]
    r20 = rb[2] * rp[0] + rb[5] * rp[3] + rb[8] * rp[6]
    wy = (
        rb[1] * (plat.w[0] - base.w[0])
        + rb[4] * (plat.w[1] - base.w[1])
        + rb[7] * (plat.w[2] - base.w[2])
    )
    return 0.5 * (r02 - r20), wy


def add_tilt_torque(
    base: BodyState, acc_base: Accumulator, acc_plat: Accumulator, torque: float
) -> None:
    """Torque pair about the chassis's Y axis: +torque on the platform, -torque on the chassis."""
    ax, ay, az = base.R[1], base.R[4], base.R[7]
    acc_plat.tx += torque * ax
    acc_plat.ty += torque * ay
    acc_plat.tz += torque * az
    acc_base.tx -= torque * ax
    acc_base.ty -= torque * ay
    acc_base.tz -= torque * az


class Element:
    """Base of every element: no force, actuator law untouched."""

    def apply(
        self,
        model: LiftModel,
        base: BodyState,
        plat: BodyState,
        acc_base: Accumulator,
        acc_plat: Accumulator,
    ) -> None:
        return None

    def actuator_force(
        self, model: LiftModel, stretch_m: float, rate_m_per_s: float, f_nominal: float
    ) -> float:
        return f_nominal


@dataclass
class TiltElement(Element):
    """A torque law on the tilt, measured from its value at the first step (the settled state)."""

    reference_rad: float | None = field(default=None, kw_only=True)

    def torque(self, tilt_rad: float, rate_rad_per_s: float, dt: float) -> float:
        raise NotImplementedError

    def apply(self, model, base, plat, acc_base, acc_plat):  # type: ignore[no-untyped-def]
        tilt, rate = tilt_of(base, plat)
        if self.reference_rad is None:
            self.reference_rad = tilt
        add_tilt_torque(
            base, acc_base, acc_plat, self.torque(tilt - self.reference_rad, rate, model.dt)
        )


@dataclass
class SmoothClearance(TiltElement):
    """Library: free play +-gap in the tilt, a smooth dead zone: the torque k clip(x, -g, g) that
    cancels the linear stiffness inside the gap, with the clip's corners rounded over 0.2 g
    (0.5 k (sqrt((x+g)^2 + e^2) - sqrt((x-g)^2 + e^2)), e = 0.2 g)."""

    gap_rad: float = 1e-3
    tilt_stiffness_N_m_per_rad: float = 1e6
    smoothing: float = SMOOTHING  # corner rounding, in gaps (the form variants change it)

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        g = self.gap_rad
        if g <= 0.0:
            return 0.0
        e2 = (self.smoothing * g) ** 2
        x = tilt_rad
        return (
            self.tilt_stiffness_N_m_per_rad
            * 0.5
            * (math.sqrt((x + g) ** 2 + e2) - math.sqrt((x - g) ** 2 + e2))
        )


@dataclass
class HardClearance(TiltElement):
    """Generator: the exact dead zone, tau = k clip(x, -g, g) added to the linear -k x."""

    gap_rad: float = 1e-3
    tilt_stiffness_N_m_per_rad: float = 1e6

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        g = self.gap_rad
        return self.tilt_stiffness_N_m_per_rad * min(max(tilt_rad, -g), g)


@dataclass
class TanhCoulomb(TiltElement):
    """Library: Coulomb friction in the pins, tau = -T tanh(rate / rate_eps); with
    `static_ratio` > 1 (a form variant) a static peak that decays over `stribeck_rad_per_s`:
    tau = -T (1 + (r - 1) exp(-(rate / v_s)^2)) tanh(rate / rate_eps). Memoryless either way."""

    torque_N_m: float = 300.0
    rate_eps_rad_per_s: float = 2e-3
    static_ratio: float = 1.0
    stribeck_rad_per_s: float = 1e-2

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        t = -self.torque_N_m * math.tanh(rate_rad_per_s / self.rate_eps_rad_per_s)
        if self.static_ratio != 1.0:
            t *= 1.0 + (self.static_ratio - 1.0) * math.exp(
                -((rate_rad_per_s / self.stribeck_rad_per_s) ** 2)
            )
        return t


@dataclass
class LuGre(TiltElement):
    """Generator: LuGre friction (Canudas de Wit et al., 1995) with a Stribeck peak.

    dz/dt = v - sigma0 |v| z / g(v), g(v) = Tc + (Ts - Tc) exp(-(v/vs)^2), tau = -(sigma0 z +
    sigma1 dz/dt); z is advanced implicitly so the stiff bristles stay stable at any step."""

    torque_N_m: float = 300.0
    static_ratio: float = 1.25
    stribeck_rate_rad_per_s: float = 5e-3
    bristle_stiffness_N_m_per_rad: float = 5e6
    bristle_damping_N_m_s_per_rad: float = 2e3
    bristle_rad: float = 0.0

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        v, tc = rate_rad_per_s, self.torque_N_m
        g = tc + (self.static_ratio - 1.0) * tc * math.exp(
            -((v / self.stribeck_rate_rad_per_s) ** 2)
        )
        s0 = self.bristle_stiffness_N_m_per_rad
        z = (self.bristle_rad + v * dt) / (1.0 + s0 * abs(v) * dt / g)
        zdot = (z - self.bristle_rad) / dt
        self.bristle_rad = z
        return -(s0 * z + self.bristle_damping_N_m_s_per_rad * zdot)


@dataclass
class QuadraticDamping(TiltElement):
    """tau = -(c_lin v + c2 v |v|): the library has c_lin = 0; the generator adds a small laminar
    term (an orifice is never purely turbulent)."""

    c2_N_m_s2_per_rad2: float = 2e5
    c_lin_N_m_s_per_rad: float = 0.0

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        v = rate_rad_per_s
        return -(self.c_lin_N_m_s_per_rad * v + self.c2_N_m_s2_per_rad2 * v * abs(v))


@dataclass
class TyreHysteresis(Element):
    """Vertical hysteresis force at every loaded wheel, against the wheel's vertical velocity.

    Library (`dahl_N_per_m` = 0): F = -F_h tanh(vz / v_eps). Its form variants, with an initial
    stiffness `elastic_N_per_m` > 0, stepped on the wheel's vertical travel:
    - `iwan_sliders` = 1, a Jenkins element: a spring in series with a slider of strength F_h
      (bilinear loops, full slip after F_h / k of travel);
    - `iwan_sliders` = N > 1, an Iwan model (Iwan, 1966): N Jenkins elements of stiffness k / N in
      parallel, their slip travels spread evenly up to 2 F_h / k (so their strengths add up to
      F_h): the loop bends over gradually, as a rubber's does (Masing loops).
    Generator: Dahl's model, dF/dt = sigma (1 - F/F_h sgn(vz)) vz, i.e. a finite pre-sliding
    stiffness sigma with an exponential approach to F_h."""

    force_N: float = 150.0
    rate_eps_m_per_s: float = 2e-3
    dahl_N_per_m: float = 0.0
    elastic_N_per_m: float = 0.0
    iwan_sliders: int = 1
    iwan_spread: str = "uniform"  # or "exponential" (the slip travels' distribution)
    state_N: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0, 0.0])
    sliders_N: list[list[float]] = field(default_factory=list)  # Iwan: per wheel, per slider
    caps_N: list[float] = field(default_factory=list)  # Iwan: each slider's strength

    def apply(self, model, base, plat, acc_base, acc_plat):  # type: ignore[no-untyped-def]
        for i, local in enumerate(model.wheel_local):
            if model.last_wheel_forces[i] <= 0.0:
                self.state_N[i] = 0.0
                if self.sliders_N:
                    self.sliders_N[i] = [0.0] * self.iwan_sliders
                continue
            at, vel = base.point(local)
            vz = vel[2]
            if self.dahl_N_per_m > 0.0:
                f = self.state_N[i]
                sgn = 1.0 if vz >= 0 else -1.0
                f += self.dahl_N_per_m * (1.0 - f / self.force_N * sgn) * vz * model.dt
                f = max(-self.force_N, min(self.force_N, f))
                self.state_N[i] = f
                fz = -f
            elif self.elastic_N_per_m > 0.0:  # Jenkins / Iwan: elastic trial, slider caps
                n = self.iwan_sliders
                if not self.caps_N:  # once: each slider's strength is (k / n) x its slip
                    # travel; uniform: travels (j + 1/2) / n of 2 F_h / k, strengths adding up
                    # to F_h (n = 1: F_h); exponential: travels at the (j + 1/2) / n quantiles
                    # of an exponential of mean F_h / k, scaled so they add up to F_h too
                    if self.iwan_spread == "exponential":
                        raw = [-math.log(1.0 - (j + 0.5) / n) for j in range(n)]
                        total_raw = sum(raw)
                        self.caps_N = [self.force_N * w / total_raw for w in raw]
                    else:
                        self.caps_N = [2.0 * self.force_N * (j + 0.5) / (n * n) for j in range(n)]
                    self.sliders_N = [[0.0] * n for _ in self.state_N]
                trial = self.elastic_N_per_m / n * vz * model.dt
                total = 0.0
                sliders = self.sliders_N[i]
                for j, cap in enumerate(self.caps_N):
                    f = min(cap, max(-cap, sliders[j] + trial))
                    sliders[j] = f
                    total += f
                self.state_N[i] = total
                fz = -total
            else:
                fz = -self.force_N * math.tanh(vz / self.rate_eps_m_per_s)
            acc_base.add((0.0, 0.0, fz), at, base.c)


@dataclass
class TrappedAir(Element):
    """Hydraulic compliance with trapped air: a gas spring in series with the oil column.

    The gas is sized so that the actuator's dynamic stiffness falls by `softening` (0 = no air).
    Library: the second-order expansion of the series gas/oil spring about the static load,
    f = f0 + k_s d + (n+1)/(2 n f0) s k_s^2 d^2 (stiffer in compression: asymmetric). Generator
    (`exact`): the series gas/oil spring solved per step with p V^n = const."""

    softening: float = 0.6
    polytropic_index: float = 1.3
    exact: bool = False
    f0_N: float | None = None
    stretch0_m: float = 0.0
    gas_m: float = 0.0

    def actuator_force(self, model, stretch_m, rate_m_per_s, f_nominal):  # type: ignore[no-untyped-def]
        k = model.act_k
        if self.f0_N is None:
            self.f0_N, self.stretch0_m = f_nominal, stretch_m
        f0 = self.f0_N
        if abs(f0) < 1.0 or self.softening <= 0.0:
            return f_nominal
        s = min(self.softening, 0.95)
        k_gas = k * (1.0 - s) / s  # series: k_gas k / (k_gas + k) = (1 - s) k
        damping = f_nominal - k * stretch_m
        d = stretch_m - self.stretch0_m
        n = self.polytropic_index
        if not self.exact:
            ks = (1.0 - s) * k
            return f0 + ks * d + (n + 1.0) / (2.0 * n * f0) * ks * ks * s * d * d + damping
        # gas column of length h0 = n f0 / k_gas (per unit area): f_gas(x) = f0 (h0/(h0 - x))^n;
        # series balance k (d - x) + f0 = f_gas(x), solved by Newton from the last step
        h0 = n * abs(f0) / k_gas
        x = self.gas_m
        for _ in range(8):
            ratio = h0 / max(h0 - x, 1e-9 * h0)
            residual = k * (d - x) + f0 - f0 * ratio**n
            slope = -k - f0 * n * ratio**n / max(h0 - x, 1e-9 * h0)
            x -= residual / slope
        self.gas_m = x
        return k * (d - x) + f0 + damping


@dataclass
class StructuralMode(Element):
    """Arm flexibility as a secondary oscillator on the platform, fore-aft: modal mass m at
    frequency f with damping ratio zeta, coupled at the platform's CM (semi-implicit Euler at the
    model's step). `stiffening` > 0 (generator) adds a cubic spring, 4 substeps per step."""

    modal_mass_kg: float = 30.0
    frequency_hz: float = 3.2
    damping_ratio: float = 0.02
    stiffening_per_m2: float = 0.0
    substeps: int = 1
    state: list[float] | None = None

    def apply(self, model, base, plat, acc_base, acc_plat):  # type: ignore[no-untyped-def]
        xp, vp = plat.c[0], plat.v[0]
        if self.modal_mass_kg <= 0.0:
            return
        if self.state is None:
            self.state = [xp, vp]
        m = self.modal_mass_kg
        w = 2 * math.pi * self.frequency_hz
        k, c = m * w * w, 2 * self.damping_ratio * m * w
        h = model.dt / self.substeps
        xs, vs = self.state
        force = 0.0
        for _ in range(self.substeps):
            dx = xs - xp
            spring = k * dx * (1.0 + self.stiffening_per_m2 * dx * dx)
            force = spring + c * (vs - vp)
            vs -= force / m * h
            xs += vs * h
            xp += vp * h
        self.state = [xs, vs]
        acc_plat.add((force, 0.0, 0.0), plat.c, plat.c)


@dataclass
class ExternalTorqueProbe(Element):
    """A constant tilt torque pair (used to measure the tilt stiffness)."""

    torque_N_m: float = 0.0
    tilts_rad: list[float] = field(default_factory=list)

    def apply(self, model, base, plat, acc_base, acc_plat):  # type: ignore[no-untyped-def]
        tilt, _ = tilt_of(base, plat)
        self.tilts_rad.append(tilt)
        add_tilt_torque(base, acc_base, acc_plat, self.torque_N_m)


@dataclass
class DelayedTiltStiffness(TiltElement):
    """Outside the library (a check of the method): a delayed feedback on the tilt,
    tau = -k_d (x(t - T) - x(t)), as a slow hydraulic load-holding valve would exert."""

    gain_N_m_per_rad: float = 2e5
    delay_s: float = 0.08
    history: list[float] = field(default_factory=list)

    def torque(self, tilt_rad, rate_rad_per_s, dt):  # type: ignore[no-untyped-def]
        self.history.append(tilt_rad)
        lag = int(round(self.delay_s / dt))
        past = self.history[-lag - 1] if len(self.history) > lag else 0.0
        return -self.gain_N_m_per_rad * (past - tilt_rad)
