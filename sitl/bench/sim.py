"""hauv-sim bench: physics cost per step, and lockstep speed against a bare pymavlink UDP echo.

Measured side by side in one run and repeated; medians are printed with the machine.
  1. In-process: microseconds per frame of physics (rigid body, motors, battery), sensors and
     the HIL codec, in four regimes (hover in air, cruise in water, across the surface, on the
     pad), and the two wet ones again in Hs 0.2 m, Tp 3 s waves; the wave sum alone.
  2. The floor: a ping-pong of one packed HIL_SENSOR and one HIL_ACTUATOR_CONTROLS between two
     processes, each parsing what it gets: no physics, no control.
  3. Lockstep: hauv-sim at --speedup 0 against the same trivial responder process.
Both processes of (2) and (3) are pinned to one core by default (a cross-core wake-up costs
more than a whole physics step here); --no-pin lets the scheduler place them.
"""

from __future__ import annotations

import argparse
import os
import platform
import socket
import statistics
import subprocess
import sys
import time

from pymavlink.dialects.v20 import common as mavlink

HOVER = 0.49994
WAVES = {"wave_hs_m": 0.2, "wave_tp_s": 3.0}
FIRST_WAIT_S = 60.0  # the trivial responder's wait for its first datagram (a peer starting)


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


# --- in-process cost -------------------------------------------------------------------------
def _regimes() -> dict[str, dict]:
    """Each regime: where it starts, the command of every rotor (a fraction of its full scale),
    armed or not, the CG held at its depth, the world's overrides."""
    return {
        "air hover": {"start": (5.0, 5.0, -10.0), "cmd": HOVER, "armed": True},
        "under water": {"start": (5.0, 5.0, 1.5), "cmd": 0.02, "armed": True,
                        "pin_depth": True},
        "surface band": {"start": (5.0, 5.0, 0.0), "cmd": 0.2, "armed": True,
                         "pin_depth": True},
        "on the pad": {"start": None, "cmd": 0.0, "armed": False},
        "under water, Hs 0.2 m waves": {"start": (5.0, 5.0, 1.5), "cmd": 0.02,
                                        "armed": True, "pin_depth": True, "world": WAVES},
        "surface band, Hs 0.2 m waves": {"start": (5.0, 5.0, 0.0), "cmd": 0.2,
                                         "armed": True, "pin_depth": True, "world": WAVES},
    }


def time_core(steps: int, repeats: int) -> dict[str, dict[str, float]]:
    """Median microseconds per frame: physics, sensors (sampled in the step: IMU, GPS and the
    reports due), codec (pack + decode), each from the stages' own timers."""
    from sim.hil import HilCodec
    from sim.model import load_config
    from sim.simulator import Simulator

    reply = mavlink.MAVLink_hil_actuator_controls_message(
        0, [HOVER] * 16, 128, 0).pack(mavlink.MAVLink(None, 1, 1))
    regimes = _regimes()
    runs = {name: {"physics": [], "sensors": [], "codec": []} for name in regimes}
    cfgs = {name: load_config(overrides=r.get("world")) for name, r in regimes.items()}
    for _ in range(repeats):  # the regimes interleaved: the machine's drift meets them all
        for name, r in regimes.items():
            sim = Simulator(cfgs[name], start_ned_m=r["start"], seed=1)
            cmd = [r["cmd"]] * len(sim.model.rotors)  # every rotor of the vehicle
            hil = HilCodec()
            for _ in range(50):
                sim.step(cmd, r["armed"])
            spent = {"physics": 0.0, "sensors": 0.0, "sim encode": 0.0, "sim decode": 0.0}

            def timer(stage: str, seconds: float, spent: dict[str, float] = spent) -> None:
                spent[stage] += seconds

            sim.stage_timer = hil.stage_timer = timer
            for _ in range(steps):
                if r.get("pin_depth"):  # hold the CG at its depth: the regime is what is timed
                    sim.body.state[2] = r["start"][2]
                    sim.body.state[5] = 0.0
                sim.step(cmd, r["armed"])
                hil.frame(sim.output)
                hil.decode(reply)
            got = runs[name]
            got["physics"].append(spent["physics"] / steps * 1e6)
            got["sensors"].append(spent["sensors"] / steps * 1e6)
            got["codec"].append((spent["sim encode"] + spent["sim decode"]) / steps * 1e6)
    return {name: {k: statistics.median(v) for k, v in got.items()} for name, got in runs.items()}


