"""The sea floor: flat at water_depth_m, or a plane sloping down toward a declared heading.

Depths are metres below the mean water surface (NED d, home on the surface). The sloped floor
is water_depth_m deep at (floor_ref_n_m, floor_ref_e_m) (default home, the pad's centre) and
falls floor_slope_deg toward floor_downhill_deg (clockwise from north). Uphill it rises to the
surface and stays there: the floor is never above the water (a shore at the water line, flat).
Pure: the contact (sim.contact), the DVL (sim.dvl) and the truth log read it as functions.
The waves (sim.sea) take water_depth_m as the depth everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

INF = math.inf


@dataclass(frozen=True, slots=True)
class Floor:
    """A floor plane: depth_ref_m at (ref_n_m, ref_e_m), deeper by grad_n per metre north and
    grad_e per metre east (tan of the slope along each axis), clamped at the surface."""

    depth_ref_m: float
    ref_n_m: float = 0.0
    ref_e_m: float = 0.0
    grad_n: float = 0.0
    grad_e: float = 0.0

    @classmethod
    def flat(cls, depth_m: float) -> Floor:
        return cls(depth_m)

    @classmethod
    def from_values(cls, values: dict[str, Any]) -> Floor:
        """The floor the world declares (params/world.yaml)."""
        slope = math.radians(values["floor_slope_deg"])
        if slope == 0.0:
            return cls(values["water_depth_m"])
        down = math.radians(values["floor_downhill_deg"])
        t = math.tan(slope)
        return cls(values["water_depth_m"], values["floor_ref_n_m"], values["floor_ref_e_m"],
                   t * math.cos(down), t * math.sin(down))

    @property
    def is_flat(self) -> bool:
        return self.grad_n == 0.0 and self.grad_e == 0.0

    @property
    def tan_slope(self) -> float:
        return math.hypot(self.grad_n, self.grad_e)

    def plane_m(self, n_m: float, e_m: float) -> float:
        """The plane's depth at (n_m, e_m) (m; negative where it would be above the water)."""
        return (self.depth_ref_m + self.grad_n * (n_m - self.ref_n_m)
                + self.grad_e * (e_m - self.ref_e_m))

    def depth_m(self, n_m: float, e_m: float) -> float:
        """floor_depth_m(n, e): the floor's depth (m, >= 0) under the point (n_m, e_m)."""
        if self.grad_n == 0.0 and self.grad_e == 0.0:
            return self.depth_ref_m
        d = self.plane_m(n_m, e_m)
        return d if d > 0.0 else 0.0

    def near_d_m(self, n_m: float, e_m: float, reach_m: float) -> float:
        """A CG at (n_m, e_m) shallower than this (m) touches no floor with anything within
        reach_m of it: the floor within reach_m is at most reach_m tan(slope) shallower."""
        if self.grad_n == 0.0 and self.grad_e == 0.0:
            return self.depth_ref_m - reach_m
        return self.depth_m(n_m, e_m) - reach_m * (1.0 + self.tan_slope)

    def penetration(self, n_m: float, e_m: float, d_m: float
                    ) -> tuple[float, float, float, float]:
        """How far a point at NED (n_m, e_m, d_m) is inside the floor, along the floor's
        normal (m; <= 0 outside), and that unit normal pointing into the floor (NED)."""
        plane = self.plane_m(n_m, e_m)
        if plane <= 0.0:  # the shore: flat at the surface
            return d_m, 0.0, 0.0, 1.0
        gn, ge = self.grad_n, self.grad_e
        inv = 1.0 / math.sqrt(1.0 + gn * gn + ge * ge)
        return (d_m - plane) * inv, -gn * inv, -ge * inv, inv

    def ray_m(self, n_m: float, e_m: float, d_m: float, un: float, ue: float, ud: float
              ) -> tuple[float, float]:
        """(distance, cosine of incidence) along the unit ray (un, ue, ud) from a point in the
        water at NED (n_m, e_m, d_m) to the floor; (inf, 0) if it leaves the water first or
        never meets the floor. The incidence is the angle between the ray and the floor's
        normal (0: straight into it)."""
        if d_m <= 0.0:
            return INF, 0.0
        gn, ge = self.grad_n, self.grad_e
        closing = ud - gn * un - ge * ue  # d(depth - plane) per metre along the ray
        if closing <= 0.0:
            return INF, 0.0
        t = (self.plane_m(n_m, e_m) - d_m) / closing
        if t <= 0.0 or d_m + t * ud <= 0.0:  # behind it, or the plane above the water
            return INF, 0.0
        return t, closing / math.sqrt(1.0 + gn * gn + ge * ge)
