"""The prioritised least-squares solution over a set of free variables, as linear maps.

The problem is g w = b (rows of g of order 1, see autopilot.mixing.allocation) solved level by
level: each level's rows in least squares within what the levels before it leave free, and the
least norm among the answers that remain. With the variables outside `free` held, that answer
is linear in what is left for the free ones: w_free = h . b', b' = b - g_held w_held; and the
residual g w - b = -p . b'.

What a held variable j would do if let go follows from the same maps: moving it by dw moves
the free ones by -h g_j dw and each row's result by p g_j dw (the free ones re-solved), which
is what the active set's optimality test reads. Built once per free set, in plain floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Levels = tuple[tuple[int, ...], ...]  # row indices, highest priority first
RANK_TOL = 1e-9  # a row whose part in the remaining freedom is smaller (relative) adds no rank


@dataclass(frozen=True, slots=True)
class FreeSet:
    """The maps for one set of free variables (indices ascending).

    h: per free variable, its weights on b' (one per row); p: rows x rows, residual = -p . b';
    for each held variable j (in `held` order): pg[k] = p g_j (per row), hg[k] = h g_j (per
    free variable), q[k] = |p g_j|^2 over each level's rows and, last, 1 + |h g_j|^2. For the
    solver's loops: fh = (f, *h[f]) per free f, gh = (j, *g_j) per held j."""

    free: tuple[int, ...]
    held: tuple[int, ...]
    h: tuple[tuple[float, ...], ...]
    p: tuple[tuple[float, ...], ...]
    pg: tuple[tuple[float, ...], ...]
    hg: tuple[tuple[float, ...], ...]
    q: tuple[tuple[float, ...], ...]
    fh: tuple[tuple, ...]
    gh: tuple[tuple, ...]


def _dot(a, b) -> float:
    return sum(x * y for x, y in zip(a, b))


def _pinv_lower(t: list[list[float]], rank: int) -> list[list[float]]:
    """The pseudo-inverse (rank x m) of t (m x rank, m <= 2, full column rank, lower
    triangular when square)."""
    m = len(t)
    if rank == m == 1:
        return [[1.0 / t[0][0]]]
    if rank == m == 2:
        a, c, d = t[0][0], t[1][0], t[1][1]
        return [[1.0 / a, 0.0], [-c / (a * d), 1.0 / d]]
    # rank 1, two rows: t is a column
    n2 = t[0][0] ** 2 + t[1][0] ** 2
    return [[t[0][0] / n2, t[1][0] / n2]]


def free_set(g: tuple[tuple[float, ...], ...], levels: Levels, free: tuple[int, ...]
             ) -> FreeSet:
    """The prioritised least-squares maps for the variables in `free` (the others held)."""
    n, m = len(g[0]), len(g)
    k = len(free)
    a = [[g[r][f] for f in free] for r in range(m)]
    proj = [[1.0 if i == j else 0.0 for j in range(k)] for i in range(k)]  # remaining freedom
    x = [[0.0] * m for _ in range(k)]  # the free variables = x . b
    for level in levels:
        basis: list[list[float]] = []
        t: list[list[float]] = []
        for r in level:
            p = [_dot(row, a[r]) for row in proj]
            coef = [_dot(p, e) for e in basis]
            rest = [pi - sum(c * e[i] for c, e in zip(coef, basis)) for i, pi in enumerate(p)]
            norm = math.sqrt(_dot(rest, rest))
            if norm > RANK_TOL * max(1e-300, max((abs(v) for v in a[r]), default=0.0)):
                basis.append([v / norm for v in rest])
                coef.append(norm)
            t.append(coef)
        if not basis:
            continue
        rank = len(basis)
        t = [row + [0.0] * (rank - len(row)) for row in t]
        # what the level still asks, as weights on b: its rows of b less what x makes
        want = [[(1.0 if c == r else 0.0) - sum(a[r][i] * x[i][c] for i in range(k))
                 for c in range(m)] for r in level]
        pt = _pinv_lower(t, rank)
        z = [[sum(pt[e][j] * want[j][c] for j in range(len(level))) for c in range(m)]
             for e in range(rank)]
        for i in range(k):
            for c in range(m):
                x[i][c] += sum(basis[e][i] * z[e][c] for e in range(rank))
        for e in basis:
            for i in range(k):
                for j in range(k):
                    proj[i][j] -= e[i] * e[j]
    # p = I - g_free . x
    p = tuple(tuple((1.0 if r == c else 0.0) - sum(a[r][i] * x[i][c] for i in range(k))
                    for c in range(m)) for r in range(m))
    held = tuple(j for j in range(n) if j not in free)
    pg, hg = [], []
    for j in held:
        gj = [g[r][j] for r in range(m)]
        pg.append(tuple(sum(p[r][c] * gj[c] for c in range(m)) for r in range(m)))
        hg.append(tuple(sum(x[i][c] * gj[c] for c in range(m)) for i in range(k)))
    h = tuple(tuple(row) for row in x)
    q = tuple(tuple(sum(pj[r] ** 2 for r in level) for level in levels)
              + (1.0 + sum(x * x for x in hj),) for pj, hj in zip(pg, hg))
    return FreeSet(free, held, h, p, tuple(pg), tuple(hg), q,
                   tuple((f, *hf) for f, hf in zip(free, h)),
                   tuple((j, *(g[r][j] for r in range(m))) for j in held))
