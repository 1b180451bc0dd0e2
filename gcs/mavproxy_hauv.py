"""A MAVProxy module that gives MAVProxy our mode names: `module load gcs.mavproxy_hauv`.

MAVProxy names a generic octorotor's modes from ArduCopter's table, so without this the water
modes go by number (`mode 33`) and show as `Mode(33)>`. MAVProxy's dialect (ardupilotmega)
has no AVAILABLE_MODES, so the names come from the one mode registry instead: `mode DIVE`,
`mode CRUISE`, `mode DEPTH_HOLD`, `mode BREACH`, `mode SURFACE` then work and the prompt shows
them. Only multirotor vehicles (the MAV_TYPEs MAVProxy names with ArduCopter's modes: ours is
the one of its rotor count) in this MAVProxy session are affected, and only numbers
ArduCopter does not use are added.

Under the px4 identity MAVProxy uses pymavlink's PX4 table (POSCTL, LOITER, MISSION, ...).
This module adds the water modes to it by the same names (PX4 main modes 20 to 24, shown by
name at the prompt, not as UNKNOWN), and lets `mode NAME` send what the table holds: pymavlink
2.4's set_mode_px4 is handed the table's (base_mode, main, sub) and packs it as one float, so
MAVProxy 1.8 cannot switch a PX4 vehicle's mode by name without it ("required argument is not a
float").
"""

from __future__ import annotations

from MAVProxy.modules.lib import mp_module
from pymavlink import mavutil

from hauv.modes import MODES, PX4_FACES, px4_main_sub

PX4_OWN_MAIN = 20  # our modes' PX4 main modes start here (hauv.modes)


def _px4_names() -> dict[int, str]:
    """Our modes' PX4 main modes -> their registry names."""
    return {px4_main_sub(f.custom_mode)[0]: f.mode for f in PX4_FACES
            if px4_main_sub(f.custom_mode)[0] >= PX4_OWN_MAIN}


def _patch_px4() -> None:
    """pymavlink's PX4 mode table and decoder know our modes; set_mode_px4 takes its rows."""
    names = _px4_names()
    for main, name in names.items():
        mavutil.px4_map[name] = (mavutil.mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, main, 0)
    interpret = mavutil.interpret_px4_mode
    if not getattr(interpret, "hauv", False):
        def interpret_px4_mode(base_mode: int, custom_mode: int) -> str:
            main = (custom_mode >> 16) & 0xFF
            return names[main] if main in names else interpret(base_mode, custom_mode)
        interpret_px4_mode.hauv = True  # type: ignore[attr-defined]
        mavutil.interpret_px4_mode = interpret_px4_mode
    send = mavutil.mavfile.set_mode_px4
    if not getattr(send, "hauv", False):
        def set_mode_px4(self, mode, custom_mode=0, custom_sub_mode=0):  # type: ignore[no-untyped-def]
            if isinstance(mode, tuple):  # a px4_map row: (base_mode, main, sub)
                mode, custom_mode, custom_sub_mode = mode
            return send(self, mode, custom_mode, custom_sub_mode)
        set_mode_px4.hauv = True  # type: ignore[attr-defined]
        mavutil.mavfile.set_mode_px4 = set_mode_px4  # type: ignore[method-assign]


class HauvModule(mp_module.MPModule):
    def __init__(self, mpstate) -> None:
        super().__init__(mpstate, "hauv", "hybrid air-water vehicle: our mode names")
        copter = mavutil.mode_mapping_acm
        added = {m.number: m.name for m in MODES if m.number not in copter}
        for t, table in list(mavutil.AP_MAV_TYPE_MODE_MAP.items()):
            if table is copter:  # each multirotor type (ours follows the rotor count)
                mavutil.AP_MAV_TYPE_MODE_MAP[t] = {**table, **added}  # ArduCopter's stays
        print("hauv: modes " + ", ".join(f"{n} {name}" for n, name in sorted(added.items())))
        _patch_px4()
        print("hauv: PX4 modes " + ", ".join(f"{name} ({main})"
                                             for main, name in sorted(_px4_names().items())))


def init(mpstate) -> HauvModule:
    """MAVProxy's entry point for `module load`."""
    return HauvModule(mpstate)
