"""Mission files: a readable YAML format of our own, QGC WPL 110 (MAVProxy, QGC, Mission
Planner) and QGC .plan (hauv/planfile.py). Errors name the line or item. The format read is
told by content (WPL files start `QGC WPL 110`, plans are JSON), the one written by extension.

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

A WPL file is sent as written, in its own layout: its seq 0 (home, flagged current, as
ArduPilot's tools write it) goes up as the wire's seq 0 and DO_JUMP targets count it, as
MAVProxy's `wp load` sends it; the vehicle recognises the slot and flies the rest
(hauv.mission.split_home_slot). param4 goes as written too: the vehicle reads NaN and 0 alike
as "no heading" (hauv.mission.heading_deg); in YAML, `yaw: 0` is north and is sent as 360.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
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


@dataclass(frozen=True)
class WireMission:
    """A mission file's items as they go on the wire: seq k is items[k]. seq0_current: seq 0
    is sent flagged current (a WPL file's home line). lines: the file's line of each item (a
    refusal names it), when the format has lines."""

    items: tuple[m.MissionItem, ...]
    seq0_current: bool = False
    lines: tuple[int, ...] = ()

    def flown(self) -> tuple[list[m.MissionItem], bool]:
        """The items the vehicle flies, and whether seq 0 is a home slot it skips."""
        return m.split_home_slot(list(self.items), self.seq0_current)

    def where(self, seq: int) -> str:
        """`line L: item SEQ` in the file's own numbering (seq as on the wire)."""
        line = f"{self.lines[seq]}: " if 0 <= seq < len(self.lines) else ""
        return f"{line}item {seq}"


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
    yaw = a.get("yaw", math.nan)
    yaw = 360.0 if yaw == 0.0 else yaw  # north: 0 on the wire would mean no heading
    return m.MissionItem(cmd, frame, p1, p2, 0.0, yaw, lat, lon, a.get("alt", 0.0))


def parse_yaml(text: str, site: m.Site, name: str = "<mission>") -> list[m.MissionItem]:
    """Items of a YAML mission; MissionFileError naming the line of a bad one."""
    return list(_yaml_wire(text, site, name).items)


def _yaml_wire(text: str, site: m.Site, name: str) -> WireMission:
    try:
        doc = yaml.safe_load(text)
        root = yaml.compose(text)
    except yaml.YAMLError as exc:  # one line: where, and PyYAML's problem
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        what = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise MissionFileError(f"{name}{where}: not YAML: {what}") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("mission"), list):
        raise MissionFileError(f"{name}: expected a top-level `mission:` list of items")
    seq_node = next(v for k, v in root.value if k.value == "mission")  # type: ignore[union-attr]
    items, lines = [], []
    for i, (entry, node) in enumerate(zip(doc["mission"], seq_node.value, strict=True)):
        items.append(_yaml_item(f"{name}:{node.start_mark.line + 1}: item {i}", entry, site))
        lines.append(node.start_mark.line + 1)
    return WireMission(tuple(items), lines=tuple(lines))


def parse_wpl(text: str, name: str = "<mission>") -> WireMission:
    """A QGC WPL 110 file's rows as written, home line (seq 0) included; rows must be
    numbered 0, 1, 2, ... in order."""
    lines = text.splitlines()
    if not lines or lines[0].split() != ["QGC", "WPL", "110"]:
        raise MissionFileError(f"{name}:1: not a QGC WPL 110 file")
    items: list[m.MissionItem] = []
    where: list[int] = []
    seq0_current = False
    for no, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.split()
        if len(f) != 12:
            raise MissionFileError(f"{name}:{no}: expected 12 fields, found {len(f)}")
        try:
            seq, cur, frame, cmd = (int(x) for x in f[:4])
            p1, p2, p3, p4, lat, lon, alt = (float(x) for x in f[4:11])
            auto = int(f[11])
        except ValueError:
            raise MissionFileError(f"{name}:{no}: a field is not a number") from None
        if seq != len(items):
            first = " (a WPL file begins with its home line, seq 0)" if not items else ""
            raise MissionFileError(f"{name}:{no}: sequence number {seq}, expected "
                                   f"{len(items)}{first}")
        if seq == 0:
            seq0_current = bool(cur)
        items.append(m.MissionItem(cmd, frame, p1, p2, p3, p4, lat, lon, alt, bool(auto)))
        where.append(no)
    return WireMission(tuple(items), seq0_current, tuple(where))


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
                              + [f"{x:.9g}" for x in (p1, it.param2, it.param3, p4)]
                              + [f"{it.lat_deg:.8f}", f"{it.lon_deg:.8f}", f"{it.alt_m:.3f}",
                                 str(int(it.autocontinue))]))
    return "\n".join(rows) + "\n"


