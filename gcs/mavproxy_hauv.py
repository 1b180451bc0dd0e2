"""A MAVProxy module that gives MAVProxy our mode names: `module load gcs.mavproxy_hauv`.

MAVProxy names a generic octorotor's modes from ArduCopter's table, so without this the water
modes go by number (`mode 33`) and show as `Mode(33)>`. MAVProxy's dialect (ardupilotmega)
has no AVAILABLE_MODES, so the names come from the one mode registry instead: `mode DIVE`,
`mode CRUISE`, `mode DEPTH_HOLD`, `mode BREACH`, `mode SURFACE` then work and the prompt shows
them. Only vehicles of MAV_TYPE_OCTOROTOR in this MAVProxy session are affected, and only
numbers ArduCopter does not use are added.
"""

from __future__ import annotations

from MAVProxy.modules.lib import mp_module
from pymavlink import mavutil

from hauv.modes import MODES


class HauvModule(mp_module.MPModule):
    def __init__(self, mpstate) -> None:
        super().__init__(mpstate, "hauv", "hybrid air-water vehicle: our mode names")
        octo = mavutil.mavlink.MAV_TYPE_OCTOROTOR
        table = dict(mavutil.AP_MAV_TYPE_MODE_MAP.get(octo, {}))
        added = {m.number: m.name for m in MODES if m.number not in table}
        mavutil.AP_MAV_TYPE_MODE_MAP[octo] = {**table, **added}  # a copy: ArduCopter's stays
        print("hauv: modes " + ", ".join(f"{n} {name}" for n, name in sorted(added.items())))


def init(mpstate) -> HauvModule:
    """MAVProxy's entry point for `module load`."""
    return HauvModule(mpstate)
