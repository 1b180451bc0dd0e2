"""Failsafes: what each one watches, when it trips, what the vehicle does about it. Pure.

The loop hands in a Watch each tick (sim time) and gets back the Trips that happened; the
commander acts on them and says them. Link silences come in as measured by the links on the
wall clock, since ground stations and the simulator live in wall time. Every threshold and
action is a parameter (params/autopilot.yaml, `failsafe`): 0 report only, 1 RTL, 2 LAND. Under
water an RTL surfaces first (it breaches where it is, then flies home) and a LAND becomes
SURFACE: the vehicle is heavier than the water it displaces, so it holds at the surface.

Severities are MAVLink's (MAV_SEVERITY), which are syslog's: this module imports no pymavlink.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hauv import media

EMERGENCY, ALERT, CRITICAL, ERROR, WARNING, NOTICE, INFO = range(7)

GCS, SIM, BATT_LOW, BATT_CRT = "gcs", "sim", "battery low", "battery critical"
FENCE_ALT, FENCE_DEPTH, CROSSING, EKF = "altitude fence", "depth fence", "crossing", "estimator"
GRAVE = frozenset({SIM, BATT_CRT})  # HEARTBEAT system_status EMERGENCY, the rest CRITICAL

CROSS_SETTLE_S = 1.0


@dataclass(frozen=True, slots=True)
class Watch:
    """What the failsafes look at, once a tick."""

    time_s: float  # sim clock
    flying: bool  # armed and off the ground
    in_water: bool  # the CG below the surface (estimated)
    height_m: float  # above the surface; negative: a depth
    medium: str  # hauv.media AIR, CROSSING or WATER, from the rotors' wet states
    across: str | None  # the mode asks for the other side of the surface: WATER or AIR
    battery_v: float  # bus voltage; NaN before the first ESC telemetry
    gcs_silent_s: float | None  # wall s since the last GCS heartbeat; None: never heard
    gps_refused_s: float  # how long the estimator has refused GPS (0: it has not)
    estimate_finite: bool
    baro_unfused_s: float = 0.0  # how long the pressure has been implausible, not fused
    wet: tuple[bool, ...] = ()  # each rotor's medium as estimated (for the crossing's text)


@dataclass(frozen=True, slots=True)
class Trip:
    """A failsafe tripped (mode: what to switch to, None: report only) or cleared."""

    kind: str
    text: str
    severity: int
    mode: str | None = None
    cleared: bool = False


def action_mode(code: int, in_water: bool) -> str | None:
    """The mode of an action parameter's value (0 report, 1 RTL, 2 LAND) in this medium."""
    if code == 1:
        return "RTL"
    if code == 2:
        return "SURFACE" if in_water else "LAND"
    return None


def response(trip: Trip, fs_mode: str | None) -> tuple[str | None, bool]:
    """The mode a trip switches to while fs_mode (a failsafe's) is in force, and whether it
    flies level (no position to hold: the estimate is not trusted). A stuck breach while a
    failsafe flies home ends at the surface (SURFACE), not back down where it came from."""
    to = trip.mode
    if trip.kind == CROSSING and to == "DIVE" and fs_mode in ("RTL", "LAND"):
        to = "SURFACE"
    return to, trip.kind == EKF and to == "LAND"


@dataclass(slots=True)
class _Crossing:
    """A crossing under way: since when, to which side (hauv.media AIR or WATER), the CG's
    nearest to that side so far (m above the surface), tripped, and since when every rotor has
    been on the asked side (None: not)."""

    since_s: float
    to: str
    best_m: float
    done: bool = False
    off_s: float | None = None

    def why(self, w: Watch) -> str:
        """What is not done, for the STATUSTEXT."""
        wet, n = sum(w.wet), len(w.wet)
        if self.to == media.AIR:
            rotors = f"{wet} of {n} rotors still wet, " if n else ""
            return (f"to the air: {rotors}the CG at most {abs(self.best_m):.2f} m "
                    f"{'above' if self.best_m >= 0.0 else 'under'} the surface")
        rotors = f"{n - wet} of {n} rotors still dry, " if n else ""
        return (f"into the water: {rotors}the CG at least {abs(self.best_m):.2f} m "
                f"{'above' if self.best_m >= 0.0 else 'under'} the surface")


