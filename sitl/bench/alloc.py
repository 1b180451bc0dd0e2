"""Part 7 of hauv-sitl bench: the allocator's time a call over the recorded corpus
(tests/data/allocation_corpus.npz: the demo mission's allocator calls, cut on and off, every
hard case and a share of the easy ones), in the recorded order through one Allocator built
afresh for each run, as the Autopilot calls it (its caches start empty)."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

CORPUS = Path(__file__).resolve().parents[2] / "tests" / "data" / "allocation_corpus.npz"
TARGET_MEDIAN_US, TARGET_P99_US = 25.0, 120.0


def load_cases(path: Path = CORPUS) -> list[tuple]:
    """The corpus as the allocator's arguments: (effectiveness, demand, min, max, iters)."""
    import numpy as np

    from autopilot.mixing.allocation import Wrench
    from autopilot.mixing.effectiveness import Effectiveness
    with np.load(path) as z:
        effs = [Effectiveness(*(tuple(float(x) for x in row) for row in m)) for m in z["rows"]]
        return [(effs[int(e)], Wrench(*(float(x) for x in d)), [float(x) for x in lo],
                 [float(x) for x in hi], int(it))
                for e, d, lo, hi, it in zip(z["eff"], z["demand"], z["lo"], z["hi"], z["iters"])]


def time_calls(cases: list[tuple]) -> list[float]:
    """Microseconds of each call, in order, through a fresh Allocator."""
    from autopilot.mixing.allocation import Allocator
    alloc = Allocator()
    clock = time.perf_counter
    out = []
    for eff, demand, lo, hi, iters in cases:
        t0 = clock()
        alloc.allocate(eff, demand, lo, hi, iters)
        out.append((clock() - t0) * 1e6)
    return out


def corpus_timing(repeats: int, path: Path = CORPUS) -> tuple[int, list[tuple[float, float]]]:
    """(cases, per run (median, p99) us a call)."""
    cases = load_cases(path)
    runs = []
    for _ in range(repeats):
        t = sorted(time_calls(cases))
        runs.append((statistics.median(t), t[min(len(t) - 1, int(0.99 * len(t)))]))
    return len(cases), runs
