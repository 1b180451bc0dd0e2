"""The bisecting allocator as it was before the active-set allocator replaced it: the reference
whose answers tests/data/allocation_corpus.npz holds (tests/helpers/allocation_corpus.py).
Kept verbatim but for this docstring and its result types, which are the allocator's own
(autopilot.mixing.allocation), so that the corpus can be recorded again.

Control allocation: a wrench demand -> per-rotor omega^2 within per-rotor bounds.

The unknowns are u_i = omega_i^2 (rad^2/s^2), bounded per rotor by the caller (its medium's
speed limit, the interface cut). The solution is the least-norm u meeting the demand, found by
redistributing around the rotors that hit a bound (the redistributed pseudo-inverse, in plain
floats); only when that finds no exact answer does scipy's bounded least squares decide.
When the demand cannot be met, the priority is roll and pitch, then collective thrust, then
yaw (yaw on an X8 comes from the upper/lower split inside each arm and is the first to give):
yaw is scaled down first, then thrust moves towards the middle of its range, and only then
are roll and pitch scaled. Each concession is
reported so that the integrators feeding the demand can stop winding up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from autopilot.mixing.allocation import Allocation, Saturation, Wrench
from autopilot.mixing.effectiveness import Effectiveness

_TOL = 1e-6  # relative residual under which a demand counts as met


def _solve(a: list[list[float]], b: list[float]) -> list[float]:
    """Solve the small dense system a x = b (Gaussian elimination, partial pivoting)."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        m[col], m[piv] = m[piv], m[col]
        p = m[col][col]
        for r in range(col + 1, n):
            f = m[r][col] / p
            if f:
                mr, mc = m[r], m[col]
                for k in range(col, n + 1):
                    mr[k] -= f * mc[k]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = m[r][n] - sum(m[r][k] * x[k] for k in range(r + 1, n))
        x[r] = s / m[r][r]
    return x


def _bounded_least_norm(rows: Sequence[Sequence[float]], target: Sequence[float],
                        lo: Sequence[float], hi: Sequence[float]) -> tuple[list[float], bool]:
    """u with rows . u = target and lo <= u <= hi, least-norm; (u, met).

    Rotors with lo == hi are fixed. The least-norm solution over the others is used when it
    lies within bounds (the usual case, cheap); otherwise the bounded least-squares problem is
    solved exactly (scipy's BVLS, with a small norm penalty to pick the least-norm answer among
    exact ones). met says the demand is reached within _TOL.
    """
    n, m = len(lo), len(rows)
    # scale each row to unit size: thrust rows (~1e-5) and yaw rows (~1e-7) meet on equal terms
    scale = [1.0 / (max(abs(c) for c in row) or 1.0) for row in rows]
    a = [[c * s for c in row] for row, s in zip(rows, scale, strict=True)]
    t = [v * s for v, s in zip(target, scale, strict=True)]
    free = [i for i in range(n) if hi[i] > lo[i]]
    u = [hi[i] if hi[i] <= lo[i] else 0.0 for i in range(n)]
    resid = [t[r] - sum(a[r][i] * u[i] for i in range(n) if hi[i] <= lo[i]) for r in range(m)]
    if free:
        _least_norm(a, resid, free, u)
        if any(u[i] < lo[i] or u[i] > hi[i] for i in free):
            u = _redistribute(a, t, lo, hi, free, u) or _bvls(a, t, lo, hi, free, u)
    err = max(abs(sum(a[r][i] * u[i] for i in range(n)) - t[r]) for r in range(m))
    size = max(1.0, max(abs(v) for v in t))
    return u, err <= _TOL * size