def time_wave_sum(calls: int, repeats: int) -> float:
    """Median microseconds of one sea patch (the whole wave sum at a point: sim.sea)."""
    from sim.model import load_config
    from sim.sea import Sea, SeaParams

    sea = Sea(SeaParams.from_values(load_config(overrides=WAVES).values), 1)
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(calls):
            sea.patch(5.0, 5.0, 0.3, k * 0.02)
        runs.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(runs)


# --- processes -------------------------------------------------------------------------------
def _pin(pid: int, cpu: int | None) -> None:
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(pid, {cpu})


def responder(port: int, idle_s: float) -> None:
    """Trivial autopilot: parse each datagram, answer HIL_SENSOR with constant controls.

    Prints "frames seconds" (first to last reply) when idle for idle_s after the first
    datagram (before it, up to FIRST_WAIT_S: its peer is a process still starting).
    """
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.settimeout(FIRST_WAIT_S)
    mav = mavlink.MAVLink(None, 1, 1)
    mav.robust_parsing = True
    ctl = mavlink.MAVLink_hil_actuator_controls_message(0, [HOVER] * 16, 128, 0)
    frames, t_first, t_last = 0, 0.0, 0.0
    print("ready", flush=True)
    while True:
        try:
            data, addr = sock.recvfrom(65535)
        except TimeoutError:
            break
        sock.settimeout(idle_s)
        for m in mav.parse_buffer(data) or []:
            if m.get_msgId() == mavlink.MAVLINK_MSG_ID_HIL_SENSOR:
                ctl.time_usec = m.time_usec
                sock.sendto(ctl.pack(mav), addr)
                t_last = time.perf_counter()
                if frames == 0:
                    t_first = t_last
                frames += 1
    print(f"{frames} {t_last - t_first:.6f}", flush=True)


def _start_responder(cpu: int | None, idle_s: float) -> tuple[subprocess.Popen, int]:
    from sitl.launcher import free_udp_port
    port = free_udp_port()
    proc = subprocess.Popen([sys.executable, "-m", "sitl.bench.sim", "--role", "responder",
                             "--port", str(port), "--idle", str(idle_s)],
                            stdout=subprocess.PIPE, text=True)
    _pin(proc.pid, cpu)
    assert proc.stdout is not None
    if proc.stdout.readline().strip() != "ready":
        proc.kill()
        raise RuntimeError("bench responder did not start")
    return proc, port


def _end(proc: subprocess.Popen, timeout_s: float = 30.0) -> str:
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return out or ""


