"""The commander: arming, the current mode, and every request a ground station can make.

Pure: each request takes the vehicle state (time on the sim clock) and returns a Reply; the
MAVLink link turns Replies into COMMAND_ACKs and STATUSTEXTs. Mode identity comes from the one
registry (hauv.modes), behaviour from autopilot.modes.behaviours: the commander is the
behaviours' ModeContext and carries out the Handovers they return. Parameter values are read
from the one table (autopilot.paramtable), in force as soon as they are set. Every mode's
demand is kept off the floor the DVL sees (autopilot.modes.floor: FLOOR_CLEAR_M), and the
vehicle says so when that stops a descent.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from autopilot import failsafe as fs
from autopilot import prearm
from autopilot.modes import floor
from autopilot.modes.auto import MissionRunner
from autopilot.modes.behaviours import BEHAVIOURS, DEADBAND, Behaviour, Guided
from autopilot.modes.context import Handover
from autopilot.modes.leg import LegParams
from autopilot.modes.nav import Nav, PilotInput, VehicleState
from autopilot.outer import horizontal_authority
from autopilot.paramtable import ParamTable, as_table
from hauv import mission as m
from hauv.modes import AIR, ARMABLE, WATER, ModeInfo, mode


@dataclass(frozen=True, slots=True)
class Reply:
    ok: bool
    reason: str = ""


OK = Reply(True)
IDLE = Nav()  # disarmed, or armed on the ground before a takeoff: rotors stopped
FLOOR_SAY_AGAIN_S = 5.0  # the floor's limit is said again once it has let go this long
FLOOR_SAY_CUT_M = 0.05  # ... and said once it cuts a depth target by more than this (m)
# the modes with requests of their own: the mission, the target, the depth
AUTO, GUIDED, DIVE = mode("AUTO"), mode("GUIDED"), mode("DIVE")
# the media a mode flies in, where its registry's (where it may be entered) do not say: a
# dive goes under water, a breach through to the air, a return to the pad; AUTO and GUIDED go
# where their targets are (checked per item and per target)
FLIES_IN = {"DIVE": (WATER,), "BREACH": (WATER, AIR), "RTL": (AIR,), "AUTO": (), "GUIDED": ()}


def flies_in(info: ModeInfo) -> tuple[str, ...]:
    """The media the mode flies in (a vehicle that cannot fly in one is refused it)."""
    return FLIES_IN.get(info.name, tuple(sorted(info.media)))


class Commander:
    """One boot's arming, mode and mission state; what outlives a boot is handed in: the
    parameter table, the sensor checks, the mission and the listeners."""

    def __init__(self, params: ParamTable | Mapping[str, Any],
                 checks: Callable[[], list[str]] | None = None,
                 mission: m.Mission | None = None,
                 listeners: list[Callable[[str, int], None]] | None = None) -> None:
        self.params = as_table(params)
        self.v = self.params.values
        self.site = m.site_from_values(self.v)
        self.leg_params = self.params.derived(LegParams.from_values)
        self._g_h_water = self.params.derived(lambda v: horizontal_authority(v, 1.0)[0])
        self.armed = False
        self.landed = True  # on the pad (or held) and not yet asked to fly
        self.mode: ModeInfo = GUIDED  # at boot: holds, once flying, until told
        self.behaviour: Behaviour | None = None
        self.mission = mission if mission is not None else m.Mission()
        self.mission_seq = 0
        self.runner: MissionRunner | None = None  # AUTO's, kept: AUTO resumes where it was
        self.guided_target: tuple[float, float, float] | None = None
        # a takeoff's GUIDED target until it is reached (before the arming: PX4's takeoff,
        # which waits for it); `taking_off` says whether it is what GUIDED flies now
        self.takeoff_target: tuple[float, float, float] | None = None
        self.home_ne_m: tuple[float, float] = (0.0, 0.0)  # RTL's landing point: the pad
        self.speed_max_m_s: float | None = None
        self._dive: tuple[float, int] | None = None  # a dive command's depth, table version
        self.events: deque[str] = deque(maxlen=64)  # the last messages, newest last
        # told each message and its MAV_SEVERITY (STATUSTEXT, the log)
        self.listeners = listeners if listeners is not None else []
        self.ready = False  # the estimator has converged (the loop says so each tick)
        self.checks = checks  # the autopilot's sensor checks (None: only the estimator's)
        self.fs_mode: str | None = None  # the mode the last failsafe switched to
        self._pilot: PilotInput | None = None
        # where the vehicle's rotors cannot fly it (medium -> why): refused there
        self.lacking = prearm.lacking_media(self.params.vehicle)
        self._floor_said: tuple | None = None  # what the floor's limit was last said for
        self._floor_s = -math.inf  # when it last limited a demand (sim s)

    @property
    def dive_depth_m(self) -> float:
        """DIVE's depth: a dive command's until a parameter is set, else DIVE_DEPTH_M."""
        d = self._dive
        if d is not None and d[1] == self.params.version:
            return d[0]
        return self.v["DIVE_DEPTH_M"]

    @property
    def breach_alt_m(self) -> float:
        return self.v["BREACH_ALT_M"]

    @property
    def taking_off(self) -> bool:
        """GUIDED on a takeoff's climb, or waiting on the ground for the arming that starts
        it (PX4's Takeoff mode)."""
        t = self.takeoff_target
        return (t is not None and self.mode is GUIDED
                and (not self.armed or self.guided_target is t))

    def mission_runner(self) -> MissionRunner:
        """AUTO's runner: the one AUTO left (speed, jump counts, last target as they were),
        unless the mission is another or it finished."""
        r = self.runner
        if r is None or r.mission is not self.mission or r.finished:
            r = self.runner = MissionRunner(self.mission, self.site, self.v, self.leg_params,
                                            self.mission_seq, say=self.say,
                                            home_ne_m=lambda: self.home_ne_m)
        return r

    def say(self, text: str, severity: int = fs.INFO) -> None:
        """Tell the ground station and the log (STATUSTEXT)."""
        self._event(text, severity)

    def _event(self, text: str, severity: int = fs.INFO) -> None:
        self.events.append(text)
        for fn in self.listeners:
            fn(text, severity)

    def failsafe(self, trip: fs.Trip, st: VehicleState) -> None:
        """Say a failsafe's trip (or clearing) and switch to the mode it asks for
        (failsafe.response), unless the vehicle is already in a stronger one: a failsafe's
        of a higher rank, or a landing (LAND over RTL: a landing is not climbed out of)."""
        self._event(trip.text, trip.severity)
        if trip.mode is None or not self.armed or self.landed:
            return
        to, level = fs.response(trip, self.fs_mode)
        here = self.mode
        if here.name == to and not (level and not getattr(self.behaviour, "level", True)):
            self.fs_mode = to
            return
        held = here.name == self.fs_mode or here.lands  # a failsafe's mode, or a landing
        if held and mode(to).failsafe_rank < here.failsafe_rank:
            return
        self.fs_mode = to
        self._switch(to, st, reason=f"failsafe: {trip.kind}",
                     **({"level": True} if level else {}))

    # what the loop calls
    def update(self, st: VehicleState, ready: bool) -> Nav:
        """This tick's demand (IDLE when disarmed or waiting on the ground)."""
        self.ready = ready
        if not self.armed:
            return IDLE
        if self.behaviour is None:
            self.behaviour = BEHAVIOURS[self.mode.name](self, st)
        if self.landed:
            if not self._wants_to_fly(st):
                return IDLE
            self.landed = False
        out = self.behaviour.update(st)
        t = self.takeoff_target
        if t is not None and isinstance(self.behaviour, Guided) and self.behaviour.reached(t):
            self.takeoff_target = None  # up: it holds there
        if self.runner is not None:
            self.mission_seq = self.runner.seq
        if isinstance(out, Handover):
            if out.failsafe:
                self.fs_mode = out.mode
            kw = {} if out.hold_height_m is None else {"hold_height_m": out.hold_height_m}
            self._switch(out.mode, st, reason=out.reason, **kw)
            return self._off_floor(out.nav, st)
        return self._off_floor(out, st)

    def _off_floor(self, nav: Nav, st: VehicleState) -> Nav:
        """nav kept off the floor the DVL sees (autopilot.modes.floor); the first time it
        stops a descent for this mode (and mission item, or target), the vehicle says why."""
        p = self.leg_params().floor
        lim = floor.limit_of(st, p)
        out, bit = floor.limit(nav, st, lim, p)
        out = floor.keep_lock(out, lim, p, self._g_h_water())
        if not bit or lim is None:
            return out
        again = st.time_s - self._floor_s > FLOOR_SAY_AGAIN_S
        self._floor_s = st.time_s
        sought = nav.height_m if nav.climb_m_s is None else None  # None: a sink demand
        if sought is not None and lim.height_m - sought <= FLOOR_SAY_CUT_M:
            return out
        seq = self.runner.flown_seq if self.mode is AUTO and self.runner is not None else None
        key = (self.mode.name, id(self.behaviour), seq, self.guided_target)
        if key == self._floor_said and not again:
            return out
        self._floor_said = key
        if seq is not None:
            what = f"mission item {seq + self.mission.wire_offset}'s"
        elif self.mode is GUIDED:
            what = "the GUIDED target's"
        else:
            what = f"{self.mode.name}'s"
        what += " descent" if sought is None else f" depth {-sought:.2f} m"
        self.say(f"Floor: {what} stopped at {-lim.height_m:.2f} m, FLOOR_CLEAR_M "
                 f"{p.clear_m:g} m over the floor the DVL sees {lim.floor_depth_m:.2f} m down",
                 fs.WARNING)
        return out

    def _wants_to_fly(self, st: VehicleState) -> bool:
        info = self.mode
        if info.manual_throttle:
            return self.sticks(st.time_s).throttle > 0.5 + 0.5 * DEADBAND
        if info is GUIDED:
            return self.guided_target is not None
        return info.takes_off

    def touchdown(self, st: VehicleState) -> None:
        """The loop saw a touchdown while landing: disarm, and finish a landing mission."""
        if self.mode is AUTO and self.runner is not None:
            self.runner.touchdown()
            self.mission_seq = self.runner.seq
        self.armed, self.landed = False, True
        self.behaviour, self.fs_mode = None, None
        self.guided_target = self.takeoff_target = None
        self._event("Landed: disarmed")

    def sticks(self, now_s: float) -> PilotInput:
        """The pilot's sticks, centred once MANUAL_CONTROL is older than PILOT_TIMEOUT_S."""
        p = self._pilot
        if p is None or now_s - p.time_s > self.v["PILOT_TIMEOUT_S"]:
            return PilotInput(now_s)
        return p

    def _switch(self, name: str, st: VehicleState, reason: str = "", **kw: Any) -> None:
        """Hand over to another mode without checks (a failsafe, or a behaviour finishing its
        job); kw go to the new behaviour (hold_height_m: the height to hold)."""
        self.mode = mode(name)
        self.takeoff_target = None
        self.behaviour = BEHAVIOURS[name](self, st, **kw)  # type: ignore[call-arg]
        self._event(f"Mode {name}" + (f" ({reason})" if reason else ""))

    # requests (from the ground station or the command line)
    def _medium(self, st: VehicleState) -> str:
        return WATER if st.in_water else AIR

    def prearm_failures(self) -> list[str]:
        """What would stop an arming now, whatever the mode (empty: all passed)."""
        if self.checks is not None:
            failed = self.checks()
        else:
            failed = [] if self.ready else ["estimator not ready (attitude and pressure "
                                            "reference)"]
        failed += prearm.param_failures(self.v)
        if self.mode is AUTO:
            failed += prearm.mission_failures(self.mission, self.site, self.v)
        return failed

    def arm(self, st: VehicleState) -> Reply:
        if self.armed:
            return OK
        failed = self.prearm_failures()
        if failed:
            return Reply(False, f"Arm: {failed[0]}")
        name = self.mode.name
        if not self.mode.armable or self._medium(st) not in self.mode.media:
            return Reply(False, f"Arm: not in {name}; use {', '.join(ARMABLE[:-1])} or "
                                f"{ARMABLE[-1]}")
        if self.mode is AUTO:
            self.mission_seq, self.runner = 0, None  # arming in AUTO starts the mission
        self.armed, self.landed = True, True
        self.behaviour = None
        self.guided_target = self.takeoff_target  # None, or the takeoff it waited for
        self._event("Armed")
        return OK

    def on_deck(self, st: VehicleState) -> bool:
        """Standing on the pad (or the pool floor): at rest at the height its feet give."""
        stand = self.v["leg_foot_z_m"]
        floor = -self.v["water_depth_m"] + stand
        resting = abs(st.climb_m_s) < 0.1
        return resting and (abs(st.height_m - stand) < 0.05 or abs(st.height_m - floor) < 0.1)

    def disarm(self, st: VehicleState, force: bool = False) -> Reply:
        if not self.armed:
            return OK
        if not (self.landed or force or self.on_deck(st)):
            return Reply(False, "Disarm: flying (use force to stop the rotors in flight)")
        self.armed, self.landed, self.behaviour = False, True, None
        self.guided_target, self.fs_mode, self.takeoff_target = None, None, None
        self._event("Disarmed")
        return OK

    def set_mode(self, name_or_number: str | int, st: VehicleState) -> Reply:
        try:
            info = mode(name_or_number)
        except KeyError as exc:
            return Reply(False, str(exc.args[0]))
        r = self._mode_check(info, st)
        if not r.ok:
            return r
        if info.name == self.mode.name and self.behaviour is not None:
            return OK
        self._enter(info, st)
        return OK

    def _mode_check(self, info: ModeInfo, st: VehicleState,
                    dive_depth_m: float | None = None) -> Reply:
        """Whether the mode may be entered here and now (nothing changes)."""
        medium = self._medium(st)
        if medium not in info.media:
            where = "under water" if medium == WATER else "in the air"
            return Reply(False, f"{info.name}: not available {where}")
        for need in flies_in(info):
            if need in self.lacking:
                return Reply(False, f"{info.name}: {self.lacking[need]}")
        if info is AUTO and not self.mission.items:
            return Reply(False, "AUTO: no mission loaded")
        if info is AUTO and (why := prearm.mission_failures(self.mission, self.site, self.v)):
            return Reply(False, f"AUTO: {why[0]}")
        if info is DIVE:
            depth = self.dive_depth_m if dive_depth_m is None else dive_depth_m
            if not st.in_water and self.site.over_pad(*st.pos_ne_m):
                return Reply(False, "DIVE: over the pad; move over open water")
            if depth > self.site.max_depth_m:
                return Reply(False, f"DIVE: {depth:.2f} m is too near the "
                                    f"{self.v['water_depth_m']:.1f} m floor")
            if self.site.sloped and st.pos_valid \
                    and depth > self.site.depth_allowed_m(*st.pos_ne_m):
                return Reply(False, f"DIVE: {depth:.2f} m is too near the charted floor here, "
                                    f"{self.site.floor_depth_m(*st.pos_ne_m):.2f} m deep")
        return OK

    def _enter(self, info: ModeInfo, st: VehicleState) -> None:
        """Into a mode that passed its checks: its behaviour now, or on leaving the ground."""
        if info is GUIDED:
            self.guided_target = None  # a new GUIDED holds where it is until told
        self.mode, self.takeoff_target = info, None
        self.behaviour = None if self.landed else BEHAVIOURS[info.name](self, st)
        self._event(f"Mode {info.name}")

    def takeoff(self, height_m: float, st: VehicleState, when_armed: bool = False) -> Reply:
        """Climb to height_m in GUIDED (NaN: TKOFF_ALT_M); when_armed: disarmed, the takeoff
        waits for the arming (PX4's, which QGroundControl arms after)."""
        if math.isnan(height_m):
            height_m = self.v["TKOFF_ALT_M"]
        if not (math.isfinite(height_m) and 0.3 <= height_m <= 100.0):
            return Reply(False, "Takeoff: altitude must be 0.3 to 100 m above the surface")
        if (why := prearm.outside_fences(height_m, self.v)) is not None:
            return Reply(False, f"Takeoff: {why}")
        if AIR in self.lacking:
            return Reply(False, f"Takeoff: {self.lacking[AIR]}")
        if not (self.armed or when_armed):
            return Reply(False, "Takeoff: not armed")
        if self.mode is not GUIDED:
            return Reply(False, "Takeoff: switch to GUIDED first")
        if st.in_water:  # a takeoff starts on the pad or the surface, not on the pool floor
            return Reply(False, f"Takeoff: under water ({-st.height_m:.2f} m deep): goto a "
                                "height or SURFACE brings it out")
        self.takeoff_target = (math.nan, math.nan, height_m)
        if self.armed:
            self.guided_target = self.takeoff_target
        return OK

    def goto(self, north_m: float, east_m: float, height_m: float, st: VehicleState) -> Reply:
        """A GUIDED target (height < 0: a depth), NaN north/east: where the vehicle is."""
        r = self.goto_check(north_m, east_m, height_m, st)
        if not r.ok:
            return r
        if self.mode is not GUIDED:
            return Reply(False, "Goto: switch to GUIDED first")
        self.guided_target, self.takeoff_target = (north_m, east_m, height_m), None
        return OK

    def goto_check(self, north_m: float, east_m: float, height_m: float,
                   st: VehicleState) -> Reply:
        """Whether goto() would take the target once in GUIDED (armed, in range, inside the
        fences); nothing changes."""
        if not math.isfinite(height_m) or not all(math.isfinite(x) or math.isnan(x)
                                                  for x in (north_m, east_m)):
            return Reply(False, "Goto: target not finite")
        if math.isnan(north_m) != math.isnan(east_m):
            return Reply(False, "Goto: give north and east, or neither")
        if height_m < -self.site.max_depth_m:
            return Reply(False, "Goto: below the pool floor")
        if (why := prearm.outside_fences(height_m, self.v)) is not None:
            return Reply(False, f"Goto: {why}")
        if (why := self.lacking.get(prearm.medium_of_height(height_m))) is not None:
            return Reply(False, f"Goto: {why}")
        n, e = st.pos_ne_m if math.isnan(north_m) else (north_m, east_m)
        if self.site.sloped and -height_m > self.site.depth_allowed_m(n, e):
            return Reply(False, f"Goto: below the charted floor there, "
                                f"{self.site.floor_depth_m(n, e):.2f} m deep")
        if math.hypot(n, e) > m.MAX_RANGE_M:
            return Reply(False, f"Goto: {math.hypot(n, e):.0f} m from home, beyond "
                                f"{m.MAX_RANGE_M:.0f} m")
        if height_m < 0.0 and not st.in_water and self.site.over_pad(n, e):
            return Reply(False, "Goto: a dive there would land on the pad")
        if not self.armed:
            return Reply(False, "Goto: not armed")
        return OK

    def dive(self, depth_m: float, st: VehicleState) -> Reply:
        """DIVE to depth_m (m below the surface), and later DIVEs too until a parameter set."""
        if not (math.isfinite(depth_m) and depth_m >= 0.2):
            return Reply(False, "Dive: depth must be at least 0.2 m")
        r = self._mode_check(DIVE, st, depth_m)
        if not r.ok:
            return r
        self._dive = (depth_m, self.params.version)
        if not (self.mode is DIVE and self.behaviour is not None):
            self._enter(DIVE, st)
        return OK

    def set_home(self, north_m: float, east_m: float, st: VehicleState) -> Reply:
        """Move home, where RTL (and a mission's RTL item) lands, to (north_m, east_m) from
        the local origin (NaN, NaN: where the vehicle is). Only the return point moves: the
        local origin, the surface's altitude datum and the fences stay at the pad, so the
        altitude is the surface's and none is taken. Off the pad a landing there misses and
        holds (Lander). An RTL already flying goes on to the home it set out for."""
        if math.isnan(north_m) and math.isnan(east_m):
            if not st.pos_valid:
                return Reply(False, "Home: no position estimate to set it from")
            north_m, east_m = st.pos_ne_m
        if not (math.isfinite(north_m) and math.isfinite(east_m)):
            return Reply(False, "Home: give latitude and longitude (or use the current "
                                "position)")
        far = math.hypot(north_m, east_m)
        if far > m.MAX_RANGE_M:
            return Reply(False, f"Home: {far:.0f} m from the pad, beyond {m.MAX_RANGE_M:.0f} m")
        self.home_ne_m = (north_m, east_m)
        where = ("on the pad" if self.site.over_pad(north_m, east_m, margin_m=0.0)
                 else "off the pad: RTL will hover there after its landing misses")
        self._event(f"Home set: N {north_m:.1f} E {east_m:.1f} m ({where})")
        return OK

    def change_speed(self, speed_m_s: float) -> Reply:
        """The horizontal speed limit (m/s) for GUIDED and AUTO legs, from now on: -1 keeps
        it, -2 (or 0) goes back to the tuned maximum (VEL_MAX_M_S)."""
        if speed_m_s == -1.0:
            return OK
        if speed_m_s in (-2.0, 0.0):
            speed = None
        elif math.isfinite(speed_m_s) and 0.1 <= speed_m_s <= 50.0:
            speed = speed_m_s
        else:
            return Reply(False, "Speed: 0.1 to 50 m/s (-1: no change, -2: default)")
        self.speed_max_m_s = speed
        if self.runner is not None:
            self.runner.set_speed(speed)
        return OK

    def manual(self, pilot: PilotInput) -> None:
        self._pilot = pilot

    def set_mission(self, mission: m.Mission) -> Reply:
        """Replace the mission (already validated); refused while AUTO flies it, or with an
        item outside the fences or in a medium the vehicle cannot fly in (the first named)."""
        if self.mode is AUTO and self.armed and not self.landed:
            return Reply(False, "Mission: AUTO is flying the current one; change mode first")
        for failed in (prearm.mission_fence_failures(mission, self.site, self.v),
                       prearm.mission_medium_failures(mission, self.site, self.lacking)):
            if failed:
                more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
                return Reply(False, f"Mission: {failed[0]}{more}")
        self.mission, self.mission_seq, self.runner = mission, 0, None
        return OK

    def start_mission(self, st: VehicleState) -> Reply:
        """Arm if needed and fly the mission from its first item (MISSION_START)."""
        if not self.mission.items:
            return Reply(False, "Mission: none loaded")
        if self.mode is not AUTO and self._medium(st) not in AUTO.media:
            return Reply(False, "Mission: AUTO is not available here")
        if not self.armed:
            before = self.mode
            self.mode = AUTO
            r = self.arm(st)
            if not r.ok:
                self.mode = before
                return r
            self._event("Mode AUTO")
            return OK
        r = self._mode_check(AUTO, st)
        if not r.ok:  # refused: flying on as before, in the mode it was
            return r
        self.mission_seq, self.runner = 0, None
        self._enter(AUTO, st)  # a fresh AUTO, even in AUTO
        return OK