def _least_norm(a: list[list[float]], resid: list[float], free: list[int],
                u: list[float]) -> bool:
    """u[free] = the least-norm solution of a[:, free] u = resid (in place); False if the
    free columns cannot span the rows (too few left)."""
    m = len(resid)
    if len(free) < m:
        return False
    g = [[sum(a[r][i] * a[c][i] for i in free) + (1e-12 if r == c else 0.0)
          for c in range(m)] for r in range(m)]
    y = _solve(g, resid)
    for i in free:
        u[i] = sum(a[r][i] * y[r] for r in range(m))
    return True


def _redistribute(a: list[list[float]], t: list[float], lo: Sequence[float],
                  hi: Sequence[float], free: list[int], u: list[float]) -> list[float] | None:
    """The redistributed pseudo-inverse: rotors past a bound are fixed at it and the demand
    is solved least-norm over the rest, until none is past; an exact solution within the
    bounds, or None (then the exact bounded least squares decides)."""
    n, m = len(lo), len(t)
    u = list(u)
    left = list(free)
    for _ in range(len(free)):
        out = [i for i in left if u[i] < lo[i] or u[i] > hi[i]]
        if not out:
            # one step of iterative refinement: the regularised solve leaves ~1e-7 behind
            resid = [t[r] - sum(a[r][i] * u[i] for i in range(n)) for r in range(m)]
            du = [0.0] * n
            _least_norm(a, resid, left, du)
            for i in left:
                u[i] += du[i]
            err = max(abs(sum(a[r][i] * u[i] for i in range(n)) - t[r]) for r in range(m))
            inside = all(lo[i] - 1e-9 * (hi[i] - lo[i]) <= u[i] <= hi[i] + 1e-9 * (hi[i] - lo[i])
                         for i in left)
            return u if inside and err <= _TOL * max(1.0, max(abs(v) for v in t)) else None
        for i in out:
            u[i] = lo[i] if u[i] < lo[i] else hi[i]
        left = [i for i in left if i not in out]
        fixed = [i for i in range(n) if i not in left]
        resid = [t[r] - sum(a[r][i] * u[i] for i in fixed) for r in range(m)]
        if not _least_norm(a, resid, left, u):
            return None
    return None


def _bvls(a: list[list[float]], t: list[float], lo: Sequence[float], hi: Sequence[float],
          free: list[int], u: list[float]) -> list[float]:
    """Exact bounded least squares over the free rotors (the others stay as they are)."""
    fixed = [i for i in range(len(lo)) if i not in free]
    # variables in units of their range: every rotor's bound is [0, 1]
    span = [hi[i] - lo[i] for i in free]
    rows = [[a[r][i] * sp for i, sp in zip(free, span, strict=True)] for r in range(len(t))]
    rhs = [t[r] - sum(a[r][i] * u[i] for i in fixed) - sum(a[r][i] * lo[i] for i in free)
           for r in range(len(t))]
    from scipy.optimize import lsq_linear  # only when the corpus is made: not at collection
    x = lsq_linear(np.array(rows), np.array(rhs), bounds=(0.0, 1.0), method="bvls").x
    out = list(u)
    for k, i in enumerate(free):
        out[i] = lo[i] + float(x[k]) * span[k]
    return out


def _bisect(feasible, iters: int, f_max: float = 1.0) -> tuple[float, list[float] | None]:
    """Largest f in [0, f_max] with feasible(f) -> (u, True); (0, None) if f = 0 fails."""
    u0, ok0 = feasible(0.0)
    if not ok0:
        return 0.0, None
    hi_f = min(1.0, f_max)
    u1, ok1 = feasible(hi_f)
    if ok1:  # all of it fits
        return hi_f, u1
    lo_f, best = 0.0, u0
    for _ in range(iters):
        mid = 0.5 * (lo_f + hi_f)
        u, ok = feasible(mid)
        if ok:
            lo_f, best = mid, u
        else:
            hi_f = mid
    return lo_f, best


def _reach(row: Sequence[float], hi: Sequence[float]) -> float:
    """An upper bound of what one axis can produce: every rotor at its limit, signs aligned."""
    return sum(abs(c) * h for c, h in zip(row, hi, strict=True)) or 1e-300


