"""Control allocation: a wrench demand -> per-rotor omega^2 within per-rotor bounds.

The unknowns are u_i = omega_i^2 (rad^2/s^2), bounded per rotor by the caller (its medium's
speed limit, the interface cut). The solution is the least-norm u meeting the demand, found by
redistributing around the rotors that hit a bound. When the demand cannot be met, the priority
is roll and pitch, then collective thrust, then yaw (yaw on an X8 comes from the upper/lower
split inside each arm and is the first to give): yaw is scaled down first, then thrust moves
towards the middle of its range, and only then are roll and pitch scaled. Each concession is
reported so that the integrators feeding the demand can stop winding up.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from autopilot.mixing.effectiveness import Effectiveness

_TOL = 1e-6  # relative residual under which a demand counts as met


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


@dataclass(frozen=True, slots=True)
class Allocation:
    """Per-rotor result (motor order) and what it achieves."""

    omega_sq: tuple[float, ...]
    omega_rad_s: tuple[float, ...]
    achieved: Wrench
    saturation: Saturation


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
    """u with rows . u = target and lo <= u <= hi, least-norm on the rotors left free.

    Rotors that leave their bounds are pinned there and the rest re-solved, until none does.
    Returns (u, met) where met says the demand is reached within _TOL.
    """
    n, m = len(lo), len(rows)
    # scale each row to unit size: thrust rows (~1e-5) and yaw rows (~1e-7) meet on equal terms
    scale = [1.0 / (max(abs(c) for c in row) or 1.0) for row in rows]
    a = [[c * s for c in row] for row, s in zip(rows, scale, strict=True)]
    t = [v * s for v, s in zip(target, scale, strict=True)]
    u = [0.0] * n
    free = [hi[i] > lo[i] for i in range(n)]
    for i in range(n):
        if not free[i]:
            u[i] = hi[i]
    for _ in range(n + 1):
        fidx = [i for i in range(n) if free[i]]
        resid = [t[r] - sum(a[r][i] * u[i] for i in range(n) if not free[i]) for r in range(m)]
        if fidx:
            g = [[sum(a[r][i] * a[c][i] for i in fidx) + (1e-12 if r == c else 0.0)
                  for c in range(m)] for r in range(m)]
            y = _solve(g, resid)
            for i in fidx:
                u[i] = sum(a[r][i] * y[r] for r in range(m))
        viol = [i for i in fidx if u[i] < lo[i] or u[i] > hi[i]]
        if not viol:
            break
        for i in viol:
            u[i] = lo[i] if u[i] < lo[i] else hi[i]
            free[i] = False
    err = max(abs(sum(a[r][i] * u[i] for i in range(n)) - t[r]) for r in range(m))
    size = max(1.0, max(abs(v) for v in t))
    return u, err <= _TOL * size


def _bisect(feasible, iters: int, f_max: float = 1.0) -> tuple[float, list[float] | None]:
    """Largest f in [0, f_max] with feasible(f) -> (u, True); (0, None) if f = 0 fails."""
    u0, ok0 = feasible(0.0)
    if not ok0:
        return 0.0, None
    lo_f, best = 0.0, u0
    hi_f = min(1.0, f_max)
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
    lo = list(omega_sq_min)
    hi = [max(h, l_) for h, l_ in zip(omega_sq_max, lo, strict=True)]
    want = (demand.thrust_n, demand.roll_nm, demand.pitch_nm, demand.yaw_nm)
    u, ok = _bounded_least_norm(rows, want, lo, hi)
    sat = Saturation()
    if not ok:
        u3, ok3 = _bounded_least_norm(rows[:3], want[:3], lo, hi)
        if ok3:
            # roll, pitch and thrust fit: keep as much yaw as fits
            def with_yaw(f: float) -> tuple[list[float], bool]:
                return _bounded_least_norm(rows, (*want[:3], f * want[3]), lo, hi)
            _, best = _bisect(with_yaw, iters, _reach(rows[3], hi) / abs(want[3]))
            u = best if best is not None else u3
            sat = Saturation(yaw=True)
        else:
            # move thrust towards the middle of its range until roll and pitch fit; no yaw
            mid = sum(k * 0.5 * (a + b) for k, a, b in zip(rows[0], lo, hi, strict=True))

            def toward_mid(f: float) -> tuple[list[float], bool]:
                thrust = mid + f * (want[0] - mid)
                return _bounded_least_norm(rows[:3], (thrust, want[1], want[2]), lo, hi)
            f_t, best = _bisect(toward_mid, iters)
            if best is not None:
                u = best
                rp = False
            else:  # even at mid thrust roll and pitch do not fit: scale them too
                def scaled(f: float) -> tuple[list[float], bool]:
                    return _bounded_least_norm(rows[:3], (mid, f * want[1], f * want[2]),
                                               lo, hi)
                reach = min(_reach(rows[1], hi) / (abs(want[1]) or 1e-300),
                            _reach(rows[2], hi) / (abs(want[2]) or 1e-300))
                _, best = _bisect(scaled, iters, reach)
                u = best if best is not None else [0.5 * (a + b) for a, b in zip(lo, hi,
                                                                                 strict=True)]
                rp = True
            achieved_t = sum(k * v for k, v in zip(rows[0], u, strict=True))
            sat = Saturation(roll_pitch=rp, yaw=want[3] != 0.0,
                             thrust_upper=achieved_t < want[0] - 1e-9,
                             thrust_lower=achieved_t > want[0] + 1e-9)
    u = [min(max(v, a), b) for v, a, b in zip(u, lo, hi, strict=True)]
    got = [sum(c * v for c, v in zip(row, u, strict=True)) for row in rows]
    return Allocation(tuple(u), tuple(math.sqrt(v) for v in u), Wrench(*got), sat)
