"""A ground station's side of a SITL flight: upload a mission file over MAVLink as a user's
ground station would, start it, wait for the landing and say how it ended."""

from __future__ import annotations

import time
from dataclasses import dataclass

from gcs.actions import read_mission, site
from gcs.client import GcsError, Vehicle
from hauv.ports import HOST
from sitl.launcher import Sitl


@dataclass(frozen=True)
class Outcome:
    """How a flown mission ended, as the vehicle's MISSION_CURRENT says it."""

    completed: bool
    current: int  # the wire's current item (the last one once complete)
    total: int  # items on the wire
    why: str = ""  # a mission abandoned in flight: the mode it left AUTO for, and the reason

    def __bool__(self) -> bool:
        return self.completed

    @property
    def progress(self) -> str:
        """Items done of the total: all of them once complete, else the current one's index."""
        return f"{self.total if self.completed else self.current}/{self.total}"


def ground_station(key: bytes | None = None) -> tuple[Vehicle, int]:
    """The flight's own ground station (signing with key, if given) and its port: bound now,
    on a loopback port the kernel picks, before the autopilot is told to send there (a port
    found free and bound later can be taken meanwhile by any other socket on the machine)."""
    v = Vehicle(f"udpin:{HOST}:0", timeout_s=15.0, key=key)
    port = v.conn.port.getsockname()[1]
    v.url = f"udpin:{HOST}:{port}"
    return v, port


def fly(sitl: Sitl, mission: str, v: Vehicle, auto: bool, timeout_s: float) -> Outcome:
    """Upload the mission over MAVLink as the ground station v (ground_station(); the caller
    closes it); with auto, start it and wait for the landing. Truthy if it completed."""
    from pymavlink.dialects.v20 import development as mav

    def alive() -> None:
        sitl.run_for(0.0)  # keep the tlog going
        sitl.check()

    v.wait(lambda: "HEARTBEAT" in v.last and "ATTITUDE" in v.last, "the vehicle's telemetry",
           each=alive, every_s=0.1)
    wire = read_mission(mission, site(v))  # against the vehicle's own home
    v.mission_upload(wire.items, seq0_current=wire.seq0_current)
    flown = len(wire.flown()[0])
    print(f"hauv-sitl: uploaded {flown} items from {mission}", flush=True)
    if not auto:
        return Outcome(False, 0, len(wire.items))
    end = time.monotonic() + 20.0
    while True:  # the estimator needs its boot calibration before the arming
        v.wait(lambda: "SYS_STATUS" in v.last, "SYS_STATUS", each=alive, every_s=0.1)
        try:
            v.command(mav.MAV_CMD_MISSION_START)
            break
        except GcsError:
            if time.monotonic() > end:
                raise
            v.pump(0.3)
            alive()
    print("hauv-sitl: mission started", flush=True)
    v.wait(lambda: v.armed, "the armed heartbeat", each=alive, every_s=0.1)
    auto_mode = v.last["HEARTBEAT"].custom_mode  # AUTO, which the start switched to

    def left_auto() -> bool:  # a failsafe took over: the mission will not go on
        return v.armed and v.last["HEARTBEAT"].custom_mode != auto_mode

    v.wait(lambda: not v.armed or sitl.sim_done or left_auto(), "the landing",
           timeout_s=timeout_s, each=alive, every_s=0.1)
    flying = v.armed  # the sim reached its --duration with the vehicle still flying
    cur = v.request(mav.MAVLINK_MSG_ID_MISSION_CURRENT, "MISSION_CURRENT")  # complete?
    why = ""
    if left_auto():
        said = [t for t in v.texts if t.startswith("Failsafe")] or v.texts
        why = (f"the vehicle left AUTO for {v.mode_name(v.last['HEARTBEAT'].custom_mode)}"
               + (f": {said[-1]}" if said else ""))
    return Outcome(not flying and cur.mission_state == mav.MISSION_STATE_COMPLETE, cur.seq,
                   cur.total, why)
