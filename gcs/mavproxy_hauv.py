"""A MAVProxy module that gives MAVProxy our mode names: `module load gcs.mavproxy_hauv`.

MAVProxy names a generic octorotor's modes from ArduCopter's table, so without this the water
modes go by number (`mode 33`) and show as `Mode(33)>`. MAVProxy's dialect (ardupilotmega)
has no AVAILABLE_MODES, so the names come from the one mode registry instead: `mode DIVE`,
`mode CRUISE`, `mode DEPTH_HOLD`, `mode BREACH`, `mode SURFACE` then work and the prompt shows
them. Only multirotor vehicles (the MAV_TYPEs MAVProxy names with ArduCopter's modes: ours is
the one of its rotor count) in this MAVProxy session are affected, and only numbers
ArduCopter does not use are added.
"""

from __future__ import annotations

from MAVProxy.modules.lib import mp_module
from pymavlink import mavutil

from hauv.modes import MODES


class HauvModule(mp_module.MPModule):
    def __init__(self, mpstate) -> None:
        super().__init__(mpstate, "hauv", "hybrid air-water vehicle: our mode names")
        copter = mavutil.mode_mapping_acm
        added = {m.number: m.name for m in MODES if m.number not in copter}
        for t, table in list(mavutil.AP_MAV_TYPE_MODE_MAP.items()):
            if table is copter:  # each multirotor type (ours follows the rotor count)
                mavutil.AP_MAV_TYPE_MODE_MAP[t] = {**table, **added}  # ArduCopter's stays
        print("hauv: modes " + ", ".join(f"{n} {name}" for n, name in sorted(added.items())))


def init(mpstate) -> HauvModule:
    """MAVProxy's entry point for `module load`."""
    return HauvModule(mpstate)
