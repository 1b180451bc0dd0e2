"""Where the local water surface is against the height estimate's, from the rotors' loads.

The height estimate counts from the surface the pressure sensor saw at boot: the mean level in
the air (the air's pressure knows nothing of waves), the surface over the sensor once it is
under water. In waves the rotors meet a surface up to a crest's height from that. The rotors
themselves feel it: a rotor whose load says water has its hub at most EST_SURF_WET_M above the
surface, one whose load says air has its hub above it. So each steady verdict (the same one
in two ESC reports 30 ms apart at most: a lone one may be a spin-up read wrong) bounds the
offset of the local surface above the estimate's:

    water at estimated hub depth e:  offset >= -e - EST_SURF_WET_M
    air at estimated hub depth e:    offset <= -e

Between verdicts the offset decays to 0 over EST_SURF_TAU_S (the wave moves on); verdicts of
hubs further than EST_SURF_MAX_M from the estimate's surface are not believed (a load misread
far from the water must not move the surface). Where bounds disagree (a sloping surface), the
wetter reading wins: a rotor taken for wet is held to the water's speed, the safe mistake.
In the calm pool the offset stays within the height estimate's own error of the surface.
Pure: dt is an argument.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True, slots=True)
class SurfaceParams:
    """EST_SURF_* of params/autopilot.yaml."""

    tau_s: float
    wet_m: float
    max_m: float

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> SurfaceParams:
        return cls(v["EST_SURF_TAU_S"], v["EST_SURF_WET_M"], v["EST_SURF_MAX_M"])


class SurfaceOffset:
    """offset_m: the local surface's height above the height estimate's surface (m)."""

    def __init__(self, p: SurfaceParams) -> None:
        self.p = p
        self.offset_m = 0.0

    def update(self, dt: float, depth_m: Sequence[float], verdict: Sequence[bool | None]
               ) -> float:
        """Advance by dt (s) with each rotor hub's depth under the estimate's surface (m, +
        under) and its load's steady verdict (True water, False air, None none)."""
        p = self.p
        off = self.offset_m
        off -= off * min(1.0, dt / p.tau_s) if p.tau_s > 0.0 else off
        lo = hi = None
        for e, wet in zip(depth_m, verdict, strict=False):
            if wet is None or abs(e) > p.max_m:
                continue
            if wet:
                b = -e - p.wet_m
                lo = b if lo is None or b > lo else lo
            else:
                b = -e
                hi = b if hi is None or b < hi else hi
        if hi is not None and off > hi:
            off = hi
        if lo is not None and off < lo:
            off = lo  # after the air's bound: the wetter reading wins
        self.offset_m = off
        return off
