"""The allocation corpus: the allocator's inputs and the bisecting allocator's answers, recorded
from the demo mission (missions/naviator.yaml) flown in process with the interface cut on and
off; tests/test_allocation.py holds the active-set allocator to them.

Recording: `python -m tests.helpers.allocation_corpus [--out FILE]` flies each flight with the
Autopilot's allocator replaced by a Recorder, which answers with the bisecting allocator of
tests/helpers/bisection_allocator.py (so the flights are today's) and keeps every call. The
cases are deduplicated; every case where the bisecting allocator's fast path failed (it called
BVLS) or a concession was made is kept, and every EASY_EVERY-th of the others.

The file (np.savez_compressed, inputs float64) holds per case: `eff` an index into `rows`
(the distinct 4 x n effectiveness matrices, N or N m per rad^2/s^2), `demand` (thrust N, roll,
pitch, yaw N m), `lo` and `hi` (omega^2 bounds, rad^2/s^2, as the Autopilot passes them),
`iters` (ALLOC_ITER), and the answers `omega_sq`, `achieved` (the wrench, as demand) and
`saturation` (roll_pitch, yaw, thrust_upper, thrust_lower); `bvls` (BVLS calls the case took),
`cut` (CUT_ENABLE of its flight) and `time_s` (sim time) describe where it came from.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import missions
from autopilot.mixing.effectiveness import Effectiveness
from hauv import missionfile as mf
from tests.helpers import bisection_allocator as ref
from tests.helpers.flight import Flight

PATH = Path(__file__).resolve().parents[1] / "data" / "allocation_corpus.npz"
EASY_EVERY = 4  # of the cases the fast path met at once, keep one in this many
FLIGHT_S = 150.0  # sim seconds at most per flight (the demo takes about 70)


@dataclass(frozen=True, slots=True)
class Case:
    """One allocator call: its inputs and the bisecting allocator's answer."""

    rows: tuple[tuple[float, ...], ...]
    demand: tuple[float, float, float, float]
    lo: tuple[float, ...]
    hi: tuple[float, ...]
    iters: int
    omega_sq: tuple[float, ...]
    achieved: tuple[float, float, float, float]
    saturation: tuple[bool, bool, bool, bool]
    bvls: int
    cut: int
    time_s: float


class Recorder:
    """Stands in for the Autopilot's allocator: the bisecting allocator answers (with the
    ALLOC_ITER the Autopilot passes), and each call is kept as a Case."""

    def __init__(self, flight: Flight, cut: int) -> None:
        self.flight, self.cut = flight, cut
        self.cases: list[Case] = []
        self.bvls_calls = 0
        inner = ref._bvls  # counted: BVLS runs only when the fast path found no exact answer

        def counted(*args):
            self.bvls_calls += 1
            return inner(*args)
        ref._bvls = counted

    def allocate(self, eff: Effectiveness, demand, omega_sq_min, omega_sq_max, iters: int):
        before = self.bvls_calls
        out = ref.allocate(eff, demand, omega_sq_min, omega_sq_max, iters)
        a, s = out.achieved, out.saturation
        self.cases.append(Case(
            eff.rows(), (demand.thrust_n, demand.roll_nm, demand.pitch_nm, demand.yaw_nm),
            tuple(omega_sq_min), tuple(omega_sq_max), iters, out.omega_sq,
            (a.thrust_n, a.roll_nm, a.pitch_nm, a.yaw_nm),
            (s.roll_pitch, s.yaw, s.thrust_upper, s.thrust_lower),
            self.bvls_calls - before, self.cut, self.flight.t))
        return out


def fly(cut: int, seed: int = 3) -> list[Case]:
    """The demo mission in AUTO with CUT_ENABLE = cut, until it lands (or FLIGHT_S)."""
    f = Flight({"CUT_ENABLE": cut}, seed=seed)
    saved = ref._bvls
    rec = Recorder(f, cut)
    try:
        f.ap.allocator = rec
        f.boot()
        assert f.c.set_mission(mf.load(missions.path("naviator"), f.c.site)).ok
        assert f.c.start_mission(f.ap.state).ok
        f.run(FLIGHT_S, lambda: not f.c.armed)
    finally:
        ref._bvls = saved
    print(f"cut {cut}: {len(rec.cases)} calls over {f.t:.1f} s, landed {not f.c.armed}, "
          f"{sum(1 for c in rec.cases if c.bvls)} with BVLS", file=sys.stderr)
    return rec.cases


def select(cases: list[Case]) -> list[Case]:
    """Distinct inputs only; all hard or conceded cases, every EASY_EVERY-th easy one."""
    seen: set[tuple] = set()
    out, easy = [], 0
    for c in cases:
        key = (c.rows, c.demand, c.lo, c.hi, c.iters)
        if key in seen:
            continue
        seen.add(key)
        if c.bvls or any(c.saturation):
            out.append(c)
        else:
            easy += 1
            if easy % EASY_EVERY == 0:
                out.append(c)
    return out


def save(cases: list[Case], path: Path) -> None:
    patterns: dict[tuple, int] = {}
    index = [patterns.setdefault(c.rows, len(patterns)) for c in cases]
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        path, rows=np.array(list(patterns), dtype=np.float64),
        eff=np.array(index, dtype=np.int32),
        demand=np.array([c.demand for c in cases], dtype=np.float64),
        lo=np.array([c.lo for c in cases], dtype=np.float64),
        hi=np.array([c.hi for c in cases], dtype=np.float64),
        iters=np.array([c.iters for c in cases], dtype=np.int16),
        omega_sq=np.array([c.omega_sq for c in cases], dtype=np.float64),
        achieved=np.array([c.achieved for c in cases], dtype=np.float64),
        saturation=np.array([c.saturation for c in cases], dtype=bool),
        bvls=np.array([c.bvls for c in cases], dtype=np.int16),
        cut=np.array([c.cut for c in cases], dtype=np.int8),
        time_s=np.array([c.time_s for c in cases], dtype=np.float64))


@dataclass(frozen=True)
class Corpus:
    """The stored corpus as arrays (see the module's docstring for the fields)."""

    rows: np.ndarray
    eff: np.ndarray
    demand: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    iters: np.ndarray
    omega_sq: np.ndarray
    achieved: np.ndarray
    saturation: np.ndarray
    bvls: np.ndarray
    cut: np.ndarray
    time_s: np.ndarray

    def __len__(self) -> int:
        return len(self.eff)

    def effectiveness(self, k: int) -> Effectiveness:
        """Case k's effectiveness, as the Autopilot built it."""
        return Effectiveness(*(tuple(float(x) for x in row) for row in self.rows[self.eff[k]]))


def load(path: Path = PATH) -> Corpus:
    with np.load(path) as z:
        return Corpus(**{name: z[name] for name in Corpus.__dataclass_fields__})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=PATH)
    args = ap.parse_args(argv)
    cases = select(fly(1) + fly(0))
    save(cases, args.out)
    hard = sum(1 for c in cases if c.bvls)
    conceded = sum(1 for c in cases if any(c.saturation))
    print(f"{len(cases)} cases ({hard} with BVLS, {conceded} conceding) -> {args.out} "
          f"({args.out.stat().st_size / 1e6:.2f} MB)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
