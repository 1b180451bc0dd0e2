"""The sweep's two tools beside the campaign: `--rerun K` flies one run again in this process
with the sim's truth log (to explain a row from truth), and `--bench` measures the campaign's
runs per wall second with one worker and with W, side by side on the same runs."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from sitl.sweep.campaign import RunRow, RunSpec, fly

SCALING_TARGET = 0.8  # W workers give at least this times W times one worker's runs per second


def rerun(spec: RunSpec, out: Path) -> int:
    """Fly run spec.run, writing DIR/run-K-truth.csv (sim.truthlog) and DIR/run-K.png; print
    its row and its crossings. 0 if it completed."""
    from sim.truthlog import TruthLog
    out.mkdir(parents=True, exist_ok=True)
    truth_path = out / f"run-{spec.run}-truth.csv"
    log: TruthLog | None = None

    def watch(sim, armed: bool) -> None:
        nonlocal log
        if log is None:
            log = TruthLog(truth_path, len(sim.model.rotors))
        log.step(sim, armed)
    try:
        row = fly(spec, watch)
    finally:
        if log is not None:
            log.close()
    f = row.figures
    from sitl.sweep.out import vehicle_name
    flown = vehicle_name(spec.vehicle or "naviator")
    print(f"run {row.run} of seed {spec.campaign_seed} on {flown}: sim seed {row.seed}, "
          + ("completed" if row.completed else f"FAILED: {row.reason}")
          + f", {row.sim_s:.2f} s of sim time in {row.wall_s:.1f} s")
    for name, x in row.values:
        print(f"  {name} = {x!r}")
    for c in f.crossings:
        print(f"  {c.kind:<6} crossing {c.start_s:.3f}-{c.end_s:.3f} s: "
              f"{c.end_s - c.start_s:.3f} s, largest tilt {c.tilt_deg:.1f} deg"
              + (" (still open at the end)" if c.open else ""))
    print(f"  deepest {f.max_depth_m:.3f} m, peak current of a wetting rotor "
          + (f"{f.peak_current_a:.2f} A" if f.peak_current_a is not None else "-"))
    print(f"  {navigation(f)}")
    print(f"truth: {truth_path}")
    try:
        from sim.plot import plot
        from sim.truthlog import read
        png = out / f"run-{spec.run}.png"
        plot(read(truth_path), png, f"{spec.mission_name} on {flown}, seed "
             f"{spec.campaign_seed}, run {spec.run}")
        print(f"plot:  {png}")
    except ImportError:
        pass
    return 0 if row.completed else 1


def navigation(f) -> str:
    """A run's figures of the estimate under water, in one line (a figure the run has not:
    "-")."""
    def num(x: float | None, fmt: str) -> str:
        return "-" if x is None else format(x, fmt)
    lock = "" if f.dvl_lock_frac is None else f", the DVL locked {f.dvl_lock_frac:.1%} of it"
    return (f"under water {num(f.under_water_s, '.2f')} s{lock}: external velocity aid in use "
            f"{num(f.aid_vel_s, '.2f')} s, position aid {num(f.aid_pos_s, '.2f')} s; the "
            f"estimate's error at most {num(f.est_err_m, '.3f')} m, grown at most "
            f"{num(f.est_drift_m, '.3f')} m since the last GPS fix")


def _timed(specs: list[RunSpec], workers: int) -> tuple[float, list[RunRow]]:
    """Runs per wall second on a fresh local cluster of `workers` (started and warmed up
    before the clock starts), and the rows."""
    from sitl.sweep.engine import Engine
    engine = Engine(workers)
    try:
        engine.warm()
        t0 = time.monotonic()
        rows = engine.run(specs, lambda _row: None)
        return len(specs) / (time.monotonic() - t0), rows
    finally:
        engine.close()


SPIN = "x = 0\nfor i in range(30_000_000):\n    x += i * i"  # about 3 s of pure Python


def capacity(workers: int) -> float:
    """What the machine gives W processes at once: W times one process's time for a fixed
    pure-Python loop over the time W of them take together (W on W free cores)."""
    import subprocess
    import sys

    def spin(n: int) -> float:
        t0 = time.monotonic()
        procs = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(n)]
        for p in procs:
            p.wait(timeout=120)
        return time.monotonic() - t0
    return workers * spin(1) / spin(workers)


def _same(a: list[RunRow], b: list[RunRow]) -> bool:
    """The rows match in everything but wall_s."""
    def key(rows: list[RunRow]) -> list[tuple]:
        return [(r.run, r.seed, r.completed, r.reason, r.figures, r.sim_s, r.values)
                for r in sorted(rows, key=lambda r: r.run)]
    return key(a) == key(b)


def bench(specs: list[RunSpec], workers: int, repeats: int = 2) -> int:
    """One worker and W workers in the order 1, W, W, 1 (repeats pairs), each on the same
    runs; the median rates, their ratio against SCALING_TARGET * W, and whether every
    campaign gave the same rows."""
    import os

    from sitl.bench.cli import machine
    print(f"machine: {machine()}")
    print(f"sweep bench: {len(specs)} runs of {specs[0].mission_name} (seed "
          f"{specs[0].campaign_seed}) with 1 worker and with {workers}, "
          f"order 1,{workers},{workers},1...", flush=True)
    rates: dict[int, list[float]] = {1: [], workers: []}
    first: list[RunRow] | None = None
    same = True
    order: list[int] = []
    for k in range(repeats):
        order += [1, workers] if k % 2 == 0 else [workers, 1]
    caps = []
    for w in order:
        if w == 1:
            caps.append(capacity(workers))
        rate, rows = _timed(specs, w)
        rates[w].append(rate)
        first = first or rows
        same = same and _same(first, rows)
        print(f"  {w} worker{'s' if w > 1 else ' '}: {rate:.3f} runs/s "
              f"({sum(r.completed for r in rows)}/{len(rows)} completed)", flush=True)
    one = statistics.median(rates[1])
    many = statistics.median(rates[workers])
    ratio = many / one
    verdict = "meets" if ratio >= SCALING_TARGET * workers else "MISSES"
    print(f"sweep bench: 1 worker {one:.3f} runs/s, {workers} workers {many:.3f} runs/s = "
          f"{ratio:.2f} x one worker's on {os.cpu_count()} logical CPUs (target >= "
          f"{SCALING_TARGET} x {workers} = {SCALING_TARGET * workers:.1f}: {verdict}); "
          f"rows identical but for wall_s: {'yes' if same else 'NO'}")
    print(f"  the machine itself, measured between them: {workers} pure-Python processes at "
          f"once give {statistics.median(caps):.2f} x one's (runs: "
          + " ".join(f"{c:.2f}" for c in caps) + ")")
    return 0 if same else 1
