"""Control allocation: a wrench demand -> per-rotor omega^2 within per-rotor bounds.

One problem a frame, with the priorities inside it: within the bounds, roll and pitch as near
the demand as they can be (least squares), then collective thrust as near as that leaves
possible, then yaw, and among the answers left the least norm of the omega^2 (so a rotor in
water, where thrust is cheap in omega^2, carries more). So when the demand cannot be met yaw
gives first; thrust gives only as far (towards the middle of its range) as roll and pitch
need; roll and pitch give last, to the nearest torque the rotors make.
Once thrust has to give for roll and pitch, it may give a little more to keep yaw: up to
2^-iters of the way from the demand to the middle of its range (the slack the bisecting
allocator this replaced left at its last step), and only as far as yaw needs. Each concession
is reported in Saturation so that the integrators feeding the demand can stop winding up.

The solver is a primal active set over the bounds, warm-started from the last frame's answer.
For each set of held bounds the free rotors' answer is a cached linear map
(autopilot.mixing.hierarchy), so a frame whose set is still right costs one map and one test.
The unknowns are u_i = omega_i^2 (rad^2/s^2), solved as w_i = u_i times the largest entry of
the effectiveness (newtons for a rotor in the densest medium); a ninth unknown, the thrust the
rotors are held to, carries the slack above: pinned to the demand unless thrust has to give,
within the slack otherwise. Plain floats throughout.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from math import isfinite, ldexp, sqrt
from operator import mul

from autopilot.mixing.effectiveness import Effectiveness
from autopilot.mixing.hierarchy import FreeSet, Levels, free_set

MAX_ITER = 60  # active-set steps a frame at most (warm: 1 or 2; cold: up to about 30)
FLAG_TOL = 1e-7  # a row short by more than this (relative to the demand's scale) is conceded
Q_TOL = 1e-18  # |p g_j|^2 under this: letting j go leaves the level as it is
# rows: 0 thrust less its target t, 1 roll, 2 pitch, 3 yaw, 4 t less the thrust demand
LEVELS: Levels = ((1, 2), (0,), (3,), (4,))


@dataclass(frozen=True, slots=True)
class Wrench:
    """Collective thrust along -z body (N) and body FRD torques (N m)."""

    thrust_n: float
    roll_nm: float
    pitch_nm: float
    yaw_nm: float


@dataclass(frozen=True, slots=True)
class Saturation:
    """Which parts of the demand the allocator could not meet."""

    roll_pitch: bool = False
    yaw: bool = False
    thrust_upper: bool = False  # less thrust than asked
    thrust_lower: bool = False  # more thrust than asked

    @property
    def any(self) -> bool:
        return self.roll_pitch or self.yaw or self.thrust_upper or self.thrust_lower


MET = Saturation()


@dataclass(frozen=True, slots=True)
class Allocation:
    """Per-rotor result (motor order) and what it achieves."""

    omega_sq: tuple[float, ...]
    omega_rad_s: tuple[float, ...]
    achieved: Wrench
    saturation: Saturation


@dataclass(frozen=True, slots=True)
class _Pattern:
    """One effectiveness matrix: its largest entry col (w_i = col u_i: a rotor's thrust in
    newtons if it were in the densest medium), row scales (g rows = rows / col / row), the
    normalised 5 x (n + 1) problem matrix g and its free-set maps (shared by matrices with
    the same g, such as the same media at another density scale)."""

    col: float
    row: tuple[float, ...]
    g: tuple[tuple[float, ...], ...]
    sets: dict[int, FreeSet]


@dataclass(frozen=True, slots=True)
class _Bounds:
    """A frame's rotor bounds as given (mins, maxs: omega^2) and normalised (lo, hi), the
    thrust they reach with every rotor at its maximum and at mid-range (normalised)."""

    pat: _Pattern
    mins: list[float]
    maxs: list[float]
    lo: list[float]
    hi: list[float]
    reach: float
    mid: float

    @staticmethod
    def of(pat: _Pattern, omega_sq_min: Sequence[float], omega_sq_max: Sequence[float]
           ) -> _Bounds:
        c, g0 = pat.col, pat.g[0]
        hi = [x * c for x in omega_sq_max]
        lo = [x if x < b else b for x, b in zip((x * c for x in omega_sq_min), hi)]
        reach = sum(map(mul, g0, hi))
        return _Bounds(pat, list(omega_sq_min), list(omega_sq_max), lo, hi, reach,
                       0.5 * (sum(map(mul, g0, lo)) + reach))


class Allocator:
    """The allocation with what it keeps between frames: the last answer and the bounds it
    held, per kind of frame (the signs of the torque demand; thrust pinned or given slack);
    the evidence that thrust had to give (a dual vector for roll and pitch); and the free-set
    maps met so far. `iterations` is the last call's number of active-set steps."""

    def __init__(self, max_iter: int = MAX_ITER) -> None:
        self.max_iter = max_iter
        self.iterations = 0
        self._patterns: dict[tuple[tuple[float, ...], ...], _Pattern] = {}
        self._shared: dict[tuple[tuple[float, ...], ...], dict[int, FreeSet]] = {}
        # (slack?, roll > 0, pitch > 0, yaw > 0) -> (w, held, the col w is in)
        self._warm: dict[tuple[bool, ...], tuple[list[float], list[int], float]] = {}
        # (roll > 0, pitch > 0) -> (side, y_roll, y_pitch, and for the g and bounds it was
        # last tested on: the sum over the rotors in its bound)
        self._duals: dict[tuple[bool, bool], tuple] = {}
        self._bounds: _Bounds | None = None  # the last frame's, normalised
        self._masks: dict[tuple[int, ...], int] = {}  # held states (0, -1, 1) as bit masks

    def _pattern(self, rows: tuple[tuple[float, ...], ...]) -> _Pattern:
        n = len(rows[0])
        col = max(abs(x) for r in rows for x in r) or 1.0
        norm = [[x / col for x in r] for r in rows]
        row = tuple(max(abs(x) for x in r) or 1.0 for r in norm)
        g = [[x / s for x in r] for r, s in zip(norm, row)]
        g = (tuple(g[0]) + (-1.0,), tuple(g[1]) + (0.0,), tuple(g[2]) + (0.0,),
             tuple(g[3]) + (0.0,), (0.0,) * n + (1.0,))
        pat = _Pattern(col, row, g, self._shared.setdefault(g, {}))
        self._patterns[rows] = pat
        return pat

    def allocate(self, eff: Effectiveness, demand: Wrench, omega_sq_min: Sequence[float],
                 omega_sq_max: Sequence[float], iters: int = 6) -> Allocation:
        """Allocate `demand` over the rotors within [omega_sq_min, omega_sq_max] (rad^2/s^2,
        motor order; a rotor whose maximum is below its minimum may stop). Thrust that has
        to give for roll and pitch may give 2^-iters of the way to mid-range more, for yaw."""
        t_n, roll, pitch, yaw = demand.thrust_n, demand.roll_nm, demand.pitch_nm, demand.yaw_nm
        if not (isfinite(t_n) and isfinite(roll) and isfinite(pitch) and isfinite(yaw)):
            raise ValueError(f"non-finite wrench demand {demand}")
        rows = eff.rows()
        pat = self._patterns.get(rows) or self._pattern(rows)
        bd = self._bounds
        if bd is None or bd.pat is not pat or bd.maxs != omega_sq_max \
                or bd.mins != omega_sq_min:
            bd = self._bounds = _Bounds.of(pat, omega_sq_min, omega_sq_max)
        rs = pat.row
        tw = t_n / rs[0]
        v = (0.0, roll / rs[1], pitch / rs[2], yaw / rs[3], tw)
        scale = max(bd.reach, abs(tw), abs(v[1]), abs(v[2]), abs(v[3]), 1e-300)
        tol = FLAG_TOL * scale
        signs = (roll > 0.0, pitch > 0.0)
        side = self._gives(pat.g, signs, v, bd, tol)
        lo, hi = bd.lo + [tw], bd.hi + [tw]
        slack = ldexp(bd.mid - tw, -iters)
        if side * slack > 0.0:
            _open(lo, hi, tw, slack)
        want = (t_n, roll, pitch, yaw)
        w, held = self._solve(pat, (side != 0, *signs, yaw > 0.0), v, lo, hi, scale)
        u, got, sat = _answer(w, rows, pat.col, omega_sq_min, omega_sq_max, want, rs, tol)
        if not side and sat.yaw and (sat.thrust_lower or sat.thrust_upper):
            # thrust had to give and yaw is short: keep the evidence, give thrust its slack
            sgn = 1.0 if sat.thrust_lower else -1.0  # 1: roll and pitch need more thrust
            dual = _dual(pat.g, held, sgn)
            if dual is not None:
                self._duals[signs] = dual
            if sgn * slack > 0.0:
                _open(lo, hi, tw, slack)
                w, held = self._solve(pat, (True, *signs, yaw > 0.0), v, lo, hi, scale)
                u, got, sat = _answer(w, rows, pat.col, omega_sq_min, omega_sq_max, want,
                                      rs, tol)
        return Allocation(u, tuple(map(sqrt, u)), Wrench(*got), sat)

    def _gives(self, g: tuple[tuple[float, ...], ...], signs: tuple[bool, bool],
               v: Sequence[float], bd: _Bounds, tol: float) -> int:
        """1 if the dual vector kept for these torque signs proves that roll and pitch need
        more thrust than the demand (by over tol), -1 less, 0 if it proves neither (weak
        duality: within the bounds, thrust >= y . (roll, pitch) + sum_i min(c_i lo_i, c_i hi_i),
        c = g_thrust - y_roll g_roll - y_pitch g_pitch; max and <= for the other side)."""
        d = self._duals.get(signs)
        if d is None:
            return 0
        sgn, y1, y2, dg, dbd, rest = d
        if dg is not g or dbd is not bd:
            cs = [a - y1 * b - y2 * c for a, b, c in zip(g[0], g[1], g[2])][:-1]
            cpos, cneg = [c if c > 0.0 else 0.0 for c in cs], [c if c < 0.0 else 0.0 for c in cs]
            lo, hi = (bd.lo, bd.hi) if sgn > 0.0 else (bd.hi, bd.lo)
            rest = sum(map(mul, cpos, lo)) + sum(map(mul, cneg, hi))
            self._duals[signs] = (sgn, y1, y2, g, bd, rest)
        bound = y1 * v[1] + y2 * v[2] + rest
        if sgn > 0.0:
            return 1 if bound > v[4] + tol else 0
        return -1 if bound < v[4] - tol else 0

    def _solve(self, pat: _Pattern, key: tuple[bool, ...], v: Sequence[float], lo: list[float],
               hi: list[float], scale: float
               ) -> tuple[list[float], list[int]]:
        """The active set from the warm start kept under key: (w, held)."""
        g, col, sets = pat.g, pat.col, pat.sets
        nv = len(lo)
        warm = self._warm.get(key)
        if warm is None:
            last, state = [0.0] * nv, [0] * nv
        else:
            last, state, wcol = warm
            if wcol != col:  # another medium's scale: the same omega^2 in this one's units
                last = [x * col / wcol for x in last[:-1]] + [last[-1]]
        # a first point within the bounds (every point within them is feasible); an unknown
        # whose range is empty is held
        held = [-1 if b <= a else s for s, a, b in zip(state, lo, hi)]
        w = [(a if s < 0 else b) if s else a if x < a else b if x > b else x
             for x, s, a, b in zip(last, held, lo, hi)]
        state = tuple(held)
        mask = self._masks.get(state)
        if mask is None:
            mask = self._masks[state] = sum(1 << i for i, s in enumerate(state) if s)
        tol_w = 1e-12 * scale
        tol_c = 1e-11 * scale
        steps = 0
        while steps < self.max_iter:
            steps += 1
            fs = sets.get(mask)
            if fs is None:
                fs = sets[mask] = free_set(g, LEVELS,
                                           tuple(i for i in range(nv) if not mask >> i & 1))
            b0, b1, b2, b3, b4 = v
            for j, c0, c1, c2, c3, c4 in fs.gh:
                x = w[j]
                if x:
                    b0 -= c0 * x
                    b1 -= c1 * x
                    b2 -= c2 * x
                    b3 -= c3 * x
                    b4 -= c4 * x
            alpha, block, side = 1.0, -1, 0
            target = []
            for f, h0, h1, h2, h3, h4 in fs.fh:
                x = h0 * b0 + h1 * b1 + h2 * b2 + h3 * b3 + h4 * b4
                target.append(x)
                if x < lo[f] - tol_w:
                    a = (lo[f] - w[f]) / (x - w[f])
                    if a < alpha:
                        alpha, block, side = a, f, -1
                elif x > hi[f] + tol_w:
                    a = (hi[f] - w[f]) / (x - w[f])
                    if a < alpha:
                        alpha, block, side = a, f, 1
            if block >= 0:  # a bound is in the way: step up to it and hold it
                alpha = alpha if alpha > 0.0 else 0.0
                for f, x in zip(fs.free, target):
                    w[f] += alpha * (x - w[f])
                w[block] = lo[block] if side < 0 else hi[block]
                held[block] = side
                mask |= 1 << block
                continue
            for f, x in zip(fs.free, target):
                a, b = lo[f], hi[f]
                w[f] = a if x < a else b if x > b else x
            j = _release(fs, held, w, lo, hi, (b0, b1, b2, b3, b4), tol_c)
            if j < 0:
                break
            held[j] = 0
            mask &= ~(1 << j)
        self.iterations = steps
        self._warm[key] = (w, held, col)
        return w, held


