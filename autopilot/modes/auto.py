"""AUTO: fly a mission (hauv.mission) item by item. Pure: time comes in the vehicle state.

Navigation items fly a Leg (so a waypoint below the surface dives, and a long leg under water
cruises); NAV_LOITER_TIME and a waypoint's hold time wait at the target; NAV_DELAY waits where
it is; DO_JUMP repeats; DO_CHANGE_SPEED sets the horizontal speed limit; NAV_LAND and
NAV_RETURN_TO_LAUNCH end with a landing. After the last item it holds where it is. The legs
read their parameters in force each tick (leg_params), so a set takes effect mid-mission.

A leg whose depth the floor's clearance (FLOOR_CLEAR_M, while the DVL sees the floor) does not
allow is flown at the clearance; once at its point there (the horizontal part done, still,
upright) it counts as reached, the vehicle says how far above its depth, and the mission goes
on, as a survey over a floor higher than planned would: the next item may be shallower, and
each is held off the floor the same way.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from autopilot.modes.land import Lander
from autopilot.modes.leg import Leg, LegParams
from autopilot.modes.nav import Nav, VehicleState
from hauv import mission as m


class MissionRunner:
    def __init__(self, mission: m.Mission, site: m.Site, v: Mapping[str, Any],
                 leg_params: Callable[[], LegParams], start_seq: int = 0,
                 say: Callable[[str], None] = lambda _text: None,
                 home_ne_m: Callable[[], tuple[float, float]] = lambda: (0.0, 0.0)) -> None:
        """home_ne_m: where a NAV_RETURN_TO_LAUNCH item lands (north, east m from the local
        origin), asked when the item begins."""
        self.say, self.home_ne_m = say, home_ne_m
        self.mission, self.site, self.v = mission, site, v
        self.leg_params = leg_params
        self.seq = start_seq
        self.reached: deque[int] = deque(maxlen=256)  # items reached, latest last
        self.reached_total = 0  # how many, ever (a link sends MISSION_ITEM_REACHED for each)
        self.finished = False
        self.lander: Lander | None = None
        self._jumps_left: dict[int, int] = {}
        self._leg: Leg | None = None
        self._wait_until: float | None = None
        self._speed: float | None = None
        self._hold: Leg | None = None
        self._last_target: tuple[float, float, float] | None = None  # of the last leg flown
        self.flown_seq: int | None = None  # the item whose demand the last update gave

    @property
    def current(self) -> m.MissionItem | None:
        items = self.mission.items
        return items[self.seq] if 0 <= self.seq < len(items) else None

    def _reach(self, seq: int) -> None:
        self.reached.append(seq)
        self.reached_total += 1

    def go_to(self, seq: int) -> None:
        """Fly item seq next (MISSION_SET_CURRENT), from where the vehicle is."""
        self.seq = seq
        self._leg = None

    def set_speed(self, speed_m_s: float | None) -> None:
        """A new horizontal speed limit (None: the tuned one), the current leg included."""
        self._speed = speed_m_s
        if self._leg is not None:
            self._leg.speed_max_m_s = speed_m_s

    def _leg_to(self, target: tuple[float, float, float]) -> Leg:
        """A leg to target; its NaN parts ('here') are the last leg's target, if any: a
        loiter after a waypoint holds that waypoint, not wherever the vehicle has drifted."""
        last = self._last_target
        if last is not None:
            target = tuple(t if not math.isnan(t) else lt  # type: ignore[assignment]
                           for t, lt in zip(target, last, strict=True))
        leg = Leg(self.leg_params, *target, speed_max_m_s=self._speed)
        return leg

    def _next(self, st: VehicleState) -> None:
        if self._leg is not None and self._leg.phase is not None:
            self._last_target = self._leg.target
        self._reach(self.seq)
        self.seq += 1
        self._leg, self._wait_until = None, None

    def update(self, st: VehicleState) -> Nav:
        """This tick's demand: the current item's, moving on to the next as each is done."""
        for _ in range(len(self.mission) + 1):  # DO_ items take no time: run them at once
            item = self.current
            self.flown_seq = self.seq if item is not None else None
            if item is None:
                self.finished = True
                if self._hold is None:
                    self._hold = Leg(self.leg_params, math.nan, math.nan, st.height_m)
                return self._hold.update(st)
            if item.command == m.DO_JUMP:
                left = self._jumps_left.setdefault(self.seq, int(item.param2))
                if left == 0:
                    self._next(st)
                    continue
                if left > 0:
                    self._jumps_left[self.seq] = left - 1
                self._reach(self.seq)
                self.seq = int(item.param1)
                self._leg = None
                continue
            if item.command == m.DO_CHANGE_SPEED:
                if item.param2 != -1.0:  # -1: no change
                    self._speed = item.param2 if item.param2 > 0.0 else None
                self._next(st)
                continue
            return self._fly(item, st)
        return Nav(pos_ne_m=st.pos_ne_m, height_m=st.height_m)  # a loop of DO_ items only

    def _fly(self, item: m.MissionItem, st: VehicleState) -> Nav:
        cmd = item.command
        if cmd == m.NAV_DELAY:
            if self._leg is None:
                self._leg = self._leg_to((math.nan, math.nan, math.nan))
                self._wait_until = st.time_s + item.param1
            nav = self._leg.update(st)
            if st.time_s >= self._wait_until:  # type: ignore[operator]
                self._next(st)
            return nav
        if cmd in (m.NAV_LAND, m.NAV_RETURN_TO_LAUNCH):
            return self._land(item, st)
        if self._leg is None:
            self._leg = self._leg_to(m.local_target(item, self.site))
        nav = self._leg.update(st)
        heading = m.heading_deg(item)
        if heading is not None and nav.yaw_rad is None:  # the item's heading
            nav = replace(nav, yaw_rad=math.radians(heading))
        if self._leg.arrived:
            hold = item.param1 if cmd in (m.NAV_WAYPOINT, m.NAV_LOITER_TIME) else 0.0
            hold = hold if math.isfinite(hold) else 0.0  # a waypoint's NaN: no hold
            if self._wait_until is None:
                self._wait_until = st.time_s + hold
            if st.time_s >= self._wait_until:
                leg = self._leg
                if leg.height_sp_m is not None and leg.height_sp_m > leg.target[2] + 0.01:
                    self.say(f"Mission: item {self.seq + self.mission.wire_offset} reached "
                             f"{leg.height_sp_m - leg.target[2]:.2f} m above its depth, held "
                             "off the floor (FLOOR_CLEAR_M); on to the next")
                self._next(st)
        return nav

    def _land(self, item: m.MissionItem, st: VehicleState) -> Nav:
        """To the landing point in the air (home for RTL: the pad unless DO_SET_HOME moved
        it), then down until touchdown."""
        if self._leg is None:
            if item.command == m.NAV_RETURN_TO_LAUNCH:
                n, e = self.home_ne_m()
            else:
                n, e, _ = m.local_target(item, self.site)
            self._leg = self._leg_to((n, e, max(self.v["RTL_ALT_M"], st.height_m)))
        if self.lander is None:
            nav = self._leg.update(st)
            if not self._leg.arrived:
                return nav
            n, e, _ = self._leg.target
            self.lander = Lander(self.v, n, e, self.say)
        return self.lander.update(st)

    def touchdown(self) -> None:
        """The vehicle has landed: a landing item is done, and with it the mission."""
        if self.lander is not None:
            self._reach(self.seq)
            self.seq = len(self.mission)
            self.finished = True