def format_yaml(items: list[m.MissionItem] | tuple[m.MissionItem, ...], site: m.Site) -> str:
    """Our YAML, positions in degrees (exact to the wire's 1e-7), altitudes above the
    surface. MissionFileError for an item the YAML format cannot say."""
    def num(x: float) -> float | int:
        return int(x) if x == int(x) and abs(x) < 1e9 else float(x)

    kinds = {cmd: kind for kind, (cmd, _) in _YAML_KINDS.items()}
    rows = []
    for k, it in enumerate(items):
        kind = kinds.get(it.command)
        if kind is None:
            raise MissionFileError(f"item {k}: command {it.command} has no YAML form")
        a: dict[str, float | int] = {}
        if it.command in m.POSITIONAL and not m.is_here(it):
            if it.lat_deg or it.lon_deg:
                a["lat"], a["lon"] = round(it.lat_deg, 7), round(it.lon_deg, 7)
            if it.command != m.NAV_LAND:
                h = it.alt_m - site.surface_alt_amsl_m if it.frame in m.AMSL_FRAMES else it.alt_m
                a["alt"] = num(round(h, 6))
        if it.command in (m.NAV_LOITER_TIME, m.NAV_DELAY):
            a["seconds"] = num(it.param1)
        if it.command == m.NAV_WAYPOINT:
            for key, x in (("hold", it.param1), ("radius", it.param2)):
                if math.isfinite(x) and x:
                    a[key] = num(x)
        if it.command == m.DO_JUMP:
            a["to"], a["repeat"] = num(it.param1), num(it.param2)
        if it.command == m.DO_CHANGE_SPEED:
            a["m_s"] = num(it.param2)
        heading = m.heading_deg(it) if it.command in m.POSITIONAL else None
        if heading is not None and math.isfinite(heading):
            a["yaw"] = num(0.0 if heading == 360.0 else heading)
        body = ", ".join(f"{key}: {value!r}" for key, value in a.items())
        rows.append(f"  - {kind}: {{{body}}}")
    return "mission:\n" + "\n".join(rows) + "\n"


def split_home(items: list[m.MissionItem], site: m.Site) -> tuple[list[m.MissionItem], bool]:
    """A downloaded list without ArduPilot's home slot (seq 0: a NAV_WAYPOINT in the GLOBAL
    frame at home), and whether it had one; DO_JUMP targets renumbered to match."""
    if not items:
        return items, False
    h = items[0]
    at_home = (abs(h.lat_deg - site.home_lat_deg) < 1e-6
               and abs(h.lon_deg - site.home_lon_deg) < 1e-6)
    return m.split_home_slot(items, at_home)


def read_wire(path: str | Path, site: m.Site) -> WireMission:
    """A mission file as it goes on the wire, not yet validated: QGC WPL 110 as written,
    QGC .plan (JSON) or our YAML, told by content."""
    from hauv.planfile import PlanError, parse_plan
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise MissionFileError(f"{p}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise MissionFileError(f"{p}: not a text file") from None
    head = text.lstrip()
    if head.startswith("QGC WPL"):
        return parse_wpl(text, str(p))
    if head.startswith("{"):
        try:
            return WireMission(tuple(parse_plan(text, str(p))))
        except PlanError as exc:
            raise MissionFileError(str(exc)) from None
    return _yaml_wire(text, site, str(p))


def read_items(path: str | Path, site: m.Site) -> list[m.MissionItem]:
    """The items a mission file has the vehicle fly (a WPL file's home slot left out), not
    yet validated."""
    wire = read_wire(path, site)
    try:
        return wire.flown()[0]
    except m.MissionError as exc:
        raise MissionFileError(f"{path}:{wire.where(exc.seq or 0)}: {exc.reason}") from None


def check(wire: WireMission, site: m.Site, name: str) -> m.Mission:
    """The mission the vehicle flies from these wire items, validated as it validates them;
    MissionFileError naming the file's line and item (its own seq) at fault."""
    try:
        flown, slot = wire.flown()
        try:
            mission = m.validate(flown, site)
        except m.MissionError as exc:
            if slot and exc.seq is not None:  # the file counts the home line
                raise m.MissionError(exc.seq + 1, exc.reason, exc.field) from None
            raise
    except m.MissionError as exc:
        if exc.seq is None:
            raise MissionFileError(f"{name}: {exc}") from None
        raise MissionFileError(f"{name}:{wire.where(exc.seq)}: {exc.reason}") from None
    return m.Mission(mission.items, home_slot=slot)


def load(path: str | Path, site: m.Site) -> m.Mission:
    """Read and validate a mission file (WPL, .plan or YAML, by content)."""
    return check(read_wire(path, site), site, str(path))


def dumps(items: list[m.MissionItem] | tuple[m.MissionItem, ...], path: str | Path,
          site: m.Site, home: m.Site | None = None) -> str:
    """The text of a mission file, in the format its extension names: .waypoints or .txt
    (QGC WPL 110), .plan (QGC), .yaml or .yml (ours). YAML's metres count from site (the
    local origin); the home line of a WPL or .plan is home (default: site)."""
    from hauv.planfile import format_plan
    ext = Path(path).suffix.lower()
    if ext in (".waypoints", ".txt", ".wpl"):
        return format_wpl(items, home or site)
    if ext == ".plan":
        return format_plan(items, home or site)
    if ext in (".yaml", ".yml"):
        return format_yaml(items, site)
    raise MissionFileError(f"{path}: unknown extension {ext or '(none)'!r}; use .waypoints, "
                           ".plan or .yaml")
