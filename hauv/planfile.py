"""QGroundControl .plan files (JSON, version 1 with mission version 2): SimpleItems only.

Each SimpleItem is one MAVLink mission item: `params` are param1..4, latitude, longitude and
altitude (null: NaN); `doJumpId` numbers the items from 1 and DO_JUMP's param1 names one, so
jumps are translated to and from the model's 0-based index. Complex items (surveys, corridor
scans) need QGC to expand them, and a geofence or rally points have nothing to go to here: each
is refused with the item or section named. `plannedHomePosition` is written as the site's home.
"""

from __future__ import annotations

import json
import math
from typing import Any

from hauv import mission as m


class PlanError(ValueError):
    """A .plan file that cannot be read as a mission; the message names the item."""


def _num(x: Any, where: str) -> float:
    if x is None:
        return math.nan
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise PlanError(f"{where}: {x!r} is not a number")
    return float(x)


def parse_plan(text: str, name: str = "<plan>") -> list[m.MissionItem]:
    """The items of a .plan file, in order."""
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanError(f"{name}:{exc.lineno}: not JSON: {exc.msg}") from None
    if not isinstance(doc, dict) or doc.get("fileType") != "Plan":
        raise PlanError(f"{name}: not a QGC plan (no \"fileType\": \"Plan\")")
    fence = doc.get("geoFence") or {}
    if fence.get("polygons") or fence.get("circles"):
        raise PlanError(f"{name}: geoFence: this autopilot has no fence; remove it")
    if (doc.get("rallyPoints") or {}).get("points"):
        raise PlanError(f"{name}: rallyPoints: this autopilot has no rally points; remove them")
    raw = (doc.get("mission") or {}).get("items")
    if not isinstance(raw, list):
        raise PlanError(f"{name}: mission.items is missing")
    items, jump_ids = [], {}
    for k, it in enumerate(raw):
        where = f"{name}: mission item {k}"
        if not isinstance(it, dict) or it.get("type") != "SimpleItem":
            kind = it.get("complexItemType", it.get("type")) if isinstance(it, dict) else it
            raise PlanError(f"{where}: {kind!r} is not supported (SimpleItems only)")
        params = it.get("params")
        if not isinstance(params, list) or len(params) != 7:
            raise PlanError(f"{where}: params must be a list of 7")
        p = [_num(x, f"{where} params[{i}]") for i, x in enumerate(params)]
        cmd, frame = it.get("command"), it.get("frame")
        if not isinstance(cmd, int) or not isinstance(frame, int):
            raise PlanError(f"{where}: command and frame must be integers")
        if "doJumpId" in it:
            jump_ids[it["doJumpId"]] = k
        items.append(m.MissionItem(cmd, frame, *p, bool(it.get("autoContinue", True))))
    out = []
    for k, it in enumerate(items):
        if it.command == m.DO_JUMP:
            if it.param1 not in jump_ids:
                raise PlanError(f"{name}: mission item {k}: DO_JUMP to doJumpId "
                                f"{it.param1:g}, which no item has")
            it = m.MissionItem(it.command, it.frame, float(jump_ids[it.param1]), *(
                it.param2, it.param3, it.param4, it.lat_deg, it.lon_deg, it.alt_m,
                it.autocontinue))
        out.append(it)
    return out


def _json_num(x: float) -> float | None:
    return None if math.isnan(x) else x


def format_plan(items: list[m.MissionItem] | tuple[m.MissionItem, ...], site: m.Site) -> str:
    """A .plan for QGC: SimpleItems with doJumpId = index + 1."""
    out = []
    for k, it in enumerate(items):
        p1 = it.param1 + 1 if it.command == m.DO_JUMP else it.param1
        params = [p1, it.param2, it.param3, it.param4, it.lat_deg, it.lon_deg, it.alt_m]
        entry: dict[str, Any] = {
            "autoContinue": it.autocontinue, "command": it.command, "doJumpId": k + 1,
            "frame": it.frame, "params": [_json_num(x) for x in params], "type": "SimpleItem"}
        if it.frame in m.RELATIVE_FRAMES | m.AMSL_FRAMES:
            entry.update({"AMSLAltAboveTerrain": None, "Altitude": it.alt_m,
                          "AltitudeMode": 1 if it.frame in m.RELATIVE_FRAMES else 2})
        out.append(entry)
    doc = {"fileType": "Plan", "groundStation": "hauv-gcs", "version": 1,
           "geoFence": {"circles": [], "polygons": [], "version": 2},
           "rallyPoints": {"points": [], "version": 2},
           "mission": {"version": 2, "firmwareType": 0, "vehicleType": 2, "cruiseSpeed": 1,
                       "hoverSpeed": 1, "items": out,
                       "plannedHomePosition": [site.home_lat_deg, site.home_lon_deg,
                                               site.surface_alt_amsl_m]}}
    return json.dumps(doc, indent=4) + "\n"
