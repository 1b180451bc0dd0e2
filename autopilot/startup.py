"""The autopilot process's start: waiting for the simulator's first frame (SimWait), and what
the command line asked for at the start (--height, --auto) with the end of an --auto run
(StartUp). Pure: wall time comes in as an argument or a clock."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable


class SimWait:
    """Until the simulator's first frame, on the wall clock: say so after SAY_S and again every
    AGAIN_S (hauv-sim says the same of the autopilot), and with a limit (> 0) give up once it
    has passed. Pure: the time and whether a frame has come are passed in."""

    SAY_S, AGAIN_S = 2.0, 10.0

    def __init__(self, url: str, limit_s: float, t0_s: float, why: str = "") -> None:
        self.url, self.limit_s, self.t0_s, self.why = url, limit_s, t0_s, why
        self._say_s = t0_s + self.SAY_S
        self.gave_up = False

    def __call__(self, now_s: float, heard: bool) -> str | None:
        """The line to print now, if any; gave_up is set with the last one."""
        if heard or self.gave_up:
            return None
        waited = now_s - self.t0_s
        if self.limit_s > 0 and waited >= self.limit_s:
            self.gave_up = True
            return (f"no simulator on {self.url} within {self.limit_s:g} s (--sim-timeout)"
                    + (f"; {self.why}" if self.why else "")
                    + ": start hauv-sim, or give --sim-timeout 0 to wait for ever")
        if now_s >= self._say_s:
            self._say_s = now_s + self.AGAIN_S
            return f"no HIL_SENSOR for {waited:.0f} s: waiting for the simulator on {self.url}"
        return None


class StartUp:
    """What the command line asked for, done on the first tick the pre-arm checks pass (or,
    WAIT_S after the first frame in wall time or after the estimator is ready in sim time,
    whichever comes first, refused with the reason); and the commander's messages printed as
    they come. With --auto, the run ends (`ended`, and `on_end` is called) once the mission
    has flown and the vehicle disarmed: END_S of sim time later, or as soon as the simulator
    stops (`sim_gone`: a simulator run with --stop-on-disarm ends first); and at once when the
    start is refused or a failsafe takes the armed vehicle out of AUTO (not completed).
    clock: monotonic wall seconds."""

    WAIT_S = 20.0
    END_S = 2.0  # sim s after the disarm: the ground stations see the vehicle disarmed

    def __init__(self, ap, height_m: float | None, auto: bool,
                 clock: Callable[[], float] = time.monotonic,
                 on_end: Callable[[], None] = lambda: None) -> None:
        self.ap, self.height_m, self.auto, self.clock = ap, height_m, auto, clock
        self.on_end = on_end
        self.done = height_m is None and not auto
        self.ended = False
        self._flew = False
        self.disarmed_s: float | None = None  # sim s of the disarm that ended the mission
        self._ready_s: float | None = None
        self._first_wall_s: float | None = None
        self._ticks = 0
        ap.commander.listeners.append(self.say)

    @property
    def completed(self) -> bool:
        c = self.ap.commander
        return bool(c.mission) and c.mission_seq >= len(c.mission)

    def sim_gone(self) -> None:
        """The simulator has stopped sending frames: after the mission's disarm, the end."""
        if self.disarmed_s is not None:
            self._end()

    def _end(self, why: str = "disarmed") -> None:
        if not self.ended:
            self.ended = True
            self.say(("mission complete" if self.completed else "mission not completed")
                     + f", {why}: --auto ends here")
            self.on_end()

    def __call__(self, _out) -> None:
        c, st = self.ap.commander, self.ap.state
        if self.auto and self.done and st is not None:
            if c.armed and self._flew and c.mode.name != "AUTO":  # a failsafe took over
                self._end(f"out of AUTO in flight ({c.mode.name})")
            elif c.armed:
                self._flew, self.disarmed_s = True, None
            elif self._flew:
                if self.disarmed_s is None:
                    self.disarmed_s = st.time_s
                elif st.time_s - self.disarmed_s >= self.END_S:
                    self._end()
            return
        if self.done or st is None:
            return
        if self._first_wall_s is None:
            self._first_wall_s = self.clock()
        self._ticks += 1
        if self._ticks % 10:  # the checks every 10th frame: they are not free
            return
        late = self.clock() - self._first_wall_s >= self.WAIT_S  # a slow sim: wall time
        if not c.ready and not late:
            return
        if c.ready and self._ready_s is None:
            self._ready_s = st.time_s
        if not late and c.prearm_failures() and st.time_s - self._ready_s < self.WAIT_S:
            return
        self.done = True
        if self.auto:
            r = c.start_mission(st)
            if not r.ok:  # nothing will fly: said below, then the end
                print(f"hauv-autopilot: {r.reason}", file=sys.stderr, flush=True)
                self._end("the start refused")
                return
        else:
            r = c.arm(st)
            if r.ok and self.height_m is not None:
                r = (c.takeoff(self.height_m, st) if self.height_m > 0.3
                     else c.goto(math.nan, math.nan, self.height_m, st))
        if not r.ok:
            print(f"hauv-autopilot: {r.reason}", file=sys.stderr, flush=True)

    def say(self, text: str, _severity: int = 6) -> None:
        st = self.ap.state
        t = st.time_s if st is not None else 0.0
        print(f"hauv-autopilot: t={t:.2f} {text}", file=sys.stderr, flush=True)
