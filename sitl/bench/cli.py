"""hauv-sitl bench: the whole SITL's speed against the bare MAVLink floor, measured side by side
in one run, with the per-tick budget, a paced real-time run, the transitions' quality and a
100-item upload. Medians over repeats; the machine is described in the output.

  1. The floor: a bare pymavlink HIL_SENSOR / HIL_ACTUATOR_CONTROLS ping-pong between two
     processes (sitl.bench.sim), no physics, no control.
  2. The full stack: hauv-sim and hauv-autopilot in lockstep at 400 Hz, the estimator, the
     whole cascade, the allocation and the default streams to a GCS socket, over a fixed
     mission (takeoff, a dive, a breach, RTL), and an air-only one: real-time factor, its
     ratio to (1), and each process's user + system CPU microseconds a frame (from the first
     telemetry, imports and boot done, to the sim's end).
  3. Per tick, in process (microseconds): physics, sensors, codec both ways, estimator, modes
     and control, allocation, telemetry.
  4. Paced (speedup 1) for --paced seconds: the mean frame rate and the fraction of late
     frames (more than one frame behind the wall clock).
  5. The demo mission with the interface cut and without: each crossing's duration, height
     reversal and attitude excursion; the peak current of a wetting rotor and the peak
     vertical acceleration at the first crossing, and their ratios.
  6. Time to upload a 100-item mission on loopback.
  7. The allocator alone over the recorded corpus of the demo mission's calls (sitl.bench.alloc):
     median and p99 microseconds a call.
Both lockstep processes are pinned to one CPU by default (--no-pin: the scheduler decides).
--vehicle NAME|FILE: what (2)-(6) fly (default: the naviator); a mission it cannot complete is
said so in its part, and (7)'s recorded corpus stays the naviator's.
--against DIR: parts 1, 2, 3 and 7 of this checkout and of another (sitl.bench.ab), alternately.
"""

from __future__ import annotations

import os
import platform
import statistics
import sys
import tempfile
from pathlib import Path

from sitl.bench import flights as bf
from sitl.bench.flights import BenchError, StackRun

TARGETS = {"rtf": 15.0, "air_rtf": 15.0, "ratio": 0.5, "rate_err": 0.01, "late": 0.01,
           "cross_s": 1.5, "reversal_m": 0.2, "tilt_deg": 10.0, "cut_ratio": 3.0, "upload_s": 1.0}


def machine() -> str:
    import pymavlink

    from sitl.bench.sim import cpu_name
    try:
        import fastcrc  # noqa: F401
        crc = "native CRC (fastcrc)"
    except ImportError:
        crc = "pure-Python CRC"
    return (f"{cpu_name()}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, "
            f"pymavlink {pymavlink.__version__}, {crc}")


class Sink:
    """A transport that keeps the last datagram and sends nothing (the cost of sendto is the
    kernel's, measured by the full-stack run)."""

    def __init__(self) -> None:
        self.last = b""

    def sendto(self, data: bytes, _addr: object) -> int:
        self.last = data
        return len(data)

    def close(self) -> None:
        pass


STAGES = ("physics", "sensors", "sim encode", "autopilot decode", "estimator",
          "modes and control", "allocation", "autopilot encode", "sim decode", "telemetry")


