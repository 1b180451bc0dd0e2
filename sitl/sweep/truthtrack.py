"""A run's figures from the simulated truth, frame by frame: each surface crossing (as
sim.truthlog.crossings defines one: from the first rotor into the wetting band, or the rotors
in different media, to the last one out) with the largest tilt during it, the deepest point of
the centre of gravity, and the largest current of a rotor touching the water around the
crossings (as sim.truthlog.crossing_peaks: the paper's spike, which the interface cut exists
to prevent).

The dive is the first crossing that starts in the air, the breach the first that starts in
the water (a breach that falls back and goes again is one crossing from its first try; one
that falls back for good is the figure). Tilt is the angle
between the body's z axis and the vertical, so a vehicle turned over reads 180 degrees.
A crossing still open when the run ends counts up to that moment. Over the launch pad there
is none: the deck is solid, and a rotor wetted there is a wave washing over it. In waves a
crest may touch the rotors and fall away before the vehicle goes through, or a trough bare one
just after: a touch (a span that ends in the medium it began in) within TOUCH_GAP_S after a
crossing is the end of that crossing, and one followed within TOUCH_GAP_S by another span is
one crossing with it, from the touch; a touch with neither is a crossing of its own.

Also per crossing its height reversal (a dive rising back, a breach falling back: the largest
such move of the CG during it, m); over the run the highest rotor speed over its medium's limit
of a rotor wholly in one medium (ratio, each rotor against its own type's limits, the Model's
rotor_omega_max_air/water_rad_s: a water thruster against its own, not the air rotors'; the
band's rotors are the cut's business); and, where the run feeds the autopilot's estimate
(estimate()), the largest horizontal error of its position under water (m) and the largest
growth of that error since the estimate last took a GPS fix (est_drift_m, below), and the
seconds under water with an external velocity or position aid in use; and where it feeds the
autopilot's hold on each rotor (held()), the longest a rotor wholly in
the air (its hub above its own wetting band, the Model's rotor_band_m) was held below its air
limit, cut, ramping back or taken for wet (s): the cut's lag behind the medium. Under water
means the CG below the (mean) surface, as for est_err_m; the time under water is counted
frame by frame, and so is, with the sim's DVL on, the part of it the DVL was bottom-locked
(its last ping had three good beams or more).

est_drift_m: err(t) is the estimate less the truth, north and east (m). t_fix is the last
frame whose estimate includes a GPS fix, at or before t (the caller says which fix the estimate
includes: gps_fix_s). est_drift_m is the largest |err(t) - err(t_fix)| over the frames with the
CG under water: what dead reckoning and the aids added to the error GPS left, without that
error itself (the GPS's own, 0.3 m per axis, which no aid under water can remove). The antenna
sits above the CG, so GPS is lost a little after the CG goes under: until then t_fix follows
the fixes and the growth stays near zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sim.truthlog import CURRENT_PEAK, WET, over_pad, pad_reach_m, rotor_column, rotor_count

PEAK_MARGIN_S = 0.3  # currents this close to a crossing count (crossing_peaks' margin)
TOUCH_GAP_S = 1.5  # a touch and a span this close are one crossing (half a 3 s wave)
AIR_START, WATER_START = "dive", "breach"
WATER, AIR, SURFACE, PAD = "water", "air", "surface", "pad"  # where the rotors are (MEDIA)
MEDIA = (WATER, AIR, SURFACE, PAD)


@dataclass(frozen=True)
class Crossing:
    """One surface crossing: sim times (s), from which medium, the largest tilt (deg)."""

    start_s: float
    end_s: float
    kind: str  # AIR_START ("dive") or WATER_START ("breach")
    tilt_deg: float
    open: bool = False  # the run ended during it
    reversal_m: float = 0.0  # the CG's largest move back the way it came, during it


@dataclass(frozen=True)
class Figures:
    """What runs.csv reports of a run's truth; None where the run had no such crossing."""

    dive_crossing_s: float | None
    breach_crossing_s: float | None
    dive_tilt_deg: float | None
    breach_tilt_deg: float | None
    max_depth_m: float
    peak_current_a: float | None
    crossings: tuple[Crossing, ...] = ()
    dive_reversal_m: float | None = None
    breach_reversal_m: float | None = None
    rotor_limit_ratio: float | None = None  # speed over its medium's limit, outside the band
    est_err_m: float | None = None  # the estimate's largest horizontal error under water
    dry_held_s: float | None = None  # longest a rotor wholly in the air was held slow
    est_drift_m: float | None = None  # the error's largest growth since the last GPS fix
    under_water_s: float | None = None  # seconds the CG was under water
    aid_vel_s: float | None = None  # ... of them with an external velocity aid in use
    aid_pos_s: float | None = None  # ... with an external position aid in use
    dvl_lock_frac: float | None = None  # the part of them the sim's DVL was bottom-locked