class Failsafes:
    """Which failsafes are active (kind -> sim time it tripped) and what each waits on."""

    def __init__(self, v: Mapping[str, Any]) -> None:
        self.v = v
        self.active: dict[str, float] = {}
        self._below: dict[str, float] = {}  # battery thresholds: since when below
        self._gcs_waiting = False  # lost under water: waiting for the surface
        self._air_since: float | None = None
        self._cross: _Crossing | None = None  # the crossing under way
        self.sim_silent_s = 0.0

    @property
    def grave(self) -> bool:
        return any(k in GRAVE for k in self.active)

    def _trip(self, kind: str, now_s: float, text: str, severity: int,
              mode: str | None = None) -> Trip:
        self.active[kind] = now_s
        return Trip(kind, f"Failsafe: {text}", severity, mode)

    def _clear(self, kind: str, text: str) -> Trip | None:
        if self.active.pop(kind, None) is None:
            return None
        return Trip(kind, f"Failsafe cleared: {text}", NOTICE, cleared=True)

    def update(self, w: Watch) -> list[Trip]:
        """This tick's trips and clearings (usually none)."""
        out: list[Trip | None] = [self._gcs(w), *self._battery(w), *self._fences(w),
                                  self._crossing(w), self._estimator(w)]
        return [t for t in out if t is not None]

    def _gcs(self, w: Watch) -> Trip | None:
        v = self.v
        self._air_since = None if w.in_water else (
            w.time_s if self._air_since is None else self._air_since)
        timeout = v["FS_GCS_TIMEOUT_S"]
        lost = w.gcs_silent_s is not None and w.gcs_silent_s > timeout
        if not lost:
            self._gcs_waiting = False
            return self._clear(GCS, "ground station heard again")
        if not (v["FS_GCS_ENABLE"] and w.flying):
            return None
        if GCS in self.active and not self._gcs_waiting:
            return None
        silent = f"no ground station for {w.gcs_silent_s:.0f} s"
        if w.in_water:
            if GCS not in self.active:
                self._gcs_waiting = True
                return self._trip(GCS, w.time_s, f"{silent} under water (expected): going on, "
                                  f"returning if still lost {timeout:g} s after surfacing",
                                  WARNING)
            return None
        if self._gcs_waiting and w.time_s - (self._air_since or w.time_s) < timeout:
            return None  # surfaced: the radio gets its chance to reconnect
        self._gcs_waiting = False
        mode = action_mode(v["FS_GCS_ACTION"], False)
        return self._trip(GCS, w.time_s, f"{silent}: {mode or 'report only'}", CRITICAL, mode)

    def _battery(self, w: Watch) -> list[Trip | None]:
        v = self.v
        out: list[Trip | None] = []
        for kind, volt, act, sev in ((BATT_LOW, v["BATT_LOW_V"], v["BATT_FS_LOW_ACT"], WARNING),
                                     (BATT_CRT, v["BATT_CRT_V"], v["BATT_FS_CRT_ACT"],
                                      EMERGENCY)):
            if kind in self.active:
                if not w.flying and w.battery_v >= volt:  # a new battery, on the ground
                    self._below.pop(kind, None)
                    out.append(self._clear(kind, f"battery {w.battery_v:.2f} V"))
                continue
            if not (volt > 0.0 and w.battery_v < volt):  # NaN: no telemetry yet
                self._below.pop(kind, None)
                continue
            since = self._below.setdefault(kind, w.time_s)
            if w.time_s - since >= v["BATT_LOW_S"]:
                mode = action_mode(act, w.in_water) if w.flying else None
                out.append(self._trip(kind, w.time_s, f"{kind}: {w.battery_v:.2f} V, under "
                                      f"{volt:g} V for {v['BATT_LOW_S']:g} s"
                                      + (f": {mode}" if mode else ""), sev, mode))
        return out

    def _fences(self, w: Watch) -> list[Trip | None]:
        v = self.v
        margin = v["FENCE_MARGIN_M"]
        out: list[Trip | None] = []
        for kind, over, limit in ((FENCE_ALT, w.height_m, v["FENCE_ALT_M"]),
                                  (FENCE_DEPTH, -w.height_m, v["FENCE_DEPTH_M"])):
            if kind in self.active:
                if over < limit - margin or not v["FENCE_ENABLE"]:
                    out.append(self._clear(kind, f"back inside the {kind}"))
            elif v["FENCE_ENABLE"] and w.flying and over > limit:
                mode = action_mode(v["FENCE_ACTION"], w.in_water)
                word = "height" if kind == FENCE_ALT else "depth"
                out.append(self._trip(kind, w.time_s, f"{kind} breached: {word} {over:.2f} m, "
                                      f"limit {limit:g} m" + (f": {mode}" if mode else ""),
                                      CRITICAL, mode))
        return out

    def _crossing(self, w: Watch) -> Trip | None:
        """A crossing begins at the surface: the mode asks for the side the CG is not on
        (across) and the rotors are split between the media or the CG is within
        FS_CROSS_BAND_M of the surface. It goes on while the mode asks for that side and not
        every rotor is there, wherever the vehicle goes meanwhile: a vehicle bouncing off
        the surface, falling back, or bobbing at it with every rotor in the cut band (a
        layer that crosses together) is still in the same crossing. It is over once every
        rotor has been on the asked side (or the mode has stopped asking) for CROSS_SETTLE_S.
        Not done within FS_CROSS_S, it trips once. After a trip the way back is the same
        crossing: it does not trip again."""
        v = self.v
        c = self._cross
        if c is None:
            if not (w.flying and w.across is not None
                    and (w.across == media.WATER) != w.in_water
                    and (w.medium == media.CROSSING
                         or abs(w.height_m) < v["FS_CROSS_BAND_M"])):
                return None
            c = self._cross = _Crossing(w.time_s, w.across, w.height_m)
        elif not w.flying:
            return self._cross_over()
        elif w.across is not None and (w.across == c.to or c.done):
            c.to, c.off_s = w.across, None  # not there yet (or, tripped, on its way back)
        elif w.across is not None:  # turned back before it tripped: a crossing of its own
            self._cross = None
            return self._cross_over() or self._crossing(w)
        else:  # every rotor on the asked side, or the mode no longer asks for it
            c.off_s = w.time_s if c.off_s is None else c.off_s
            if w.time_s - c.off_s >= CROSS_SETTLE_S:
                return self._cross_over()
            return None
        c.best_m = max(c.best_m, w.height_m) if c.to == media.AIR else min(c.best_m,
                                                                           w.height_m)
        limit = v["FS_CROSS_S"]
        if c.done or limit <= 0.0 or w.time_s - c.since_s < limit:
            return None
        c.done = True
        mode = None
        if v["FS_CROSS_ACTION"] == 1:
            mode = "DIVE" if c.to == media.AIR else "BREACH"
        back = {"BREACH": "back up into the air", "DIVE": "back down into the water"}
        return self._trip(CROSSING, w.time_s, f"surface crossing not done in {limit:g} s "
                          f"({c.why(w)}): " + back.get(mode or "", "report only"),
                          CRITICAL, mode)

    def _cross_over(self) -> Trip | None:
        self._cross = None
        return self._clear(CROSSING, "the crossing is over")

    def _estimator(self, w: Watch) -> Trip | None:
        v = self.v
        bad = (not w.estimate_finite or w.gps_refused_s >= v["FS_EKF_S"]
               or w.baro_unfused_s >= v["FS_EKF_S"])
        if not bad:
            return self._clear(EKF, "estimator takes GPS again (reset to it if it had "
                                    "refused it EST_GPS_RESET_S)")
        if EKF in self.active:
            return None
        if not w.estimate_finite:
            what = "an estimate is not finite"
        elif w.baro_unfused_s >= v["FS_EKF_S"]:
            what = f"barometer implausible for {w.baro_unfused_s:.1f} s (height on the IMU alone)"
        else:
            what = (f"GPS refused for {w.gps_refused_s:.1f} s (over {v['EST_GPS_GATE_M']:g} m "
                    "from the estimate)")
        mode = None
        if v["FS_EKF_ACTION"] == 1 and w.flying:
            mode = "SURFACE" if w.in_water else "LAND"
        return self._trip(EKF, w.time_s, f"estimator diverged: {what}"
                          + (f": {mode}" if mode else ""), CRITICAL, mode)

    def sim_link(self, silent_s: float, now_s: float) -> Trip | None:
        """The simulator link, checked on the wall clock between frames (silent_s: since the
        last sensor frame, NaN before the first)."""
        self.sim_silent_s = silent_s
        if math.isnan(silent_s):
            return None
        if silent_s <= self.v["FS_SIM_TIMEOUT_S"]:
            return self._clear(SIM, "simulator link back")
        if SIM in self.active:
            return None
        then = "; disarmed" if self.v["FS_SIM_ACTION"] == 1 else \
            "; control resumes when frames return"
        return self._trip(SIM, now_s, f"simulator link lost: no sensor frame for "
                          f"{silent_s:.2f} s; rotors stopped" + then, EMERGENCY)