def per_tick(seconds: float, vehicle: str | None = None) -> dict[str, float]:
    """Mean microseconds per 400 Hz frame of each stage, in one process over a scripted flight
    (takeoff, hover, a dive to 1 m) of the vehicle (vehicles.load; None: the default), as the
    stage timers of the sim, the codec, the links and the autopilot report them."""
    import vehicles
    from autopilot import paramtable
    from autopilot.link.gcs_link import GcsLink
    from autopilot.link.sim_link import SimLink
    from autopilot.loop import Autopilot
    from sim.hil import HilCodec
    from sim.model import load_config
    from sim.simulator import Simulator

    spent = dict.fromkeys(STAGES, 0.0)

    def timer(stage: str, seconds_: float) -> None:
        spent[stage] += seconds_

    sim = Simulator(load_config(vehicle_file=vehicle), seed=1)
    codec = HilCodec()
    ap = Autopilot(paramtable.load(vehicle=vehicles.load(vehicle)))
    sim_sink, gcs_sink = Sink(), Sink()
    sim_link = SimLink(ap, sock=sim_sink)
    gcs = GcsLink(ap, [("127.0.0.1", 9)], sock=gcs_sink)
    sim_link.after_tick.append(gcs.after_tick)
    for part in (sim, codec, ap, sim_link, gcs):
        part.stage_timer = timer
    frames = int(seconds * 400)
    n = len(sim.model.rotors)
    controls, armed = [0.0] * n, False
    sim.step(controls, armed)  # as hauv-sim: the first frame after one stopped step
    for k in range(frames):
        data = codec.frame(sim.output)
        st = ap.state
        c = ap.commander
        if st is not None and c.ready and not c.armed and k < 2000:
            c.arm(st)
            c.takeoff(1.2, st)
        if k == int(frames * 0.5) and st is not None:
            c.goto(3.0, 0.0, 1.2, st)
        if k == int(frames * 0.7) and st is not None:
            c.goto(3.0, 0.0, -1.0, st)
        sim_link.handle(data, ("127.0.0.1", 9))
        replies = codec.decode(sim_sink.last)
        if replies:
            controls, armed = list(replies[-1].controls[:n]), replies[-1].armed
        sim.step(controls, armed)
    if not ap.commander.armed:
        raise RuntimeError("the per-tick flight never armed: the stages timed are not a flight")
    return {k: v / frames * 1e6 for k, v in spent.items()}


def check_vehicle(spec: str | None) -> tuple[str | None, int]:
    """--vehicle as the children get it (a shipped name, or a file's absolute path) and its
    rotors; ValueError in one line (the file's line and the reason) if it cannot be flown."""
    import vehicles
    try:
        v = vehicles.load(spec)
    except vehicles.VehicleError as exc:
        raise ValueError(f"--vehicle {exc}") from None
    if spec is None or spec in vehicles.names():
        return spec, v.n_rotors
    return str(Path(spec).resolve()), v.n_rotors


def _verdict(ok: bool) -> str:
    return "meets" if ok else "MISSES"


def cpu_line(runs: list[StackRun], label: str = "") -> str:
    """The CPU a frame of each lockstep process, medians over runs, against the wall's."""
    ap = [r.autopilot_cpu_us for r in runs if r.autopilot_cpu_us is not None]
    sim = [r.sim_cpu_us for r in runs if r.sim_cpu_us is not None]
    if not ap or not sim:
        return f"   {label}CPU a frame: not readable here (no /proc)"
    a, b = statistics.median(ap), statistics.median(sim)
    wall = 1e6 / statistics.median(r.fps for r in runs)
    return (f"   {label}CPU a frame: hauv-autopilot {a:.1f} us, hauv-sim {b:.1f} us, together "
            f"{a + b:.1f} of the {wall:.1f} us of wall")


