"""Which parts of the tick run in which sensor frame: the autopilot's multi-rate schedule.

The rate loop, the allocation, the per-rotor medium and the interface cut run every frame
(ArduCopter's FAST_TASKs, PX4's mc_rate_control on every gyro sample); the attitude loop
every ATT_LOOP_HZ frame. The slow groups each run every `period` frames, counted at
LOOP_RATE_HZ (ArduPilot's SCHED_LOOP_RATE): the horizontal estimator at EST_HOR_HZ (PX4's
EKF2 predicts every EKF2_PREDICT_US, an integer number of IMU samples), the commander
(failsafes, modes, mission, floor keeping) at CMD_LOOP_HZ (PX4's commander, 100 Hz) and the
position, velocity and height loops at POS_LOOP_HZ (PX4's mc_pos_control at the local
position's rate, ArduCopter's run_nav_updates at 50 Hz). Frames are numbered from 1.

Two rules make it a schedule: no frame runs more than one slow group (a frame's cost stays
bounded), and the autopilot's slow groups run only on odd frames: the even ones are the
ground-station link's (its telemetry). So each slow group's period is an even whole number
of frames and its offset odd, and two groups meet in no frame (offsets unequal modulo the
greatest common divisor of their periods). A rate set that allows no such offsets is
refused (`check`). Pure: no clocks, only the declared rates.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from params import ParamError

ESTIMATOR, COMMANDER, POSITION = "estimator", "commander", "position"
# the slow groups and their rates, in the order a frame's data flows through them: the
# offsets are given in this order, each the first that is free, so at the default rates the
# estimator runs first, then the commander on its estimate, then the outer loops
GROUPS = ((ESTIMATOR, "EST_HOR_HZ"), (COMMANDER, "CMD_LOOP_HZ"), (POSITION, "POS_LOOP_HZ"))
FRAME_RATE = "LOOP_RATE_HZ"
ATTITUDE_RATE = "ATT_LOOP_HZ"
NAMES = frozenset({FRAME_RATE, ATTITUDE_RATE, *(p for _, p in GROUPS)})  # what a set may move
TOL = 1e-6  # a period this near a whole number of frames is one


class ScheduleError(ParamError):
    """A set of rates that cannot be scheduled: the reason names the parameters."""


@dataclass(frozen=True, slots=True)
class Group:
    """A slow group: it runs in the frames where frame % period_frames == offset_frames."""

    name: str
    param: str
    rate_hz: float
    period_frames: int
    offset_frames: int

    def runs(self, frame: int) -> bool:
        return frame % self.period_frames == self.offset_frames


@dataclass(frozen=True, slots=True)
class Schedule:
    """The groups' frames, and for each frame of one cycle (frame % len(slots)) the slow group
    it runs (None: none) and whether the attitude loop runs in it."""

    loop_hz: float
    groups: tuple[Group, ...]
    att_period_frames: int
    att_offset_frames: int
    slots: tuple[tuple[str | None, bool], ...]

    def at(self, frame: int) -> tuple[str | None, bool]:
        """(the slow group of frame, the attitude loop runs in it)."""
        return self.slots[frame % len(self.slots)]

    def group(self, name: str) -> Group:
        return next(g for g in self.groups if g.name == name)


def period_frames(param: str, rate_hz: float, loop_hz: float) -> int:
    """The whole number of frames at loop_hz a rate_hz loop runs every (ScheduleError if it
    is none, or faster than the frames)."""
    if not rate_hz > 0.0:
        raise ScheduleError(f"{param} {rate_hz:g} Hz: a rate must be above 0")
    p = loop_hz / rate_hz
    k = round(p)
    if k < 1:
        raise ScheduleError(f"{param} {rate_hz:g} Hz is faster than the {loop_hz:g} Hz "
                            f"frames ({FRAME_RATE})")
    if abs(p - k) > TOL * p:
        raise ScheduleError(f"{param} {rate_hz:g} Hz is not a whole number of {loop_hz:g} Hz "
                            f"frames ({p:.3g})")
    return k


def suggest(values: Mapping[str, Any], param: str, most: int = 2) -> list[float]:
    """The rates of param nearest its value in values that the schedule would keep, the
    others as they are (at most `most`, fastest first)."""
    loop_hz = float(values[FRAME_RATE])
    if param == FRAME_RATE:
        return []
    p = loop_hz / float(values[param])
    fits = []
    for k in sorted(range(1, 4 * math.ceil(p) + 8), key=lambda k: (abs(k - p), k)):
        if check({**values, param: loop_hz / k}) is None:
            fits.append(loop_hz / k)
            if len(fits) == most:
                break
    return sorted(fits, reverse=True)


def _offsets(periods: list[int]) -> list[int] | None:
    """Odd offsets, one per period, no two meeting in a frame: the first found trying each
    group in turn from the lowest offset (the first fixed at 1: shifting every offset by an
    even number of frames changes nothing), or None."""
    chosen: list[int] = []

    def place(i: int) -> bool:
        if i == len(periods):
            return True
        p = periods[i]
        for o in range(1, 2 if i == 0 else p, 2):
            if all((o - oj) % math.gcd(p, pj) for oj, pj in zip(chosen, periods)):
                chosen.append(o)
                if place(i + 1):
                    return True
                chosen.pop()
        return False
    return chosen if place(0) else None


def _why_not(values: Mapping[str, Any], periods: list[int]) -> str:
    """Why groups of these periods cannot each have odd frames of their own."""
    rates = ", ".join(f"{param} {values[param]:g}" for _, param in GROUPS)
    share = sum(2.0 / p for p in periods)
    if share > 1.0:
        why = f"they would take {share:.0%} of the odd frames"
    else:
        pairs = [(i, j) for i in range(len(periods)) for j in range(i + 1, len(periods))
                 if math.gcd(periods[i], periods[j]) == 2]
        why = "no offsets keep them apart"
        if pairs:
            i, j = pairs[0]
            why = (f"{GROUPS[i][1]} every {periods[i]} frames and {GROUPS[j][1]} every "
                   f"{periods[j]} always meet on an odd frame")
    return f"{rates} Hz: no way to give each its own odd frames ({why}): change one"


def make(values: Mapping[str, Any]) -> Schedule:
    """The schedule of the declared rates (values: the parameter table's), or ScheduleError
    saying why there is none."""
    loop_hz = float(values[FRAME_RATE])
    periods = []
    for _, param in GROUPS:
        rate = float(values[param])
        p = period_frames(param, rate, loop_hz)
        if p % 2:
            what = "every frame" if p == 1 else f"every {p} frames"
            raise ScheduleError(
                f"{param} {rate:g} Hz runs {what}, even ones too: a slow group runs every even "
                f"number of frames ({loop_hz:g} Hz over 2, 4, 6 ...), on odd frames only (the "
                "even ones are the link's)")
        periods.append(p)
    offsets = _offsets(periods)
    if offsets is None:
        raise ScheduleError(_why_not(values, periods))
    att_p = period_frames(ATTITUDE_RATE, float(values[ATTITUDE_RATE]), loop_hz)
    groups = tuple(Group(name, param, float(values[param]), p, o)
                   for (name, param), p, o in zip(GROUPS, periods, offsets, strict=True))
    pos = groups[-1]
    att_o = pos.offset_frames % att_p  # the attitude loop runs after the outer loops' runs
    cycle = math.lcm(att_p, *periods)
    slots = []
    for f in range(cycle):
        ran = [g.name for g in groups if g.runs(f)]
        assert len(ran) <= 1 and (not ran or f % 2 == 1), (ran, f)
        slots.append((ran[0] if ran else None, f % att_p == att_o))
    return Schedule(loop_hz, groups, att_p, att_o, tuple(slots))


def check(values: Mapping[str, Any]) -> str | None:
    """Why the rates in values cannot be scheduled, or None if they can."""
    try:
        make(values)
    except ScheduleError as exc:
        return str(exc)
    return None