def tilt_deg(qw: float, qx: float, qy: float, qz: float) -> float:
    """Angle (deg) between body z (FRD) and NED down, of a body -> NED quaternion."""
    c = 1.0 - 2.0 * (qx * qx + qy * qy)
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def tilt_from_euler_deg(roll_deg: float, pitch_deg: float) -> float:
    """The same angle from 3-2-1 roll and pitch (deg): cos(tilt) = cos(roll) cos(pitch)."""
    c = math.cos(math.radians(roll_deg)) * math.cos(math.radians(pitch_deg))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


class TruthTrack:
    """Feed it every frame (step) or every row of a truth log (feed); figures() at the end."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.max_depth_m = 0.0
        self.crossings: list[Crossing] = []
        self._span: tuple[float, str] | None = None  # (start s, kind) of the open crossing
        self._touch: Crossing | None = None  # a span back where it began: one with the next?
        self._span_tilt = 0.0
        self._in_water = False  # where the rotors all were when last all in one medium
        self._prev_wet: tuple[float, ...] = ()
        self._peaks: list[tuple[float, float]] = []  # (s, largest current of a wet rotor, A)
        self._ext = 0.0  # the open crossing's deepest (dive) or highest (breach) CG depth
        self._reversal = 0.0
        self.limit_ratio: float | None = None
        self.est_err_m: float | None = None
        self._limits: tuple[tuple[float, float], ...] | None = None  # per rotor: air, water
        self._pad_m = 0.0  # the CG within this of home, north and east: over the pad
        self._wet_now: tuple[float, ...] = ()  # each rotor's wet fraction, this frame
        self._held_since: list[float | None] = []  # per rotor: dry and held slow since (s)
        self.dry_held_s: float | None = None
        self.depth_m = 0.0  # the CG's, at the last sample
        self.medium = ""  # of the rotors at the last sample: one of MEDIA
        self.medium_since_s = 0.0  # ... since this sample
        self.under_water_s = 0.0  # the CG under water, summed over the samples (s)
        self._dvl_s = self._dvl_locked_s = 0.0  # of those with a DVL: all, and locked (s)
        self.est_drift_m: float | None = None
        self.aid_vel_s: float | None = None  # None until estimate() is fed
        self.aid_pos_s: float | None = None
        self._est_t: float | None = None  # the last estimate()'s sim time
        self._fix_s: float | None = None  # the GPS fix the estimate included then
        self._err_at_fix: tuple[float, float] | None = None  # err (m, NE) at that fix

    def step(self, sim) -> None:
        """One frame of a sim.simulator.Simulator, after its step."""
        s = sim.body.state
        r = sim.rotors()
        self._wet_now = r.wet
        if self._limits is None:
            m = sim.model  # each rotor's own type's limits
            self._limits = tuple(zip(m.rotor_omega_max_air_rad_s, m.rotor_omega_max_water_rad_s,
                                     strict=True))
            self._pad_m = pad_reach_m(m)
        dt = sim.time_s - self.t_s
        self.feed(sim.time_s, s[2], tilt_deg(s[6], s[7], s[8], s[9]), r.wet,
                  sim.motors.current_a, over_pad(s[0], s[1], self._pad_m))
        dvl = getattr(sim, "dvl", None)
        if dvl is not None and s[2] > 0.0:
            self._dvl_s += dt
            ping = dvl.last_ping
            if ping is not None and ping.locked:
                self._dvl_locked_s += dt
        worst = self.limit_ratio or 0.0
        for w, wet, (air, water) in zip(r.omega_rad_s, r.wet, self._limits, strict=True):
            if wet <= 0.0 and w > worst * air:
                worst = w / air
            elif wet >= 1.0 and w > worst * water:
                worst = w / water
        self.limit_ratio = worst

    def estimate(self, sim, pos_ne_m: tuple[float, float], gps_fix_s: float | None = None,
                 aid_vel: bool = False, aid_pos: bool = False) -> None:
        """The autopilot's horizontal position estimate (m, NE) this frame, against the
        truth while the CG is under water; gps_fix_s: the time stamp (sim s) of the last GPS
        fix that estimate includes (None: none yet); aid_vel, aid_pos: an external velocity,
        position aid in use."""
        s = sim.body.state
        t = sim.time_s
        dt = 0.0 if self._est_t is None else t - self._est_t
        self._est_t = t
        en, ee = pos_ne_m[0] - s[0], pos_ne_m[1] - s[1]
        if gps_fix_s is not None and gps_fix_s != self._fix_s:
            self._fix_s, self._err_at_fix = gps_fix_s, (en, ee)
        if self.aid_vel_s is None or self.aid_pos_s is None:
            self.aid_vel_s = self.aid_pos_s = 0.0
        if s[2] > 0.0:
            err = math.hypot(en, ee)
            if self.est_err_m is None or err > self.est_err_m:
                self.est_err_m = err
            ref = self._err_at_fix
            if ref is not None:
                drift = math.hypot(en - ref[0], ee - ref[1])
                if self.est_drift_m is None or drift > self.est_drift_m:
                    self.est_drift_m = drift
            if aid_vel:
                self.aid_vel_s += dt
            if aid_pos:
                self.aid_pos_s += dt

    def held(self, sim, wet_est, cut_scale) -> None:
        """The autopilot's hold on each rotor this frame, after step(): the medium it takes
        each for (True water) and its cut's factor on the speed bound (motor order)."""
        t = sim.time_s
        bands = sim.model.rotor_band_m  # each rotor's own wetting band
        depths = sim.body.rotor_depths_m(t=t)
        since = self._held_since or [None] * len(depths)
        worst = self.dry_held_s or 0.0
        for i, (d, w, band) in enumerate(zip(depths, self._wet_now, bands, strict=True)):
            if w <= 0.0 and d < -band and (wet_est[i] or cut_scale[i] < 1.0):
                if since[i] is None:
                    since[i] = t
                worst = max(worst, t - since[i])
            else:
                since[i] = None
        self._held_since = since
        self.dry_held_s = worst

    def feed(self, t_s: float, depth_m: float, tilt: float, wet, current_a,
             over_pad: bool = False) -> None:
        """One sample: sim time (s), CG depth (m, down positive), tilt (deg), each rotor's wet
        fraction (0 air .. 1 water) and motor current (A), and whether it is over the pad."""
        if depth_m > 0.0:
            self.under_water_s += t_s - self.t_s
        self.t_s = t_s
        self.depth_m = depth_m
        if depth_m > self.max_depth_m:
            self.max_depth_m = depth_m
        lo, hi = min(wet), max(wet)
        mixed = not over_pad and ((hi >= 1.0 and lo <= 0.0) or any(0.0 < w < 1.0 for w in wet))
        medium = (SURFACE if mixed else WATER if lo >= 1.0 else AIR if hi <= 0.0 else PAD)
        if medium != self.medium:
            self.medium, self.medium_since_s = medium, t_s
        touch = self._touch
        if touch is not None and (mixed or t_s - touch.end_s > TOUCH_GAP_S):
            self._touch = None
            if mixed and t_s - touch.end_s <= TOUCH_GAP_S and self._span is None:
                self._span = (touch.start_s, touch.kind)  # the same crossing, from the touch
                self._span_tilt, self._reversal = max(touch.tilt_deg, tilt), touch.reversal_m
                self._ext = depth_m
            else:
                self.crossings.append(touch)
        if mixed:
            if self._span is None:
                self._span = (t_s, WATER_START if self._in_water else AIR_START)
                self._span_tilt = tilt
                self._ext, self._reversal = depth_m, 0.0
            elif tilt > self._span_tilt:
                self._span_tilt = tilt
        if self._span is not None:  # the sample that ends it too: a breach falling back
            if self._span[1] == AIR_START:  # going down: a rise is the reversal
                self._ext = max(self._ext, depth_m)
                self._reversal = max(self._reversal, self._ext - depth_m)
            else:
                self._ext = min(self._ext, depth_m)
                self._reversal = max(self._reversal, depth_m - self._ext)
        if not mixed:
            if self._span is not None:
                start, kind = self._span
                done = Crossing(start, t_s, kind, self._span_tilt, reversal_m=self._reversal)
                last = self.crossings[-1] if self.crossings else None
                if (lo >= 1.0) != (kind == WATER_START):
                    self.crossings.append(done)
                elif last is not None and start - last.end_s <= TOUCH_GAP_S:  # its last bob
                    self.crossings[-1] = Crossing(
                        last.start_s, t_s, last.kind, max(last.tilt_deg, done.tilt_deg),
                        reversal_m=last.reversal_m)
                else:  # back where it began, on its own: a touch
                    self._touch = done
                self._span = None
            self._in_water = lo >= 1.0
        prev = self._prev_wet or wet
        touching = [c for c, w, p in zip(current_a, wet, prev) if w > 0.0 or p > 0.0]
        if touching:
            self._peaks.append((t_s, max(touching)))
        self._prev_wet = tuple(wet)

    def all_crossings(self) -> list[Crossing]:
        """The crossings so far, an open one included (up to now)."""
        out = list(self.crossings)
        if self._touch is not None:
            out.append(self._touch)
        if self._span is not None:
            out.append(Crossing(self._span[0], self.t_s, self._span[1], self._span_tilt, True,
                                self._reversal))
        return out

    def story(self) -> str:
        """Where the truth has the vehicle now and since when, and what became of its last
        crossing if it went back where it began: what a run stopped by its sim-time limit did
        meanwhile ("every rotor under water since 55.40 s (244.6 s), the CG 0.31 m deep: the
        breach from 51.96 s fell back into the water")."""
        since = self.medium_since_s
        held = f"since {since:.2f} s ({self.t_s - since:.1f} s)"
        d = self.depth_m
        cg = f"the CG {d:.2f} m deep" if d >= 0.0 else f"the CG {-d:.2f} m above the surface"
        wet = sum(w > 0.0 for w in self._prev_wet)
        out = {WATER: f"every rotor under water {held}, {cg}",
               AIR: f"every rotor in the air {held}, {cg}",
               SURFACE: f"at the surface {held} ({wet} of {len(self._prev_wet)} rotors wet), "
                        f"{cg}",
               PAD: f"over the pad {held}, {cg}", "": "no frame flown"}[self.medium]
        spans = self.all_crossings()
        last = spans[-1] if spans else None
        if last is not None and not last.open and last.end_s == since:
            back = {WATER: WATER_START, AIR: AIR_START}.get(self.medium)
            if last.kind == back:
                out += (f": the {last.kind} from {last.start_s:.2f} s fell back into the "
                        f"{'water' if back == WATER_START else 'air'}")
        if self.medium == WATER and not any(c.kind == WATER_START for c in spans) \
                and any(c.kind == AIR_START for c in spans):
            out += ", no breach tried since the dive"
        return out

    def figures(self) -> Figures:
        spans = self.all_crossings()
        dive = next((c for c in spans if c.kind == AIR_START), None)
        breach = next((c for c in spans if c.kind == WATER_START), None)
        peak = None
        if spans:
            near = [a for t, a in self._peaks
                    if any(c.start_s - PEAK_MARGIN_S <= t <= c.end_s + PEAK_MARGIN_S
                           for c in spans)]
            peak = max([0.0, *near])
        return Figures(
            None if dive is None else dive.end_s - dive.start_s,
            None if breach is None else breach.end_s - breach.start_s,
            None if dive is None else dive.tilt_deg,
            None if breach is None else breach.tilt_deg,
            self.max_depth_m, peak, tuple(spans),
            None if dive is None else dive.reversal_m,
            None if breach is None else breach.reversal_m, self.limit_ratio, self.est_err_m,
            self.dry_held_s, self.est_drift_m, self.under_water_s, self.aid_vel_s,
            self.aid_pos_s, self._dvl_locked_s / self._dvl_s if self._dvl_s > 0.0 else None)


def from_log(log: dict[str, list[float]], pad_m: float = 0.0) -> Figures:
    """The same figures of a hauv-sim truth log (sim.truthlog.read), row by row; pad_m: as
    pad_reach_m of the world the log was flown in (0: crossings over the pad count too)."""
    n = rotor_count(log)
    wet = [log[rotor_column(WET, i)] for i in range(n)]
    peak = [log[rotor_column(CURRENT_PEAK, i)] for i in range(n)]
    track = TruthTrack()
    for k, t in enumerate(log["t_s"]):
        track.feed(t, -log["up_m"][k], tilt_from_euler_deg(log["roll_deg"][k],
                                                           log["pitch_deg"][k]),
                   [w[k] for w in wet], [p[k] for p in peak],
                   over_pad(log["n_m"][k], log["e_m"][k], pad_m))
    return track.figures()