def main(argv: list[str] | None = None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="hauv-sitl bench", description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="repeats of (1), (2), (6)")
    ap.add_argument("--paced", type=float, default=60.0, metavar="S",
                    help="seconds of the paced run (4)")
    ap.add_argument("--tick-seconds", type=float, default=20.0, metavar="S",
                    help="sim seconds of the in-process per-tick run (3)")
    ap.add_argument("--no-pin", action="store_true", help="do not pin both processes")
    ap.add_argument("--skip", default="", help="comma-separated parts to skip (1-7)")
    ap.add_argument("--keep", default=None, metavar="DIR",
                    help="keep every run's logs (tlog, truth log, process logs) in DIR")
    ap.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="what flies: a shipped vehicle (`hauv-sitl vehicle list`) or a vehicle "
                         "file (default: naviator); part 7's corpus is the naviator's")
    ap.add_argument("--against", default=None, metavar="DIR",
                    help="compare with another checkout of this project (e.g. a git worktree "
                         "of main): parts 1, 2, 3 and 7 run alternately on both, each side in "
                         "its own processes; medians and ratios this/DIR")
    ap.add_argument("--json", default=None, metavar="FILE",
                    help="with --against: also write every run, the medians and the ratios here")
    args = ap.parse_args(argv)
    if args.against is not None:
        from sitl.bench.ab import main as against
        return against(args)
    if args.json is not None:
        print("hauv-sitl bench: --json needs --against DIR", file=sys.stderr)
        return 2
    try:
        vehicle, n_rotors = check_vehicle(args.vehicle)
    except ValueError as exc:
        print(f"hauv-sitl bench: {exc}", file=sys.stderr)
        return 2
    import signal

    def terminate(*_: object) -> None:
        raise KeyboardInterrupt  # the runs' context managers end their children

    signal.signal(signal.SIGTERM, terminate)
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    cpu = None
    if not args.no_pin and hasattr(os, "sched_getaffinity"):
        cpu = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpu})
    print(f"machine: {machine()}")
    pin = f"pinned to CPU {cpu}" if cpu is not None else "unpinned"
    print(f"vehicle: {Path(vehicle).name if vehicle else 'naviator'} ({n_rotors} rotors)")
    print(f"lockstep processes: {pin}; repeats {args.repeats}, medians shown\n", flush=True)
    from sitl.bench.sim import echo_floor
    T = TARGETS
    with tempfile.TemporaryDirectory(prefix="hauv-bench-") as d:
        tmp = Path(args.keep or d)
        tmp.mkdir(parents=True, exist_ok=True)
        w = bf.Where(tmp, cpu, vehicle)
        floor = rtf = None
        if "1" not in skip or "2" not in skip:
            floors: list[float] = []
            stacks: list[StackRun] = []
            airs: list[StackRun] = []
            no_stack = no_air = ""
            for k in range(args.repeats):  # side by side: floor, stacks, floor, stacks...
                if "1" not in skip:
                    floors.append(echo_floor(4000, cpu))
                if "2" not in skip:
                    if not no_stack:
                        try:
                            stacks.append(bf.full_stack(w, k))
                        except BenchError as exc:
                            no_stack = str(exc)
                    if not no_air:
                        try:
                            airs.append(bf.full_stack(w, k, bf.AIR_MISSION, "air"))
                        except BenchError as exc:
                            no_air = str(exc)
            if floors:
                floor = statistics.median(floors)
                print(f"1. floor (bare pymavlink HIL echo): {floor:8.0f} round trips/s   runs: "
                      + " ".join(f"{x:.0f}" for x in floors))
            if no_stack:
                print(f"2. full stack: {no_stack}")
            elif stacks:
                rtf = statistics.median(x.rtf for x in stacks)
                fps = statistics.median(x.fps for x in stacks)
                print(f"2. full stack, lockstep at 400 Hz: {fps:8.0f} frames/s = {rtf:.1f}x "
                      f"real time   runs: " + " ".join(f"{x.rtf:.1f}x" for x in stacks))
                print(cpu_line(stacks))
                print(f"   target >= {T['rtf']:.0f}x: {_verdict(rtf >= T['rtf'])}")
                if floor:
                    print(f"   ratio to the floor: {fps / floor:.2f} (target >= "
                          f"{T['ratio']}: {_verdict(fps / floor >= T['ratio'])})")
            if no_air:
                print(f"   air only: {no_air}")
            elif airs:
                air = statistics.median(x.rtf for x in airs)
                print(f"   air only (takeoff to 3 m, 10 m north, home to land): {air:.1f}x real "
                      f"time, {statistics.median(x.fps for x in airs):.0f} frames/s   runs: "
                      + " ".join(f"{x.rtf:.1f}x" for x in airs)
                      + f"   (target >= {T['air_rtf']:.0f}x: {_verdict(air >= T['air_rtf'])})")
                print(cpu_line(airs, "air only, "))
            print(flush=True)
        if "3" not in skip:
            per = per_tick(args.tick_seconds, vehicle)
            total = sum(per.values())
            print(f"3. per tick, in one process ({args.tick_seconds:g} s of takeoff, hover "
                  "and a dive; us per frame):")
            for k in STAGES:
                print(f"   {k:<20} {per[k]:7.1f}")
            print(f"   {'total':<20} {total:7.1f}   (15x real time at 400 Hz leaves "
                  f"{1e6 / (15 * 400):.0f} us a frame for both processes and the link)\n",
                  flush=True)
        if "4" not in skip:
            rate, late = bf.paced(args.paced, w)
            print(f"4. paced at speedup 1 for {args.paced:g} s: {rate:.1f} frames/s "
                  f"({abs(rate / 400 - 1) * 100:.2f}% from 400), late frames {late * 100:.2f}%")
            print(f"   targets within 1% and under 1% late: "
                  f"{_verdict(abs(rate / 400 - 1) <= T['rate_err'] and late < T['late'])}\n",
                  flush=True)
        if "5" not in skip:
            on, off = bf.transitions(w, 1), bf.transitions(w, 0)
            print("5. the demo mission's crossings (seed 3):")
            for name, r in (("cut", on), ("no cut", off)):
                print(f"   {name:<7} " + "; ".join(
                    f"{dur:.2f} s, reversal {rev:.2f} m, tilt {tilt:.1f} deg"
                    for dur, rev, tilt in r["crossings"])
                    + ("" if r["done"] else "  (mission NOT completed)"))
            rc = off["current_a"] / max(on["current_a"], 1e-9)
            ra = off["accel_m_s2"] / max(on["accel_m_s2"], 1e-9)
            print(f"   first crossing, wetting rotor's peak current: cut {on['current_a']:.1f} A,"
                  f" no cut {off['current_a']:.1f} A, ratio {rc:.1f}")
            print(f"   first crossing, peak vertical acceleration: cut {on['accel_m_s2']:.1f},"
                  f" no cut {off['accel_m_s2']:.1f} m/s^2, ratio {ra:.1f}")
            rows = on["crossings"]
            print(f"   targets: crossings <= {T['cross_s']} s "
                  f"{_verdict(all(r[0] <= T['cross_s'] for r in rows))}, reversal <= "
                  f"{T['reversal_m']} m {_verdict(all(r[1] <= T['reversal_m'] for r in rows))},"
                  f" tilt <= {T['tilt_deg']:.0f} deg "
                  f"{_verdict(all(r[2] <= T['tilt_deg'] for r in rows))}, cut ratios >= "
                  f"{T['cut_ratio']:.0f} {_verdict(min(rc, ra) >= T['cut_ratio'])}\n",
                  flush=True)
        if "6" not in skip:
            times = bf.upload_100(w, args.repeats)
            med = statistics.median(times)
            print(f"6. 100-item mission upload on loopback: {med * 1000:.0f} ms   runs: "
                  + " ".join(f"{x * 1000:.0f}" for x in times)
                  + f"   (target < 1 s: {_verdict(med < T['upload_s'])})", flush=True)
    if "7" not in skip:
        from sitl.bench import alloc
        if not alloc.CORPUS.exists():
            print(f"7. allocation over the corpus: skipped, no {alloc.CORPUS}")
            return 0
        n, runs = alloc.corpus_timing(args.repeats)
        med = statistics.median(r[0] for r in runs)
        p99 = statistics.median(r[1] for r in runs)
        print(("\n" if "6" not in skip else "")
              + f"7. allocation over the corpus ({n} calls of the demo mission, cut on and off"
              + ("; the naviator's, whatever --vehicle" if vehicle else "") + "):"
              f" median {med:.1f} us, p99 {p99:.1f} us a call   runs: "
              + " ".join(f"{a:.1f}/{b:.1f}" for a, b in runs))
        print(f"   targets median <= {alloc.TARGET_MEDIAN_US:.0f} us "
              f"{_verdict(med <= alloc.TARGET_MEDIAN_US)}, p99 <= {alloc.TARGET_P99_US:.0f} us "
              f"{_verdict(p99 <= alloc.TARGET_P99_US)}")
    return 0