def pinger(port: int, round_trips: int) -> None:
    """The floor's other end: send a packed HIL_SENSOR, parse the reply; print round trips/s."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(2.0)
    mav = mavlink.MAVLink(None, 1, 25)
    sensor = mavlink.MAVLink_hil_sensor_message(0, *([0.5] * 13), 0x1FFF)
    t0 = time.perf_counter()
    for k in range(round_trips):
        sensor.time_usec = k * 2500
        sock.sendto(sensor.pack(mav), ("127.0.0.1", port))
        mav.parse_buffer(sock.recv(65535))
    print(f"{round_trips / (time.perf_counter() - t0):.3f}", flush=True)


def echo_floor(round_trips: int, cpu: int | None) -> float:
    """Round trips per second of the bare pymavlink HIL ping-pong (two fresh processes)."""
    proc, port = _start_responder(cpu, idle_s=0.5)
    ping = subprocess.Popen([sys.executable, "-m", "sitl.bench.sim", "--role", "pinger",
                             "--port", str(port), "--count", str(round_trips)],
                            stdout=subprocess.PIPE, text=True)
    _pin(ping.pid, cpu)
    try:
        rate = float(_end(ping, timeout_s=600).split()[0])
    finally:
        _end(proc)
    return rate


def lockstep_rate(sim_seconds: float, cpu: int | None) -> float:
    """Frames per second of hauv-sim in lockstep with the trivial responder."""
    proc, port = _start_responder(cpu, idle_s=1.0)
    sim = subprocess.Popen([sys.executable, "-m", "sim.cli", "--autopilot", f"127.0.0.1:{port}",
                            "--speedup", "0", "--start", "5,5,10",
                            "--duration", str(sim_seconds)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _pin(sim.pid, cpu)
    try:
        sim.wait(timeout=600)
    finally:
        if sim.poll() is None:
            sim.kill()
            sim.wait()
    frames, seconds = _end(proc).split()
    return int(frames) / float(seconds)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hauv-sim bench", description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="repeats of each measurement")
    ap.add_argument("--steps", type=int, default=4000, help="frames per in-process run")
    ap.add_argument("--seconds", type=float, default=10.0, help="sim seconds per lockstep run")
    ap.add_argument("--no-pin", action="store_true", help="do not pin both processes to a core")
    ap.add_argument("--role", help=argparse.SUPPRESS)
    ap.add_argument("--port", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--idle", type=float, default=1.0, help=argparse.SUPPRESS)
    ap.add_argument("--count", type=int, default=4000, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.role == "responder":
        responder(args.port, args.idle)
        return 0
    if args.role == "pinger":
        pinger(args.port, args.count)
        return 0

    cpu = None
    if not args.no_pin and hasattr(os, "sched_getaffinity"):
        cpu = min(os.sched_getaffinity(0))
    pin = f"both processes pinned to CPU {cpu}" if cpu is not None else "unpinned"
    print(f"machine: {cpu_name()}, {os.cpu_count()} logical CPUs, Python "
          f"{platform.python_version()}, {pin}")
    print(f"repeats: {args.repeats} (medians shown)\n")
    core = time_core(args.steps, args.repeats)
    print("per frame at 400 Hz, in process (us):      physics  sensors  codec   physics+sensors")
    for name, c in core.items():
        print(f"  {name:<40} {c['physics']:7.1f}  {c['sensors']:7.1f}  {c['codec']:5.1f}   "
              f"{c['physics'] + c['sensors']:7.1f}")
    from sim.sea import PATCH_S
    patch_us, every = time_wave_sum(args.steps, args.repeats), round(PATCH_S * 400)
    both = {k: c["physics"] + c["sensors"] for k, c in core.items()}
    print(f"  the waves: one sum of the components {patch_us:.1f} us, one every {every} frames "
          f"({patch_us / every:.1f} us a frame; summed every frame it would be {patch_us:.0f});"
          " physics + sensors in waves over the pool's: " + ", ".join(
              f"{w} {both[w + ', Hs 0.2 m waves'] - both[w]:+.1f} us "
              f"({both[w + ', Hs 0.2 m waves'] / both[w]:.2f}x)"
              for w in ("under water", "surface band")))
    floors, locks = [], []
    for _ in range(args.repeats):
        floors.append(echo_floor(int(args.seconds * 400), cpu))
        locks.append(lockstep_rate(args.seconds, cpu))
    floor, lock = statistics.median(floors), statistics.median(locks)
    print("\nover UDP (frames or round trips per second):")
    print(f"  bare pymavlink HIL echo (the floor)      {floor:8.0f}   runs: "
          + " ".join(f"{x:.0f}" for x in floors))
    print(f"  hauv-sim lockstep, trivial responder     {lock:8.0f}   runs: "
          + " ".join(f"{x:.0f}" for x in locks))
    print(f"  ratio lockstep / floor                   {lock / floor:8.2f}   (target >= 0.6)")
    print(f"  real-time factor at 400 Hz               {lock / 400:8.1f}x")
    print("  physics + sensors per frame (target <= 50 us): " + ", ".join(
        f"{name} {c['physics'] + c['sensors']:.1f}" for name, c in core.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
