"""What a campaign can draw per run besides the declared parameters: where and how the mission
is flown. Each is a `--vary NAME=LO:HI` of the sweep, drawn as a parameter is; none is a
parameter of the vehicle or the autopilot, so they are declared here, with their bounds.

- mission_depth_m: every target under water is flown at this depth (m below the surface).
- mission_bearing_deg: the mission turned about home by this (deg, clockwise from above): the
  dive, the cruise and the breach happen along another bearing and at other points.
- start_yaw_deg: the vehicle's heading on the pad at boot (deg from north).

Pure: shape() maps a mission's items to the drawn ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

from hauv import mission as msn


@dataclass(frozen=True)
class FlightDraw:
    lo: float
    hi: float
    unit: str
    doc: str


FLIGHT = "flight"  # the `file` of their Vary: neither the sim's nor the autopilot's
DRAWS = {
    "mission_depth_m": FlightDraw(0.2, 10.0, "m", "every target under water at this depth"),
    "mission_bearing_deg": FlightDraw(-360.0, 360.0, "deg",
                                      "the mission turned about home by this"),
    "start_yaw_deg": FlightDraw(-360.0, 360.0, "deg", "the vehicle's heading on the pad"),
}


def shape(items: list[msn.MissionItem], site: msn.Site, values: Mapping[str, float]
          ) -> list[msn.MissionItem]:
    """The items with the drawn depth and bearing (values without them: unchanged). Items at
    'here' (latitude and longitude 0) keep their place; only targets under water get the
    depth."""
    depth = values.get("mission_depth_m")
    bearing = math.radians(values.get("mission_bearing_deg", 0.0))
    c, s = math.cos(bearing), math.sin(bearing)
    out = []
    for it in items:
        placed = not (it.lat_deg == 0.0 and it.lon_deg == 0.0)
        if bearing and it.command in msn.POSITIONAL and placed:
            n, e = msn.to_local(it.lat_deg, it.lon_deg, site)
            lat, lon = msn.from_local(c * n - s * e, s * n + c * e, site)
            it = replace(it, lat_deg=lat, lon_deg=lon)
        if depth is not None and it.command in msn.POSITIONAL:
            h = msn.local_target(it, site)[2]
            if h < 0.0:
                it = replace(it, alt_m=it.alt_m - h - depth)  # its frame's altitude, moved
        out.append(it)
    return out
