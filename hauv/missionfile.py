"""Mission files: a readable YAML format of our own, and QGC WPL 110 (MAVProxy, QGC, Mission
Planner). Errors name the line. The format is told by content: WPL files start `QGC WPL 110`.

YAML (positions in metres from home or in degrees; `alt` is metres above the water surface,
negative is a depth; an item without a position is flown where the vehicle is):

    mission:
      - takeoff: {alt: 1.5}
      - waypoint: {north: 6, east: 0, alt: 1.0}
      - waypoint: {lat: 40.52155, lon: -74.4613, alt: -1.35}
      - loiter: {seconds: 3}
      - speed: {m_s: 0.5}
      - jump: {to: 1, repeat: 2}
      - delay: {seconds: 2}
      - rtl: {}
      - land: {}

In WPL files line 0 is home, as ArduPilot writes them; it is skipped (home is the pad).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml

from hauv import mission as m

_YAML_KINDS: dict[str, tuple[int, frozenset[str]]] = {
    "takeoff": (m.NAV_TAKEOFF, frozenset({"alt", "north", "east", "lat", "lon", "yaw"})),
    "waypoint": (m.NAV_WAYPOINT, frozenset({"alt", "north", "east", "lat", "lon", "yaw",
                                            "hold", "radius"})),
    "loiter": (m.NAV_LOITER_TIME, frozenset({"seconds", "alt", "north", "east", "lat", "lon",
                                             "yaw"})),
    "land": (m.NAV_LAND, frozenset({"north", "east", "lat", "lon", "yaw"})),
    "rtl": (m.NAV_RETURN_TO_LAUNCH, frozenset()),
    "delay": (m.NAV_DELAY, frozenset({"seconds"})),
    "jump": (m.DO_JUMP, frozenset({"to", "repeat"})),
    "speed": (m.DO_CHANGE_SPEED, frozenset({"m_s"})),
}


class MissionFileError(ValueError):
    """A file that is not a mission; the message names the file and line."""


def _num(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionFileError(f"{where}: {key} must be a number, not {value!r}")
    try:
        x = float(value)
    except OverflowError:
        x = math.inf
    if not math.isfinite(x):
        raise MissionFileError(f"{where}: {key} must be finite")
    return x


def _yaml_item(where: str, entry: Any, site: m.Site) -> m.MissionItem:
    if not isinstance(entry, dict) or len(entry) != 1:
        raise MissionFileError(f"{where}: each item is one `kind: {{...}}` mapping (kinds: "
                               f"{', '.join(_YAML_KINDS)})")
    (kind, args), = entry.items()
    if kind not in _YAML_KINDS:
        raise MissionFileError(f"{where}: unknown item {kind!r} (kinds: "
                               f"{', '.join(_YAML_KINDS)})")
    cmd, allowed = _YAML_KINDS[kind]
    args = {} if args is None else args
    if not isinstance(args, dict):
        raise MissionFileError(f"{where}: {kind} takes a mapping, not {args!r}")
    unknown = set(args) - allowed
    if unknown:
        raise MissionFileError(f"{where}: {kind} has no {', '.join(sorted(unknown))} (it takes "
                               f"{', '.join(sorted(allowed)) or 'nothing'})")
    a = {k: _num(where, k, v) for k, v in args.items()}
    if ("north" in a or "east" in a) and ("lat" in a or "lon" in a):
        raise MissionFileError(f"{where}: give north/east or lat/lon, not both")
    lat = lon = 0.0
    if "north" in a or "east" in a:
        lat, lon = m.from_local(a.get("north", 0.0), a.get("east", 0.0), site)
    elif "lat" in a or "lon" in a:
        if "lat" not in a or "lon" not in a:
            raise MissionFileError(f"{where}: lat and lon go together")
        lat, lon = a["lat"], a["lon"]
    if cmd in (m.NAV_TAKEOFF, m.NAV_WAYPOINT) and "alt" not in a:
        raise MissionFileError(f"{where}: {kind} needs alt (m above the surface; < 0: depth)")
    p1 = p2 = 0.0
    if cmd in (m.NAV_LOITER_TIME, m.NAV_DELAY):
        if "seconds" not in a:
            raise MissionFileError(f"{where}: {kind} needs seconds")
        p1 = a["seconds"]
    elif cmd == m.NAV_WAYPOINT:
        p1, p2 = a.get("hold", 0.0), a.get("radius", 0.0)
    elif cmd == m.DO_JUMP:
        if "to" not in a:
            raise MissionFileError(f"{where}: jump needs to (an item index from 0)")
        p1, p2 = a["to"], a.get("repeat", 1.0)
    elif cmd == m.DO_CHANGE_SPEED:
        if "m_s" not in a:
            raise MissionFileError(f"{where}: speed needs m_s")
        p1, p2 = 1.0, a["m_s"]  # param1 1: ground speed
    # a loiter or land with no position is flown where the vehicle is: lat, lon, alt 0
    # (m.is_here), as ArduPilot's tools write it
    frame = m.FRAME_MISSION if cmd in (m.DO_JUMP, m.DO_CHANGE_SPEED, m.NAV_DELAY) \
        else m.FRAME_GLOBAL_RELATIVE_ALT_INT
    if cmd == m.NAV_DELAY:
        p1, p2 = a["seconds"], -1.0
    return m.MissionItem(cmd, frame, p1, p2, 0.0, a.get("yaw", float("nan")), lat, lon,
                         a.get("alt", 0.0))


def parse_yaml(text: str, site: m.Site, name: str = "<mission>") -> list[m.MissionItem]:
    """Items of a YAML mission; MissionFileError naming the line of a bad one."""
    try:
        doc = yaml.safe_load(text)
        root = yaml.compose(text)
    except yaml.YAMLError as exc:
        raise MissionFileError(f"{name}: not YAML: {exc}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("mission"), list):
        raise MissionFileError(f"{name}: expected a top-level `mission:` list of items")
    seq_node = next(v for k, v in root.value if k.value == "mission")  # type: ignore[union-attr]
    items = []
    for i, (entry, node) in enumerate(zip(doc["mission"], seq_node.value, strict=True)):
        items.append(_yaml_item(f"{name}:{node.start_mark.line + 1}: item {i}", entry, site))
    return items


def parse_wpl(text: str, name: str = "<mission>") -> list[m.MissionItem]:
    """Items of a QGC WPL 110 file (line 0, home, skipped)."""
    lines = text.splitlines()
    if not lines or lines[0].split() != ["QGC", "WPL", "110"]:
        raise MissionFileError(f"{name}:1: not a QGC WPL 110 file")
    items = []
    for no, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.split()
        if len(f) != 12:
            raise MissionFileError(f"{name}:{no}: expected 12 fields, found {len(f)}")
        try:
            seq, _cur, frame, cmd = (int(x) for x in f[:4])
            p1, p2, p3, p4, lat, lon, alt = (float(x) for x in f[4:11])
            auto = int(f[11])
        except ValueError:
            raise MissionFileError(f"{name}:{no}: a field is not a number") from None
        if seq == 0:
            continue  # home
        if seq != len(items) + 1:
            raise MissionFileError(f"{name}:{no}: sequence number {seq}, expected "
                                   f"{len(items) + 1}")
        if cmd == m.DO_JUMP:
            p1 -= 1  # WPL numbers items from home (0); ours from the first item
        if cmd in m.POSITIONAL and p4 == 0.0:
            p4 = math.nan  # what MAVProxy, QGC and Mission Planner write for "no heading"
        items.append(m.MissionItem(cmd, frame, p1, p2, p3, p4, lat, lon, alt, bool(auto)))
    return items


def format_wpl(items: list[m.MissionItem] | tuple[m.MissionItem, ...], site: m.Site) -> str:
    """QGC WPL 110 text, home first."""
    rows = ["QGC WPL 110",
            f"0\t1\t0\t16\t0\t0\t0\t0\t{site.home_lat_deg:.8f}\t{site.home_lon_deg:.8f}\t"
            f"{site.surface_alt_amsl_m:.3f}\t1"]
    for seq, it in enumerate(items, start=1):
        p1 = it.param1 + 1 if it.command == m.DO_JUMP else it.param1
        p4 = 0.0 if math.isnan(it.param4) else it.param4
        frame = it.frame
        if frame == m.FRAME_MISSION and it.command in m.HERE_OK:
            frame = m.FRAME_GLOBAL_RELATIVE_ALT_INT  # lat, lon, alt 0: here
        rows.append("\t".join([str(seq), "0", str(frame), str(it.command)]
                              + [f"{x:.6g}" for x in (p1, it.param2, it.param3, p4)]
                              + [f"{it.lat_deg:.8f}", f"{it.lon_deg:.8f}", f"{it.alt_m:.3f}",
                                 str(int(it.autocontinue))]))
    return "\n".join(rows) + "\n"


def load(path: str | Path, site: m.Site) -> m.Mission:
    """Read and validate a mission file (YAML or WPL, by content)."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise MissionFileError(f"{p}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise MissionFileError(f"{p}: not a text file") from None
    items = (parse_wpl(text, str(p)) if text.lstrip().startswith("QGC WPL")
             else parse_yaml(text, site, str(p)))
    try:
        return m.validate(items, site)
    except m.MissionError as exc:
        raise MissionFileError(f"{p}: {exc}") from None