def _open(lo: list[float], hi: list[float], t_want: float, slack: float) -> None:
    """Let the thrust target (the last unknown) move from the demand by up to slack."""
    lo[-1], hi[-1] = min(t_want, t_want + slack), max(t_want, t_want + slack)


def _release(fs: FreeSet, held: list[int], w: list[float], lo: list[float], hi: list[float],
             b: tuple[float, ...], tol_c: float) -> int:
    """The held unknown whose letting go improves the answer most (in priority order), or -1.

    Moving held unknown j off its bound by dw (the free ones re-solved) changes each level's
    squared residual by 2 c dw + q dw^2 (c = r . p g_j over the level's rows, q = |p g_j|^2
    there): the first level it changes (q > 0) decides, an improvement if c < 0 and a loss
    otherwise; the least norm decides last. b: what is left for the free ones."""
    best, best_level, best_rate = -1, 5, 0.0
    free = fs.free
    r = None
    for j, (p0, p1, p2, p3, p4), (q0, q1, q2, q3, q4), hg in zip(fs.held, fs.pg, fs.q, fs.hg):
        if hi[j] <= lo[j]:
            continue
        if r is None:  # the residual g w - demand
            b0, b1, b2, b3, b4 = b
            r0, r1, r2, r3, r4 = r = [-(p0 * b0 + p1 * b1 + p2 * b2 + p3 * b3 + p4 * b4)
                                      for p0, p1, p2, p3, p4 in fs.p]
        sgn = -held[j]  # the way off the bound: up from the lower, down from the upper
        # the levels in turn: roll and pitch, thrust, yaw, thrust target, least norm
        if q0 > Q_TOL:
            level, q, c = 0, q0, sgn * (r1 * p1 + r2 * p2)
        elif q1 > Q_TOL:
            level, q, c = 1, q1, sgn * r0 * p0
        elif q2 > Q_TOL:
            level, q, c = 2, q2, sgn * r3 * p3
        elif q3 > Q_TOL:
            level, q, c = 3, q3, sgn * r4 * p4
        else:
            level, q, c = 4, q4, sgn * (w[j] - sum(w[f] * h for f, h in zip(free, hg)))
        if c >= -tol_c:
            continue
        rate = c / sqrt(q)
        if level < best_level or level == best_level and rate < best_rate:
            best, best_level, best_rate = j, level, rate
    return best