def allocate(eff: Effectiveness, demand: Wrench, omega_sq_min: Sequence[float],
             omega_sq_max: Sequence[float], iters: int = 6) -> Allocation:
    """Allocate `demand` over the rotors within [omega_sq_min, omega_sq_max] (rad^2/s^2)."""
    rows = eff.rows()
    if not all(math.isfinite(x) for x in (demand.thrust_n, demand.roll_nm, demand.pitch_nm,
                                           demand.yaw_nm)):
        raise ValueError(f"non-finite wrench demand {demand}")
    hi = list(omega_sq_max)
    lo = [min(a, b) for a, b in zip(omega_sq_min, hi, strict=True)]  # a cut rotor may stop
    want = (demand.thrust_n, demand.roll_nm, demand.pitch_nm, demand.yaw_nm)
    u, ok = _bounded_least_norm(rows, want, lo, hi)
    sat = Saturation()
    if not ok:
        def most_yaw(thrust: float, roll: float, pitch: float, fallback: list[float]
                     ) -> tuple[list[float], bool]:
            """With thrust, roll, pitch settled, as much of the yaw demand as fits."""
            if want[3] == 0.0:
                u0, ok0 = _bounded_least_norm(rows, (thrust, roll, pitch, 0.0), lo, hi)
                return (u0, True) if ok0 else (fallback, False)
            f, best = _bisect(lambda f: _bounded_least_norm(
                rows, (thrust, roll, pitch, f * want[3]), lo, hi), iters,
                _reach(rows[3], hi) / abs(want[3]))
            return (best, f >= 1.0) if best is not None else (fallback, False)

        u3, ok3 = _bounded_least_norm(rows[:3], want[:3], lo, hi)
        if ok3:  # roll, pitch and thrust fit: keep as much yaw as fits
            u, _ = most_yaw(*want[:3], u3)
            sat = Saturation(yaw=True)
        else:
            # move thrust towards the middle of its range until roll and pitch fit
            mid = sum(k * 0.5 * (a + b) for k, a, b in zip(rows[0], lo, hi, strict=True))

            def toward_mid(f: float) -> tuple[list[float], bool]:
                thrust = want[0] + (1.0 - f) * (mid - want[0])
                return _bounded_least_norm(rows[:3], (thrust, want[1], want[2]), lo, hi)
            f_t, best = _bisect(toward_mid, iters)
            rp = best is None
            if not rp:
                thrust, roll, pitch = want[0] + (1.0 - f_t) * (mid - want[0]), want[1], want[2]
            else:  # even at mid thrust roll and pitch do not fit: scale them too
                reach = min(_reach(rows[1], hi) / (abs(want[1]) or 1e-300),
                            _reach(rows[2], hi) / (abs(want[2]) or 1e-300))
                f_rp, best = _bisect(lambda f: _bounded_least_norm(
                    rows[:3], (mid, f * want[1], f * want[2]), lo, hi), iters, reach)
                thrust, roll, pitch = mid, f_rp * want[1], f_rp * want[2]
                if best is None:
                    best = [0.5 * (a + b) for a, b in zip(lo, hi, strict=True)]
            u, yaw_met = most_yaw(thrust, roll, pitch, best)
            achieved_t = sum(k * v for k, v in zip(rows[0], u, strict=True))
            sat = Saturation(roll_pitch=rp, yaw=not yaw_met,
                             thrust_upper=achieved_t < want[0] - 1e-9,
                             thrust_lower=achieved_t > want[0] + 1e-9)
    u = [min(max(v, a), b) for v, a, b in zip(u, lo, hi, strict=True)]
    got = [sum(c * v for c, v in zip(row, u, strict=True)) for row in rows]
    return Allocation(tuple(u), tuple(math.sqrt(v) for v in u), Wrench(*got), sat)
