"""External navigation aids (a DVL, an acoustic fix, a companion's odometry) gated and fused
into the horizontal estimate, as PX4's EKF2 and ArduPilot's EKF3 take external vision.

Each aid is checked in turn: its kind enabled (EV_CTRL's bits), its sigma in range, measured
within EV_MAX_AGE_S of the last sensor frame (EV_POS_MAX_AGE_S for a position: an acoustic fix
comes late; EV_DELAY_S before its stamp), no more often than EV_RATE_HZ per source and kind,
and within its innovation gate (EV_VEL_GATE, EV_POS_GATE sigmas of the aid's and the estimate's
errors together). An accepted aid corrects the estimate as it was when the aid was measured (a
history as long as the oldest aid taken) and the correction is carried to now. The gain is a
scalar Kalman filter's per kind: the estimate's variance grows between aids (EV_ACC_NSE,
EV_VEL_NSE) and shrinks with each, against the aid's own sigma. A velocity correction moves the
vehicle model's velocity too (under water the estimate leans on it). While GPS is fresh it
keeps priority: aids are checked and held on standby, not fused. A source is in use from its
first accepted aid, dropped once nothing was accepted for twice the age its kinds may have (PX4
stops vision after twice its 200 ms interval). A range to the floor is not fused into the
height (the pressure measures that to millimetres under water): it is kept, tilt-corrected, as
the height above the floor. Pure: times are arguments.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from autopilot.estimation.horizontal import HorizontalFilter
from autopilot.messages import PositionAid, RangeAid, VelocityAid

POSITION, VELOCITY, RANGE = 1, 4, 16  # EV_CTRL's bits
KINDS = {POSITION: "position", VELOCITY: "velocity", RANGE: "floor range"}
DROP_AGES = 2.0  # a source is dropped after this many of its kinds' longest age
VEL_VAR_MAX = 1.0  # m^2/s^2: the estimate's velocity variance is never taken as larger
POS_VAR_MAX = 1.0e4  # m^2


@dataclass(frozen=True, slots=True)
class ExtNavParams:
    """EV_* of params/autopilot.yaml, and where a body-frame velocity is measured: the DVL's
    mount in body FRD (m from the CG: the vehicle's dvl_x_m, dvl_y_m, dvl_z_m), whose own
    velocity is the CG's plus omega x r."""

    ctrl: int = POSITION | VELOCITY | RANGE
    delay_s: float = 0.0
    max_age_s: float = 0.2
    pos_max_age_s: float = 1.0
    rate_hz: float = 50.0
    vel_sigma_max: float = 1.0
    pos_sigma_max: float = 5.0
    vel_gate: float = 3.0
    pos_gate: float = 5.0
    acc_nse: float = 0.1
    vel_nse: float = 0.05
    lever_frd_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def from_values(cls, v: Mapping[str, Any]) -> ExtNavParams:
        return cls(int(v["EV_CTRL"]), v["EV_DELAY_S"], v["EV_MAX_AGE_S"], v["EV_POS_MAX_AGE_S"],
                   v["EV_RATE_HZ"], v["EV_VEL_SIG_MAX"], v["EV_POS_SIG_MAX"],
                   v["EV_VEL_GATE"], v["EV_POS_GATE"], v["EV_ACC_NSE"], v["EV_VEL_NSE"],
                   (v["dvl_x_m"], v["dvl_y_m"], v["dvl_z_m"]))


@dataclass(frozen=True, slots=True)
class Verdict:
    """What became of one aid: fused, or why not (standby: checked, GPS has priority)."""

    accepted: bool
    reason: str = ""
    standby: bool = False


@dataclass(frozen=True, slots=True)
class SourceState:
    """One sender of aids, for telemetry: in use (an aid accepted lately) since
    since_s (sim s), the kinds it sent, what it had accepted and refused, the last refusal."""

    source: str
    kinds: tuple[str, ...]
    in_use: bool
    standby: bool
    since_s: float | None
    last_accepted_s: float | None
    accepted: int
    refused: int
    last_refusal: str


class _Source:
    __slots__ = ("kinds", "since_s", "last_s", "last_standby_s", "accepted", "refused",
                 "last_refusal", "in_use", "_last_kind_s")

    def __init__(self) -> None:
        self.kinds: set[int] = set()
        self.since_s: float | None = None
        self.last_s: float | None = None  # sim s of the last accepted aid (of any kind)
        self.last_standby_s: float | None = None
        self.accepted = self.refused = 0
        self.last_refusal = ""
        self.in_use = False
        self._last_kind_s: dict[int, float] = {}  # per kind: the last accepted aid's time


class ExtNav:
    """The gate, the fusion, the history it corrects and the sources' states."""

    def __init__(self, p: ExtNavParams) -> None:
        self.p = p
        self.sources: dict[str, _Source] = {}
        # per tick: (t, pos n e, vel n e, body -> NED rows 0 and 1, r22, the corrections so
        # far: pos n e, vel n e, then r20, r21 and the body rates p q r); a past estimate is
        # its entry plus the corrections since: (t, pos, vel, rows 0 and 1, r22, r20, r21,
        # p, q, r)
        self._hist: deque[tuple[float, ...]] = deque()
        self._corr = [0.0, 0.0, 0.0, 0.0]
        self._var = {VELOCITY: VEL_VAR_MAX, POSITION: POS_VAR_MAX}  # the estimate's, per axis
        self._var_s: dict[int, float | None] = {VELOCITY: None, POSITION: None}
        self.floor_m: float | None = None  # height above the floor (m), from the last range
        self.floor_s: float | None = None
        self.last_pos_s: float | None = None  # the last accepted position aid (sim s)
        self.last_vel_s: float | None = None

    def age_s(self, kind: int) -> float:
        """The oldest an aid of this kind may be (s)."""
        return self.p.pos_max_age_s if kind == POSITION else self.p.max_age_s

    def drop_s(self, src: _Source) -> float:
        """How long a source may go without an accepted aid before it is dropped (s)."""
        return DROP_AGES * max((self.age_s(k) for k in src.kinds), default=self.p.max_age_s)

    def record(self, t_s: float, hor: HorizontalFilter, rot: tuple[float, ...],
               rate_frd_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
        """Keep this tick's estimate (and attitude: rot, body -> NED row-major; the body
        rates) for aids measured in the past."""
        h = self._hist
        keep_s = max(self.p.max_age_s, self.p.pos_max_age_s) + self.p.delay_s
        c = self._corr
        p, v = hor.pos_ne_m, hor.vel_ne_m_s
        h.append((t_s, p[0], p[1], v[0], v[1], rot[0], rot[1], rot[2], rot[3], rot[4], rot[5],
                  rot[8], c[0], c[1], c[2], c[3], rot[6], rot[7], *rate_frd_rad_s))
        while h and h[0][0] < t_s - keep_s:
            h.popleft()

    def _past(self, t_s: float) -> tuple[float, ...] | None:
        """The recorded entry at or just before t_s (the oldest if t_s is older), corrected
        since; None with no history."""
        h = self._hist
        if not h:
            return None
        e = h[0]
        for x in reversed(h):
            if x[0] <= t_s:
                e = x
                break
        c = self._corr
        return (e[0], e[1] + c[0] - e[12], e[2] + c[1] - e[13], e[3] + c[2] - e[14],
                e[4] + c[3] - e[15], *e[5:12], *e[16:21])

    def _variance(self, kind: int, t_s: float, gps_s: float | None) -> float:
        """The estimate's variance per axis for a kind at t_s: grown since its last aid (or
        GPS fix, with GPS's own error then)."""
        p = self.p
        last = self._var_s[kind]
        nse, cap = (p.acc_nse, VEL_VAR_MAX) if kind == VELOCITY else (p.vel_nse, POS_VAR_MAX)
        var = self._var[kind]
        if gps_s is not None and (last is None or gps_s > last):
            last, var = gps_s, (0.05 if kind == VELOCITY else 0.3) ** 2
        if last is None:
            return cap
        return min(cap, var + nse * nse * max(0.0, t_s - last))

    def _source(self, name: str) -> _Source:
        s = self.sources.get(name)
        if s is None:
            s = self.sources[name] = _Source()
        return s

    def refuse(self, source: str, reason: str) -> Verdict:
        """Count a refusal (the decoder's or the gate's) against its source."""
        s = self._source(source)
        s.refused += 1
        s.last_refusal = reason
        return Verdict(False, reason)

    def take(self, aid: VelocityAid | PositionAid | RangeAid, now_s: float,
             hor: HorizontalFilter, gps_fresh: bool) -> Verdict:
        """Gate one aid against the estimate at now_s (the last sensor frame's time) and, if
        it passes and GPS is not fresh, fuse it into hor."""
        p = self.p
        kind = (VELOCITY if isinstance(aid, VelocityAid)
                else POSITION if isinstance(aid, PositionAid) else RANGE)
        src = self._source(aid.source)
        src.kinds.add(kind)
        if not p.ctrl & kind:
            return self.refuse(aid.source, f"{KINDS[kind]} not enabled (EV_CTRL {p.ctrl})")
        t = aid.time_s - p.delay_s
        if now_s - t > self.age_s(kind):
            return self.refuse(aid.source, f"stale: measured {now_s - t:.3f} s ago")
        last = src._last_kind_s.get(kind)
        if last is not None and t <= last:
            return self.refuse(aid.source, "not newer than the last")
        if last is not None and t - last < 1.0 / p.rate_hz - 1e-9:
            return self.refuse(aid.source, f"over {p.rate_hz:g} Hz")
        past = self._past(t)
        if kind == RANGE:
            return self._range(aid, src, t, past, now_s)  # type: ignore[arg-type]
        if kind == VELOCITY:
            sigma, bound, gate = aid.sigma_m_s, p.vel_sigma_max, p.vel_gate  # type: ignore
        else:
            sigma, bound, gate = aid.sigma_m, p.pos_sigma_max, p.pos_gate  # type: ignore
        if not 0.0 < sigma < bound:
            return self.refuse(aid.source, f"sigma {sigma:g} not in (0, {bound:g})")
        if past is None:
            return self.refuse(aid.source, "no estimate yet")
        if kind == VELOCITY:
            vx, vy, vz = aid.vel_m_s  # type: ignore[union-attr]
            if aid.body_frd:  # type: ignore[union-attr]
                r00, r01, r02, r10, r11, r12 = past[5:11]
                wp, wq, wr = past[14:17]
                rx, ry, rz = p.lever_frd_m  # the sensor point's velocity less omega x r
                vx, vy, vz = vx - (wq * rz - wr * ry), vy - (wr * rx - wp * rz), \
                    vz - (wp * ry - wq * rx)
                meas = (r00 * vx + r01 * vy + r02 * vz, r10 * vx + r11 * vy + r12 * vz)
            else:
                meas = (vx, vy)
            est = (past[3], past[4])
        else:
            meas = (aid.n_m, aid.e_m)  # type: ignore[union-attr]
            est = (past[1], past[2])
        innov = (meas[0] - est[0], meas[1] - est[1])
        gps_s = hor.last_fix_s
        var = self._variance(kind, t, gps_s)
        r = sigma * sigma
        ratio = math.hypot(*innov) / math.sqrt(var + r)
        if not ratio <= gate:
            return self.refuse(aid.source, f"{KINDS[kind]} {math.hypot(*innov):.2f} off: "
                               f"{ratio:.1f} sigma, gate {gate:g}")
        src._last_kind_s[kind] = t
        if gps_fresh:
            src.last_standby_s = now_s
            return Verdict(False, "standby: GPS has priority", True)
        k = var / (var + r)
        self._var[kind], self._var_s[kind] = var * (1.0 - k), t
        self._correct(kind, hor, k * innov[0], k * innov[1], now_s - t)
        self._accepted(src, now_s)
        if kind == VELOCITY:
            self.last_vel_s = now_s
        else:
            self.last_pos_s = now_s
        return Verdict(True)

    def _range(self, aid: RangeAid, src: _Source, t: float, past: tuple[float, ...] | None,
               now_s: float) -> Verdict:
        if not 0.0 < aid.sigma_m < 10.0:
            return self.refuse(aid.source, f"sigma {aid.sigma_m:g} not in (0, 10)")
        src._last_kind_s[RANGE] = t
        ax, ay, az = aid.axis_frd
        down = az if past is None else past[12] * ax + past[13] * ay + past[11] * az
        if down < 0.5:
            return self.refuse(aid.source, "its axis over 60 degrees from down: not the floor "
                                           "below")
        self.floor_m, self.floor_s = aid.floor_range_m * down, t
        self._accepted(src, now_s)
        return Verdict(True)

    def _correct(self, kind: int, hor: HorizontalFilter, dn: float, de: float,
                 carried_s: float) -> None:
        """Move the estimate by a correction found for carried_s ago: a velocity's has moved
        the position since, too."""
        c = self._corr
        if kind == VELOCITY:
            vm = hor.vel_model_ne_m_s
            for i, d in enumerate((dn, de)):
                hor.vel_ne_m_s[i] += d
                hor.pos_ne_m[i] += d * carried_s
                c[2 + i] += d
                c[i] += d * carried_s
                if vm is not None:
                    vm[i] += d
        else:
            for i, d in enumerate((dn, de)):
                hor.pos_ne_m[i] += d
                c[i] += d

    def _accepted(self, src: _Source, now_s: float) -> None:
        src.accepted += 1
        src.last_s = now_s

    def floor(self, now_s: float) -> float | None:
        """The height above the floor (m) from a range within twice EV_MAX_AGE_S, else None."""
        if self.floor_s is None or now_s - self.floor_s > DROP_AGES * self.p.max_age_s:
            return None
        return self.floor_m

    def poll(self, now_s: float) -> list[str]:
        """Each source that started being used, or was dropped, since the last poll: the
        notice to say."""
        said = []
        for name, s in self.sources.items():
            drop = self.drop_s(s)
            live = s.last_s is not None and now_s - s.last_s <= drop
            if live and not s.in_use:
                s.in_use, s.since_s = True, now_s
                kinds = ", ".join(KINDS[k] for k in sorted(s.kinds))
                said.append(f"External nav: {name} in use ({kinds})")
            elif not live and s.in_use:
                s.in_use = False
                why = f"; last refusal: {s.last_refusal}" if s.last_refusal else ""
                said.append(f"External nav: {name} dropped: nothing accepted for "
                            f"{drop:g} s{why}")
        return said

    def states(self, now_s: float) -> tuple[SourceState, ...]:
        """Every source heard, for telemetry."""
        return tuple(SourceState(
            name, tuple(KINDS[k] for k in sorted(s.kinds)), s.in_use,
            s.last_standby_s is not None and now_s - s.last_standby_s <= self.drop_s(s),
            s.since_s if s.in_use else None, s.last_s, s.accepted, s.refused, s.last_refusal)
            for name, s in self.sources.items())