def _dual(g: tuple[tuple[float, ...], ...], held: list[int], sgn: float
          ) -> tuple | None:
    """The roll and pitch dual vector of the thrust the free rotors settled on: the thrust
    row over the free rotors as a combination of the roll and pitch rows (least squares)."""
    free = [i for i, s in enumerate(held[:-1]) if not s]
    g0, g1, g2 = g[0], g[1], g[2]
    a11 = sum(g1[i] * g1[i] for i in free)
    a12 = sum(g1[i] * g2[i] for i in free)
    a22 = sum(g2[i] * g2[i] for i in free)
    c1 = sum(g0[i] * g1[i] for i in free)
    c2 = sum(g0[i] * g2[i] for i in free)
    det = a11 * a22 - a12 * a12
    if det <= 1e-12 * max(a11 * a22, 1e-300):
        return None
    return sgn, (c1 * a22 - c2 * a12) / det, (a11 * c2 - a12 * c1) / det, None, (), ()


def _answer(w: list[float], rows: tuple[tuple[float, ...], ...], col: float,
            omega_sq_min: Sequence[float], omega_sq_max: Sequence[float],
            want: Sequence[float], rs: Sequence[float], tol: float
            ) -> tuple[tuple[float, ...], list[float], Saturation]:
    """omega^2 (within the bounds) from the normalised answer (w = col u), what it achieves,
    and which rows fall short."""
    u = tuple(b if (x := y / col) > b else x if x >= a else a if a <= b else b
              for y, a, b in zip(w, omega_sq_min, omega_sq_max))
    got = [sum(map(mul, row, u)) for row in rows]
    return u, got, _saturation(want, got, rs, tol)


def _saturation(want: Sequence[float], got: Sequence[float], rs: Sequence[float],
                tol: float) -> Saturation:
    """Which rows fall short of the demand by more than tol (in the normalised rows' unit)."""
    d0 = (got[0] - want[0]) / rs[0]
    d1 = (got[1] - want[1]) / rs[1]
    d2 = (got[2] - want[2]) / rs[2]
    d3 = (got[3] - want[3]) / rs[3]
    if -tol <= d0 <= tol and -tol <= d3 <= tol and d1 * d1 + d2 * d2 <= tol * tol:
        return MET
    return Saturation(d1 * d1 + d2 * d2 > tol * tol, not -tol <= d3 <= tol, d0 < -tol, d0 > tol)


def allocate(eff: Effectiveness, demand: Wrench, omega_sq_min: Sequence[float],
             omega_sq_max: Sequence[float], iters: int = 6) -> Allocation:
    """One allocation from a cold start (the Autopilot keeps an Allocator between frames)."""
    return Allocator().allocate(eff, demand, omega_sq_min, omega_sq_max, iters)
