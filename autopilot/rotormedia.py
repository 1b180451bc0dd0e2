"""Each rotor's medium and speed bound, every frame: its hub's depth under the local surface
from the estimated pose (the surface's offset from the height estimate's told by the rotors'
loads, autopilot.estimation.surface), wet by that depth or by its load
(autopilot.estimation.medium), the interface cut (autopilot.transition) and the probe of a
rotor back from the cut on the air side; and the horizontal thrust the rotors make. Pure:
times are arguments.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from autopilot.estimation.medium import MediumParams, RotorLoadMedium
from autopilot.estimation.surface import SurfaceOffset, SurfaceParams
from autopilot.mixing.geometry import UP, RotorGeometry
from autopilot.transition import CutParams, InterfaceCut


class RotorMedia:
    """The rotors' media, the cut's state and the probes under way (motor order)."""

    def __init__(self, v: Mapping[str, Any], geom: Sequence[RotorGeometry]) -> None:
        n = len(geom)
        self.load = RotorLoadMedium(MediumParams.from_values(v, geom))
        self.surface = SurfaceOffset(SurfaceParams.from_values(v))
        self.cut = InterfaceCut(CutParams.from_values(v), n, [g.upper for g in geom])
        self._hubs = tuple((g.x_m, g.y_m, g.z_m) for g in geom)
        self._w_air = tuple(g.omega_max_air_rad_s for g in geom)
        self._w_water = tuple(g.omega_max_water_rad_s for g in geom)
        self._k_t = tuple(g.k_t_m4 for g in geom)
        self._axes = None if all(g.axis_frd == UP for g in geom) else tuple(
            tuple(g.k_t_m4 * a for a in g.axis_frd) for g in geom)  # None: all push body up
        self._none: tuple[None, ...] = (None,) * n
        self._probe_until = [-math.inf] * n  # back from the cut: held to water speed until
        self._cut_air_side = [False] * n  # it entered its cut zone from the air, sinking
        self._probing = False  # a rotor is in its zone or held: the probes need a look
        self.retune(v)

    def retune(self, v: Mapping[str, Any]) -> None:
        """The values this reads, from the table again (after a set)."""
        self._rho_air, self._rho_water = v["rho_air_kg_m3"], v["rho_water_kg_m3"]
        self._probe_s = v["EST_PROBE_S"]

    def depth(self, dt: float, rot: Sequence[float], height_m: float
              ) -> tuple[tuple[float, ...], list[bool]]:
        """Each rotor hub's estimated depth under the local surface (m, > 0 under water) and
        whether it is wet, from the attitude's rotation (body to NED, row-major) and the
        height (m), the surface's offset advanced by dt (s): by the pose, or by its load (a
        rotor whose load says water is wet whatever the pose says)."""
        r20, r21, r22 = rot[6], rot[7], rot[8]
        h = -height_m
        raw = [h + r20 * x + r21 * y + r22 * z for x, y, z in self._hubs]
        load = self.load.latest
        off = self.surface.update(dt, raw, load.steady or self._none)
        depth = tuple(raw) if off == 0.0 else tuple([d + off for d in raw])
        by_load = load.wet
        if not by_load:  # no verdicts (no ESC telemetry yet): the pose alone
            return depth, [d > 0.0 for d in depth]
        return depth, [d > 0.0 or lw is True for d, lw in zip(depth, by_load)]

    def bounds(self, t_s: float, depth: tuple[float, ...], wet: list[bool], climb_m_s: float
               ) -> tuple[list[float], list[float], tuple[float, ...]]:
        """(each rotor's density kg/m^3, speed bound rad/s, the cut's factor on it) at t_s
        (s), from its depth and medium (depth) and the vehicle's climb (m/s, up)."""
        ra, rw = self._rho_air, self._rho_water
        rho = [rw if w else ra for w in wet]
        cut = self.cut.update(t_s, depth, [-climb_m_s] * len(wet))
        w_max = [(ww if w else wa) * s for w, s, wa, ww in zip(wet, cut.scale, self._w_air,
                                                             self._w_water, strict=True)]
        if self._probing or True in cut.in_zone:
            self._probe(t_s, depth, cut.in_zone, climb_m_s < 0.0, w_max)
        return rho, w_max, cut.scale

    def _probe(self, t: float, depth: tuple[float, ...], in_zone: tuple[bool, ...],
               sinking: bool, w_max: list[float]) -> None:
        """A rotor the cut took in the air, sinking towards the water, that comes back out of its
        zone on the air side turns at no more than the water's speed for EST_PROBE_S (unless
        its load says air first, or the pose puts it under water): stopped, it could not feel
        the water, and the surface its depth counts from is an estimate (a crest it cannot see
        may have come over it); in the water its load says so within two ESC reports, and it
        is then wet. A rotor that came up out of the water knows where it left it. sinking:
        the vehicle's climb is downwards now. w_max: the speed bounds (rad/s) at time t (s),
        capped in place. With no rotor in its zone or held it has nothing to do."""
        until, air_side = self._probe_until, self._cut_air_side
        verdict = self.load.latest.wet or self._none
        probe_s = self._probe_s
        for i, (d, z, lw, cap) in enumerate(zip(depth, in_zone, verdict, self._w_water,
                                                strict=True)):
            if z:
                if until[i] != math.inf:  # it enters its zone: from the air, going down?
                    air_side[i] = d <= 0.0 and sinking
                    until[i] = math.inf
                continue
            if until[i] == math.inf:  # it has just left its zone
                until[i] = t + probe_s if air_side[i] and d <= 0.0 else -math.inf
            if lw is False or d > 0.0:
                until[i] = -math.inf
            if t < until[i] and w_max[i] > cap:
                w_max[i] = cap
        self._probing = any(u != -math.inf for u in until)

    def thrust_ne_n(self, rho: Sequence[float], omega: Sequence[float], rot: Sequence[float]
                    ) -> tuple[float, float]:
        """The horizontal thrust (N, north and east) of rotor speeds omega (rad/s) in
        densities rho (kg/m^3) at the attitude's rotation (body to NED, row-major)."""
        r00, r01, r02, r10, r11, r12 = rot[:6]
        if self._axes is None:  # every rotor pushes along body up
            total = sum(k * r * w * w for k, r, w in zip(self._k_t, rho, omega))
            return -r02 * total, -r12 * total
        rw2 = [r * w * w for r, w in zip(rho, omega)]  # the rotors' force in body axes
        fx = sum(a[0] * q for a, q in zip(self._axes, rw2))
        fy = sum(a[1] * q for a, q in zip(self._axes, rw2))
        fz = sum(a[2] * q for a, q in zip(self._axes, rw2))
        return r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz
