"""Landing on the pad, shared by LAND, RTL and AUTO's landing items. Pure.

Descend at LAND_SPEED_M_S over the landing point; the loop disarms on touchdown. The pad is
small next to GPS error (0.3 m, correlated over 20 s, and home is the first fix), so a landing
can miss it: then the hull meets the water (the CG below LAND_MISS_M above the surface, lower
than standing on the deck, for LAND_MISS_S: the height's noise dips below it for moments).
The vehicle is heavier than the water it displaces, so it would sink: instead it climbs back
to LAND_RETRY_ALT_M, waits LAND_RETRY_S for the GPS error to wander, and tries again; after
LAND_RETRIES misses it holds there and says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from autopilot.modes.leg import GPS_SETTLE_S
from autopilot.modes.nav import Nav, VehicleState

DESCEND, RETRY, HOLD = "descend", "retry", "hold"


class Lander:
    def __init__(self, v: Mapping[str, Any], north_m: float, east_m: float,
                 say: Callable[[str], None], level: bool = False) -> None:
        """level: straight down holding no position (the estimate is not trusted), braked
        on GPS velocity while there is one, else level; once GPS is taken again for
        GPS_SETTLE_S, where it is then is held."""
        self.v, self.say = v, say
        self.target: tuple[float, float] | None = None if level else (north_m, east_m)
        self.phase = DESCEND
        self.misses = 0
        self._until = 0.0
        self._low_since: float | None = None  # when the height went below LAND_MISS_M

    def update(self, st: VehicleState) -> Nav:
        v = self.v
        if self.target is None and st.pos_valid and st.gps_s >= GPS_SETTLE_S:
            self.target = st.pos_ne_m
        brake = (0.0, 0.0) if self.target is None else None
        if self.phase == DESCEND:
            low = st.height_m < v["LAND_MISS_M"]
            if not low:
                self._low_since = None
            elif self._low_since is None:
                self._low_since = st.time_s
            if low and st.time_s - self._low_since >= v["LAND_MISS_S"]:  # type: ignore[operator]
                self._low_since = None
                self.misses += 1
                if self.misses > v["LAND_RETRIES"]:
                    self.phase = HOLD
                    self.say(f"Land: missed the pad {self.misses} times; holding")
                else:
                    self.phase = RETRY
                    self._until = st.time_s + v["LAND_RETRY_S"]
                    self.say("Land: missed the pad; climbing to try again")
            else:
                return Nav(pos_ne_m=self.target, vel_ne_m_s=brake,
                           climb_m_s=-v["LAND_SPEED_M_S"], land=True)
        t = self.target
        over = t is None or math.hypot(st.pos_ne_m[0] - t[0],
                                       st.pos_ne_m[1] - t[1]) <= v["WP_RADIUS_M"]
        if self.phase == RETRY and st.time_s >= self._until and over \
                and abs(st.height_m - v["LAND_RETRY_ALT_M"]) < v["WP_HGT_TOL_M"]:
            self.phase = DESCEND
            return self.update(st)
        return Nav(pos_ne_m=self.target, vel_ne_m_s=brake, height_m=v["LAND_RETRY_ALT_M"])
