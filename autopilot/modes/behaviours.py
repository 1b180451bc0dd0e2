"""What each mode of the registry does: one class per mode, keyed by the registry's names.

A behaviour is made when its mode is entered and asked each tick for a Nav. It reads the pilot's
sticks, the GUIDED target or the mission through its ModeContext (the commander), and when its
job is done asks for another mode with a Handover in place of the Nav (DIVE -> DEPTH_HOLD,
BREACH -> POSHOLD). Pure.
"""

from __future__ import annotations

import math

from autopilot.modes.context import Handover, ModeContext
from autopilot.modes.land import Lander
from autopilot.modes.leg import GPS_SETTLE_S, Leg
from autopilot.modes.nav import Nav, PilotInput, VehicleState, wrap_pi

DEADBAND = 0.1  # of the throttle stick's half travel


class Behaviour:
    """Base: made on entry with the state at that moment."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        self.c, self.v = c, c.v
        self._last_t = st.time_s

    def dt(self, st: VehicleState) -> float:
        dt, self._last_t = st.time_s - self._last_t, st.time_s
        return max(0.0, dt)

    def update(self, st: VehicleState) -> Nav | Handover:
        raise NotImplementedError

    # pilot sticks
    def tilt(self, s: PilotInput) -> tuple[float, float]:
        t = math.radians(self.v["TILT_MAX_DEG"])
        return s.roll * t, s.pitch * t

    def climb(self, s: PilotInput) -> float | None:
        """Climb demand (m/s) off the throttle stick; None in the centre deadband."""
        x = 2.0 * (s.throttle - 0.5)
        if abs(x) < DEADBAND:
            return None
        return (x - math.copysign(DEADBAND, x)) / (1.0 - DEADBAND) * self.v["CLIMB_MAX_M_S"]


class Stabilize(Behaviour):
    """Pilot attitude and collective (throttle centre: hover thrust); yaw stick turns."""

    def update(self, st: VehicleState) -> Nav:
        s = self.c.sticks(st.time_s)
        return Nav(tilt_rp_rad=self.tilt(s), thrust_frac=s.throttle,
                   yaw_rate_rad_s=s.yaw * math.radians(self.v["PILOT_YAW_DEG_S"]))


class AltHold(Behaviour):
    """Pilot attitude; the throttle stick climbs or sinks, and centred it holds the height
    (hold_height_m if given: the target of the mode handing over, else where it is)."""

    def __init__(self, c: ModeContext, st: VehicleState,
                 hold_height_m: float | None = None) -> None:
        super().__init__(c, st)
        self.hold_h: float | None = st.height_m if hold_height_m is None else hold_height_m

    def update(self, st: VehicleState) -> Nav:
        s = self.c.sticks(st.time_s)
        yaw_rate = s.yaw * math.radians(self.v["PILOT_YAW_DEG_S"])
        climb = self.climb(s)
        if climb is not None:
            self.hold_h = None
            return Nav(tilt_rp_rad=self.tilt(s), climb_m_s=climb, yaw_rate_rad_s=yaw_rate)
        if self.hold_h is None:
            self.hold_h = st.height_m
        return Nav(tilt_rp_rad=self.tilt(s), height_m=self.hold_h, yaw_rate_rad_s=yaw_rate)


class DepthHold(AltHold):
    """ALT_HOLD under water: pilot attitude, depth held with the throttle stick centred."""


class PosHold(AltHold):
    """The sticks fly a velocity in the heading frame; centred, the position is held."""

    def __init__(self, c: ModeContext, st: VehicleState,
                 hold_height_m: float | None = None) -> None:
        super().__init__(c, st, hold_height_m)
        self.hold_ne: tuple[float, float] | None = None

    def update(self, st: VehicleState) -> Nav:
        s = self.c.sticks(st.time_s)
        yaw_rate = s.yaw * math.radians(self.v["PILOT_YAW_DEG_S"])
        climb = self.climb(s)
        if climb is None and self.hold_h is None:
            self.hold_h = st.height_m
        vert = dict(climb_m_s=climb) if climb is not None else dict(height_m=self.hold_h)
        if climb is not None:
            self.hold_h = None
        if abs(s.roll) > DEADBAND or abs(s.pitch) > DEADBAND:
            self.hold_ne = None
            vmax = self.v["VEL_MAX_M_S"]
            fwd, right = -s.pitch * vmax, s.roll * vmax
            cy, sy = math.cos(st.yaw_rad), math.sin(st.yaw_rad)
            vel = (cy * fwd - sy * right, sy * fwd + cy * right)
            return Nav(vel_ne_m_s=vel, yaw_rate_rad_s=yaw_rate, **vert)
        if self.hold_ne is None:
            if not st.in_water and st.gps_s < GPS_SETTLE_S:  # just surfaced: brake first
                return Nav(vel_ne_m_s=(0.0, 0.0), yaw_rate_rad_s=yaw_rate, **vert)
            self.hold_ne = st.pos_ne_m
        return Nav(pos_ne_m=self.hold_ne, yaw_rate_rad_s=yaw_rate, **vert)


class Land(Behaviour):
    """Descend at LAND_SPEED_M_S where it is (level: holding no position); the loop disarms
    on touchdown (a missed pad: autopilot.modes.land)."""

    def __init__(self, c: ModeContext, st: VehicleState, level: bool = False) -> None:
        super().__init__(c, st)
        self.level = level
        self.lander = Lander(self.v, *st.pos_ne_m, say=c.say, level=level)

    def update(self, st: VehicleState) -> Nav | Handover:
        nav = self.lander.update(st)
        if self.lander.misses and self.c.fs_mode == "LAND":  # a failsafe's landing missed
            # the pad: into the water, where the vehicle holds at the surface, rather than
            # hover until the battery is gone
            return Handover(nav, "SURFACE", "failsafe landing: the pad missed, into the water",
                            failsafe=True)
        return nav


class Guided(Behaviour):
    """Fly to the target the GCS gave (c.guided_target), else hold where it is."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st)
        self.leg: Leg | None = None
        self._target: tuple[float, float, float] | None = None
        self._hold: tuple[float, float, float] | None = None

    def update(self, st: VehicleState) -> Nav:
        target = self.c.guided_target
        if target is None:  # hold where GUIDED began, until told
            if self._hold is None:
                self._hold = (math.nan, math.nan, st.height_m)
            target = self._hold
        if self.leg is None or target is not self._target:  # a new target (NaN != NaN)
            self._target = target
            self.leg = Leg(self.c.leg_params, *target, speed_max_m_s=self.c.speed_max_m_s)
        self.leg.speed_max_m_s = self.c.speed_max_m_s  # DO_CHANGE_SPEED takes effect at once
        return self.leg.update(st)

    def reached(self, target: tuple[float, float, float]) -> bool:
        """Whether the leg to `target` (that very tuple: a takeoff's) has arrived."""
        return self._target is target and self.leg is not None and self.leg.arrived


