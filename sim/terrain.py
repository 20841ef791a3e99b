"""Road surfaces and the contact geometry of a wheel (a thin disc) or a point against them.

Every terrain answers `wheel_contacts(centre, axle, radius)` with one (penetration, normal, point)
per feature the disc touches (the road and a curb's edge at once, as the thesis's separate contacts
1 and 2), `wheel_contact` with the deepest of them, and `point_contact(point)` for a point-like
contact (the pothole protection device). Normals point out of the road. Flat and sloped roads are
planes (3D disc test); a curb and a pothole are profiles z(x) along the travel direction, checked
in the wheel's plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Vec = tuple[float, float, float]
NO_CONTACT: tuple[float, Vec, Vec] = (0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0))


@dataclass
class Plane:
    """Road plane through the origin with unit normal (nx, ny, nz); tilt about X by `slope_rad`."""

    slope_rad: float = 0.0

    @property
    def normal(self) -> Vec:
        return (0.0, -math.sin(self.slope_rad), math.cos(self.slope_rad))

    @property
    def max_height(self) -> float:
        """No point of the road is higher than this (a tilted plane has no bound)."""
        return 0.0 if self.slope_rad == 0.0 else math.inf

    def wheel_contact(self, c: Vec, axle: Vec, r: float) -> tuple[float, Vec, Vec]:
        n = self.normal
        ndota = n[0] * axle[0] + n[1] * axle[1] + n[2] * axle[2]
        # direction in the disc plane pointing most against the normal
        dx, dy, dz = n[0] - ndota * axle[0], n[1] - ndota * axle[1], n[2] - ndota * axle[2]
        norm = math.sqrt(dx * dx + dy * dy + dz * dz)
        if norm < 1e-12:
            return NO_CONTACT
        px, py, pz = c[0] - r * dx / norm, c[1] - r * dy / norm, c[2] - r * dz / norm
        pen = -(n[0] * px + n[1] * py + n[2] * pz)
        return (pen, n, (px, py, pz)) if pen > 0.0 else NO_CONTACT

    def wheel_contacts(self, c: Vec, axle: Vec, r: float) -> tuple[tuple[float, Vec, Vec], ...]:
        contact = self.wheel_contact(c, axle, r)
        return (contact,) if contact[0] > 0.0 else ()

    def point_contact(self, p: Vec) -> tuple[float, Vec, Vec]:
        n = self.normal
        pen = -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2])
        return (pen, n, p) if pen > 0.0 else NO_CONTACT


class Profile:
    """Road whose height depends on x alone (inside `y_range`; flat at z=0 outside it).

    `points` is a polyline [(x, z), ...] from far behind to far ahead; a curb is a step up, a
    pothole a rectangular dip. A disc is tested in its own plane against every segment and the
    closest one wins, so rolling over an edge is continuous.
    """

    def __init__(
        self, points: list[tuple[float, float]], y_range: tuple[float, float] | None = None
    ):
        self.points = points
        self.segments = list(zip(points[:-1], points[1:], strict=False))
        # per segment: x0, z0, ex, ez, |e|^2, x-extent (precomputed for the per-step search)
        self._seg = [
            (x0, z0, x1 - x0, z1 - z0, (x1 - x0) ** 2 + (z1 - z0) ** 2, min(x0, x1), max(x0, x1))
            for (x0, z0), (x1, z1) in self.segments
        ]
        self.y_range = y_range
        # no point of the road is higher (outside y_range the road is flat at z = 0)
        self.max_height = max(z for _, z in points)
        if y_range is not None:
            self.max_height = max(self.max_height, 0.0)

    def _applies(self, y: float) -> bool:
        return self.y_range is None or self.y_range[0] <= y <= self.y_range[1]

    def height(self, x: float, y: float) -> float:
        if not self._applies(y):
            return 0.0
        best = self.points[0][1]
        for (x0, z0), (x1, z1) in self.segments:
            if x0 <= x <= x1 and x1 > x0:
                best = z0 + (z1 - z0) * (x - x0) / (x1 - x0)
        return best

    def _near(self, cx: float, cz: float, bound: float) -> list[tuple[float, float, float]]:
        """Per segment, its closest point (qx, qz) to (cx, cz) and the distance d, where d <
        bound; a vertex two segments share is listed once. Runs for every wheel every step: the
        clamp of t to [0, 1] as conditionals (what max(0.0, min(1.0, t)) returns, NaN included),
        no calls but hypot."""
        found: list[tuple[float, float, float]] = []
        hypot = math.hypot
        for x0, z0, ex, ez, ll, lo, hi in self._seg:
            if lo - cx >= bound or cx - hi >= bound:
                continue  # farther in x alone than the bound
            if ll == 0:
                t = 0.0
            else:
                t = ((cx - x0) * ex + (cz - z0) * ez) / ll
                t = t if t < 1.0 else 1.0
                t = t if t > 0.0 else 0.0
            qx, qz = x0 + t * ex, z0 + t * ez
            d = hypot(cx - qx, cz - qz)
            if d >= bound:
                continue
            for fx, fz, _ in found:
                if abs(fx - qx) < 1e-9 and abs(fz - qz) < 1e-9:
                    break
            else:
                found.append((qx, qz, d))
        return found

    def _closest(self, cx: float, cz: float) -> tuple[float, float, float]:
        """Closest profile point (qx, qz) to (cx, cz) and its distance."""
        return min(self._near(cx, cz, math.inf), key=lambda q: q[2])

    def wheel_contact(self, c: Vec, axle: Vec, r: float) -> tuple[float, Vec, Vec]:
        """The deepest of `wheel_contacts`."""
        return max(self.wheel_contacts(c, axle, r), key=lambda k: k[0], default=NO_CONTACT)

    def wheel_contacts(self, c: Vec, axle: Vec, r: float) -> tuple[tuple[float, Vec, Vec], ...]:
        """Every profile feature the disc touches: per segment its closest point closer than r,
        a vertex shared by two segments counted once. A wheel pressed against a curb's edge is
        held by the road and the edge together, as ADAMS's separate wheel-road and wheel-curb
        contacts (Table 5, ids 1 and 2) hold it; with the closest point alone the road contact
        vanished whenever the edge penetrated deeper than the tyre's static deflection."""
        y_range = self.y_range  # not self._applies(c[1]), without the call
        cx, cy, cz = c
        if y_range is not None and not y_range[0] <= cy <= y_range[1]:
            pen = r - cz
            return ((pen, (0.0, 0.0, 1.0), (cx, cy, 0.0)),) if pen > 0 else ()
        out = []  # a loop, not a generator: this runs per wheel per step
        for qx, qz, d in self._near(cx, cz, r):
            if d >= 1e-12:
                out.append((r - d, ((cx - qx) / d, 0.0, (cz - qz) / d), (qx, cy, qz)))
        return tuple(out)

    def point_contact(self, p: Vec) -> tuple[float, Vec, Vec]:
        """A point touching the profile; a point over a hole has nothing under it until it
        reaches the hole's floor, and a point against an edge is pushed out along the edge normal
        (the device striking the pothole's leading edge)."""
        if not self._applies(p[1]):
            pen = -p[2]
            return (pen, (0.0, 0.0, 1.0), p) if pen > 0 else NO_CONTACT
        surface = self.height(p[0], p[1])
        if p[2] >= surface:
            return NO_CONTACT
        # inside the solid: push out through the nearest profile point
        qx, qz, d = self._closest(p[0], p[2])
        if d < 1e-12:
            return NO_CONTACT
        n = ((qx - p[0]) / d, 0.0, (qz - p[2]) / d)
        return (d, n, p)


def flat() -> Plane:
    return Plane(0.0)


def curb(x_face: float, height: float) -> Profile:
    """A curb whose vertical face is at x = x_face, `height` above the road."""
    return Profile([(-1e3, 0.0), (x_face, 0.0), (x_face, height), (1e3, height)])


def pothole(x_lead: float, size: float, depth: float, y_centre: float) -> Profile:
    """A square pothole `size` x `size`, `depth` deep, leading edge at x = x_lead, centred on y."""
    return Profile(
        [
            (-1e3, 0.0),
            (x_lead, 0.0),
            (x_lead, -depth),
            (x_lead + size, -depth),
            (x_lead + size, 0.0),
            (1e3, 0.0),
        ],
        y_range=(y_centre - size / 2, y_centre + size / 2),
    )
