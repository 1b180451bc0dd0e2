"""The interface throttle cut (paper Section III): each rotor slows while it crosses the surface.

Pure and per rotor, with time passed in. A rotor is in the cut zone while its hub is within
CUT_BAND_M of the surface. A rotor in the air heading down widens its zone by CUT_LEAD_S times
its speed (a braking rotor needs that long to stop before it wets); a rotor heading away from
the surface on either side (through it and on) narrows it by the same, down to CUT_EXIT_M (it
is already in its new medium, which sets its limit, so holding it at the floor longer only
takes authority the vehicle needs: with both layers cut at once nothing lifts it through). A
wet rotor rising towards the surface is slow already: it gets no lead, and its zone is
CUT_EXIT_M's (a band wider than that cut the lower layer while the top one was still in its
zone). In the zone its speed bound is cut to CUT_FLOOR of its limit at once; out of it the
bound ramps back to full over CUT_RAMP_S. A rotor rising out of the water stays in its zone
until CUT_CLEAR_M above the surface: its blades dry after its hub, and the height estimate just
past a breach (the pressure sensor in air) is the least sure it gets. The allocator gives the
other rotors the thrust and torque the cut ones lose. The same logic serves a dive and a
breach. Where the layers are closer than the zones are wide (a wide band, a short column gap),
every rotor can be in its zone at once; sinking, the vehicle goes through by its weight, but
rising it stops with nothing to lift it, falls back and bobs between the media. So when every
rotor would be cut and none is sinking, the top layer (in the air: the only thrust that lifts
the vehicle out; the lower layer, still wet, is held to the water's speed) runs on until it
leaves its zone.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

SINKING_M_S = 0.05  # a vehicle sinking faster than this goes through the surface by its weight


@dataclass(frozen=True, slots=True)
class CutParams:
    """CUT_* of params/autopilot.yaml."""

    enable: bool
    band_m: float
    lead_s: float
    floor: float
    ramp_s: float
    exit_m: float
    clear_m: float = 0.0  # rising out of the water: the zone's least half-width (0: exit_m's)

    @classmethod
    def from_values(cls, p: Mapping[str, Any]) -> CutParams:
        exit_m = min(p["CUT_EXIT_M"], p["CUT_BAND_M"])
        return cls(bool(p["CUT_ENABLE"]), p["CUT_BAND_M"], p["CUT_LEAD_S"], p["CUT_FLOOR"],
                   p["CUT_RAMP_S"], exit_m, max(p["CUT_CLEAR_M"], exit_m))


@dataclass(frozen=True, slots=True)
class CutOutput:
    """Per rotor (motor order): the factor on its speed bound, and whether it is in the zone."""

    scale: tuple[float, ...]
    in_zone: tuple[bool, ...]


class InterfaceCut:
    """The per-rotor state machine: CLEAR -> CUT on entering the zone -> RAMP -> CLEAR."""

    def __init__(self, params: CutParams, n_rotors: int,
                 upper: Sequence[bool] | None = None) -> None:
        """upper: which rotors are of the upper layer (motor order; None: one layer)."""
        self.p = params
        self._upper = tuple(upper) if upper is not None else (True,) * n_rotors
        self._left_at: list[float | None] = [None] * n_rotors  # when it last left the zone
        self._cut = [False] * n_rotors
        self._released = [False] * n_rotors  # runs on in its zone: every rotor was cut
        self._clear = CutOutput((1.0,) * n_rotors, (False,) * n_rotors)

    def update(self, t_s: float, depth_m: Sequence[float], v_down_m_s: Sequence[float]
               ) -> CutOutput:
        """Advance to time t_s with each rotor hub's depth (m, + below the surface) and
        vertical speed (m/s, + down)."""
        p = self.p
        band, lead, exit_m = p.band_m, p.lead_s, p.exit_m
        clear_m = exit_m if p.clear_m < exit_m else p.clear_m
        if not any(self._cut) and min(map(abs, depth_m)) >= band + lead * max(
                map(abs, v_down_m_s)):
            if any(self._released):
                self._released = [False] * len(self._released)
            return self._clear  # every rotor clear of its zone, none ramping: most frames
        zones = []
        for depth, vd in zip(depth_m, v_down_m_s, strict=True):
            toward = vd if depth < 0.0 else -vd  # speed towards the surface
            if toward > 0.0:  # in the air heading down: the lead; in the water, rising: the
                # exit's margin (slow already, it needs none; cut sooner, it would leave the
                # vehicle with nothing lifting it while the top layer is still in its zone)
                half = band + lead * toward if depth < 0.0 else exit_m
            else:  # heading away: it leaves its zone sooner, never within exit_m, and a
                # rotor rising out of the water not within clear_m (its blades dry first)
                least = clear_m if depth < 0.0 and vd < 0.0 else exit_m
                half = band + lead * toward
                half = least if half < least else half
            zones.append(abs(depth) < half)
        released = self._released
        for i, inside in enumerate(zones):
            if not inside:
                released[i] = False
        if all(zones) and not any(released) and max(v_down_m_s) <= SINKING_M_S:
            up = self._upper
            if any(up) and not all(up):  # two layers (one alone: no other could lift)
                hi = [d for d, u in zip(depth_m, up, strict=True) if u]
                lo = [d for d, u in zip(depth_m, up, strict=True) if not u]
                top = sum(hi) / len(hi) <= sum(lo) / len(lo)  # the upper one is on top
                released[:] = [u == top for u in up]
        scale, zone = [], []
        for i, natural in enumerate(zones):
            inside = natural and not released[i]
            zone.append(inside)
            if inside:
                self._cut[i] = True
                self._left_at[i] = None
            elif self._cut[i] and self._left_at[i] is None:
                self._left_at[i] = t_s
            if not p.enable:
                scale.append(1.0)
            elif inside:
                scale.append(p.floor)
            elif self._left_at[i] is not None:
                ramp = 1.0 if p.ramp_s <= 0.0 else (t_s - self._left_at[i]) / p.ramp_s
                if ramp >= 1.0:
                    self._cut[i] = False
                    self._left_at[i] = None
                    scale.append(1.0)
                else:
                    scale.append(p.floor + (1.0 - p.floor) * max(0.0, ramp))
            else:
                scale.append(1.0)
        return CutOutput(tuple(scale), tuple(zone))