class Auto(Behaviour):
    """Fly the mission from its current item."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st)
        self.runner = c.mission_runner()  # resumed as it was: speed, jump counts, last target

    def update(self, st: VehicleState) -> Nav:
        return self.runner.update(st)


class Rtl(Behaviour):
    """Home at RTL_ALT_M or higher if it is higher, but inside the altitude fence (breaching
    first if under water), then land: on the pad, unless DO_SET_HOME moved home (off the pad
    the landing misses and holds, as Lander says)."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st)
        v = self.v
        h = max(v["RTL_ALT_M"], st.height_m)
        if v["FENCE_ENABLE"]:
            h = min(h, v["FENCE_ALT_M"] - v["FENCE_MARGIN_M"])
        self.home_ne_m = c.home_ne_m  # a home set on the way counts from the next RTL
        self.leg = Leg(c.leg_params, *self.home_ne_m, h)
        self.lander: Lander | None = None

    def update(self, st: VehicleState) -> Nav:
        if self.lander is None:
            nav = self.leg.update(st)
            if not self.leg.arrived:
                return nav
            self.lander = Lander(self.v, *self.home_ne_m, say=self.c.say)
        return self.lander.update(st)


class Cruise(Behaviour):
    """The paper's horizontal mode: pitched CRUISE_PITCH_DEG nose-down, thrust along the
    heading, the depth of entry held; the yaw stick turns and the throttle stick changes the
    depth. The attitude loop works on the quaternion, so its axes are re-mapped by itself:
    a heading change is a turn about the world vertical, mostly the body's roll axis."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st)
        self.yaw, self.hold_h = st.yaw_rad, st.height_m

    def update(self, st: VehicleState) -> Nav:
        dt = self.dt(st)
        s = self.c.sticks(st.time_s)
        self.yaw = wrap_pi(self.yaw + s.yaw * math.radians(self.v["PILOT_YAW_DEG_S"]) * dt)
        climb = self.climb(s)
        if climb is not None:  # within the water, and not far from where it is
            h = min(-self.v["SURFACE_DEPTH_M"], max(-self.c.site.max_depth_m,
                                                    self.hold_h + climb * dt))
            self.hold_h = min(st.height_m + 0.5, max(st.height_m - 0.5, h))
        return Nav(height_m=self.hold_h, yaw_rad=self.yaw,
                   cruise_pitch_rad=math.radians(self.v["CRUISE_PITCH_DEG"]))


class Surface(Behaviour):
    """Rise to SURFACE_DEPTH_M, every rotor under water clear of the cut band, and stay."""

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st)
        self.here = st.pos_ne_m

    def update(self, st: VehicleState) -> Nav:
        return Nav(pos_ne_m=self.here, height_m=-self.v["SURFACE_DEPTH_M"])


class Crossing(Behaviour):
    """Straight through the surface with the cut to height_m, then hand over to `then`,
    holding that height."""

    then = ""
    done = ""

    def __init__(self, c: ModeContext, st: VehicleState, height_m: float) -> None:
        super().__init__(c, st)
        self.leg = Leg(c.leg_params, math.nan, math.nan, height_m)

    def update(self, st: VehicleState) -> Nav | Handover:
        nav = self.leg.update(st)
        leg = self.leg
        if leg.arrived:
            if leg.height_sp_m is not None and leg.height_sp_m > leg.target[2] + 0.01:
                # held off the floor the DVL sees: DEPTH_HOLD holds it there
                return Handover(nav, self.then, f"{self.done}: as deep as FLOOR_CLEAR_M lets it",
                                hold_height_m=leg.height_sp_m)
            return Handover(nav, self.then, self.done, hold_height_m=leg.target[2])
        return nav


class Dive(Crossing):
    """Down through the surface to c.dive_depth_m; then DEPTH_HOLD."""

    then, done = "DEPTH_HOLD", "DIVE: at depth"

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st, -c.dive_depth_m)


class Breach(Crossing):
    """Up through the surface to c.breach_alt_m; then POSHOLD."""

    then, done = "POSHOLD", "BREACH: at altitude"

    def __init__(self, c: ModeContext, st: VehicleState) -> None:
        super().__init__(c, st, c.breach_alt_m)


BEHAVIOURS: dict[str, type[Behaviour]] = {
    "STABILIZE": Stabilize, "ALT_HOLD": AltHold, "AUTO": Auto, "GUIDED": Guided, "RTL": Rtl,
    "LAND": Land, "POSHOLD": PosHold, "DEPTH_HOLD": DepthHold, "CRUISE": Cruise,
    "SURFACE": Surface, "DIVE": Dive, "BREACH": Breach,
}
