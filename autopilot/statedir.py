"""`--state-dir DIR`: what the autopilot keeps across restarts, written atomically (a temporary
file, fsync, rename, fsync of the directory), so that a kill at any moment leaves either the old
file or the new one: the parameters a ground station set (DIR/params.yaml, only the values
that differ from the declarations) and the last accepted mission (DIR/mission.json, the items
as the wire carried them, NaN as null, and whether it came with ArduPilot's home slot).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import yaml

import params
from hauv import mission as msn


class StateDir:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)

    @property
    def params_file(self) -> Path:
        return self.path / "params.yaml"

    def load_params(self) -> dict[str, Any]:
        """The saved parameter values ({} if none); ParamError if the file is damaged."""
        if not self.params_file.exists():
            return {}
        return params.load_file(self.params_file)

    def save_params(self, values: dict[str, Any]) -> None:
        text = ("# parameters set from a ground station; hauv-autopilot --state-dir reads it\n"
                + yaml.safe_dump(dict(sorted(values.items())), default_flow_style=False))
        write_atomic(self.params_file, text)

    @property
    def mission_file(self) -> Path:
        return self.path / "mission.json"

    def save_mission(self, mission: msn.Mission) -> None:
        write_atomic(self.mission_file, _items_json(mission))

    def load_mission(self, site: msn.Site) -> msn.Mission | None:
        """The saved mission, validated again (None if there is none); StateError if it is
        damaged or no longer valid."""
        if not self.mission_file.exists():
            return None
        try:
            items, home_slot = _items_from(json.loads(self.mission_file.read_text()))
            mission = msn.validate(items, site)
        except (ValueError, KeyError, TypeError) as exc:  # MissionError is a ValueError
            raise StateError(f"{self.mission_file}: {exc}") from None
        return msn.Mission(mission.items, home_slot)


class StateError(ValueError):
    """A state file that cannot be read back; the message names it."""


def _num(x: float) -> float | None:
    return None if math.isnan(x) else x


def _items_json(mission: msn.Mission) -> str:
    rows = [{"command": it.command, "frame": it.frame,
             "params": [_num(it.param1), _num(it.param2), _num(it.param3), _num(it.param4)],
             "lat_deg": it.lat_deg, "lon_deg": it.lon_deg, "alt_m": it.alt_m,
             "autocontinue": it.autocontinue} for it in mission.items]
    return json.dumps({"home_slot": mission.home_slot, "items": rows}, indent=1) + "\n"


def _items_from(doc: dict) -> tuple[list[msn.MissionItem], bool]:
    items = []
    for r in doc["items"]:
        p = [math.nan if x is None else float(x) for x in r["params"]]
        items.append(msn.MissionItem(int(r["command"]), int(r["frame"]), *p,
                                     float(r["lat_deg"]), float(r["lon_deg"]),
                                     float(r["alt_m"]), bool(r["autocontinue"])))
    return items, bool(doc.get("home_slot", False))


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    dfd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dfd)
    finally:
        os.close(dfd)
