"""The flights of hauv-sitl bench (sitl.bench.cli): the full stack in lockstep over a mission with
its CPU a frame (part 2), the paced run (4), the demo mission's crossings with the cut and
without (5), the 100-item upload (6). Each run picks its own ports and sends to no ground
station but the bench's own."""

from __future__ import annotations

import contextlib
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from sitl.launcher import Options, Sitl, free_udp_port

BENCH_MISSION = """mission:
  - takeoff: {alt: 1.2}
  - waypoint: {north: 4, east: 0, alt: 1.0}
  - waypoint: {north: 4, east: 0, alt: -1.0}
  - waypoint: {north: 4, east: 0, alt: 1.2}
  - rtl: {}
"""
AIR_MISSION = """mission:
  - takeoff: {alt: 3.0}
  - waypoint: {north: 10, east: 0, alt: 3.0}
  - rtl: {}
"""  # the landing is back on the pad: 10 m north is over the water


@dataclass(frozen=True)
class Where:
    """Where the runs go: the log folder, the CPU both processes are pinned to (None: the
    scheduler's choice) and the vehicle they fly. Every run picks its own ports and sends to no
    ground station but the bench's own."""

    tmp: Path
    cpu: int | None
    vehicle: str | None = None  # what flies (vehicles.load: a name or a file; None: default)

    def options(self, name: str, speedup: float = 0.0) -> Options:
        return Options(self.tmp / name, name, speedup=speedup, sim_port=free_udp_port(),
                       cpu=self.cpu, default_outs=False, vehicle=self.vehicle)

    def vehicle_args(self) -> list[str]:
        """--vehicle for hauv-sim and hauv-autopilot started here (none for the default)."""
        return [] if self.vehicle is None else ["--vehicle", self.vehicle]


@dataclass(frozen=True)
class StackRun:
    """One lockstep flight: its real-time factor and frames a second (sim time over the wall
    time from both processes started to the sim's end, as every version of the bench measures
    them), and each process's user + system CPU microseconds a frame from the first telemetry
    (imports and boot done, frames flowing) to the sim's end (None: not readable here)."""

    rtf: float
    fps: float
    autopilot_cpu_us: float | None = None
    sim_cpu_us: float | None = None


def cpu_us_a_frame(start_s: float | None, end_s: float | None, frames: float) -> float | None:
    """CPU microseconds a frame between two readings of a process's CPU seconds (None if
    either is missing or no frame passed)."""
    if start_s is None or end_s is None or frames <= 0:
        return None
    return (end_s - start_s) / frames * 1e6


def full_stack(w: Where, k: int, text: str = BENCH_MISSION, name: str = "stack") -> StackRun:
    """One lockstep flight of a mission (YAML text; BENCH_MISSION by default), from the upload
    to the sim's end."""
    from sitl.flight import fly, ground_station
    mission = w.tmp / f"{name}.yaml"
    mission.write_text(text)
    opt = w.options(f"{name}{k}")
    gcs, port = ground_station()
    opt.outs.append(f"udp:127.0.0.1:{port}")
    opt.stop_on_disarm_s, opt.duration_s = 0.5, 600.0
    with contextlib.closing(gcs), Sitl(opt) as sitl:
        t0 = time.monotonic()

        def alive() -> None:
            sitl.run_for(0.0)  # keep the tlog going
            sitl.check()
        gcs.wait(lambda: "ATTITUDE" in gcs.last, "the vehicle's telemetry", each=alive,
                 every_s=0.1)
        cpu0 = sitl.cpu_s()
        boot_s = gcs.last["ATTITUDE"].time_boot_ms / 1000.0  # the autopilot's sim time
        if not fly(sitl, str(mission), gcs, True, 300.0):
            what = {"stack": "the mission with a dive and a breach", "air": "the air-only "
                    "mission"}.get(name, f"the {name} mission")
            raise BenchError(f"{what} did not complete on {Path(w.vehicle or 'naviator').name}"
                             ": no real-time factor measured")
        while not sitl.sim_done:
            sitl.run_for(0.05)
        wall = time.monotonic() - t0
        cpu1 = sitl.cpu_s()
    from sim.truthlog import read
    t = read(sitl.truth)["t_s"]
    frames = (t[-1] - max(t[0], boot_s)) * 400.0
    return StackRun((t[-1] - t[0]) / wall, (t[-1] - t[0]) * 400.0 / wall,
                    *(cpu_us_a_frame(cpu0.get(c), cpu1.get(c), frames)
                      for c in ("autopilot", "sim")))


def paced(seconds: float, w: Where) -> tuple[float, float]:
    """(mean frames per second, fraction of late frames) of a hover at speedup 1, from the
    sim's own counters."""
    import json
    import subprocess
    port = free_udp_port()
    stats = w.tmp / "paced-stats.json"
    ap = subprocess.Popen([sys.executable, "-m", "autopilot.cli", "--sim",
                           f"udpin:127.0.0.1:{port}", "--height", "1.5", "--no-default-outs",
                           *w.vehicle_args()],
                          stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    try:
        sim = subprocess.run([sys.executable, "-m", "sim.cli", "--autopilot",
                              f"127.0.0.1:{port}", "--speedup", "1", "--duration",
                              str(seconds), "--stats", str(stats), *w.vehicle_args()],
                             capture_output=True, text=True, timeout=seconds * 3 + 60)
    finally:
        ap.terminate()
        ap.wait(timeout=30)
    if not stats.exists():
        raise RuntimeError(f"hauv-sim wrote no counters: {sim.stderr[-300:]}")
    c = json.loads(stats.read_text())
    return c["frames"] / c["wall_s"], c["late_frames"] / max(1, c["frames"])


def transitions(w: Where, cut: int) -> dict:
    """The demo mission, cut on or off: whether it completed, and its crossing_figures."""
    import missions
    from sim.truthlog import read
    from sitl.flight import fly, ground_station
    opt = w.options(f"cut{cut}")
    opt.params = str(w.tmp / f"cut{cut}.yaml")
    # without the cut the dive bounces off the water: the crossing timeout only reports, so
    # that the mission flies on and its crossings are measured as the cut's are
    Path(opt.params).write_text(f"CUT_ENABLE: {cut}\n" + ("" if cut else "FS_CROSS_ACTION: 0\n"))
    gcs, port = ground_station()
    opt.outs.append(f"udp:127.0.0.1:{port}")
    opt.stop_on_disarm_s, opt.duration_s, opt.seed = 0.5, 150.0, 3  # the demo takes ~70 s
    with contextlib.closing(gcs), Sitl(opt) as sitl:
        done = fly(sitl, str(missions.path("naviator")), gcs, True, 400.0)
        while not sitl.sim_done:
            sitl.run_for(0.05)
    return {"done": bool(done), **crossing_figures(read(sitl.truth))}


def crossing_figures(log: dict[str, list[float]]) -> dict:
    """Of a truth log: per crossing (duration s, height reversal m, largest tilt deg), and the
    first crossing's peaks (wetting rotor A, vertical accel m/s^2)."""
    from sim.truthlog import crossing_peaks, crossings
    spans = crossings(log)
    t, up = log["t_s"], log["up_m"]
    rows = []
    for a, b in spans:
        ks = [k for k, tk in enumerate(t) if a - 0.5 <= tk <= b + 0.5]
        hs = [up[k] for k in ks]
        going_down = hs[0] > hs[-1]
        reversal = max((h - min(hs[:i + 1]) if going_down else max(hs[:i + 1]) - h)
                       for i, h in enumerate(hs))
        tilt = max(max(abs(log["roll_deg"][k]), abs(log["pitch_deg"][k])) for k in ks)
        rows.append((b - a, reversal, tilt))
    cur, _bus, acc = crossing_peaks(log, spans[:1])
    return {"crossings": rows, "current_a": cur, "accel_m_s2": acc}


def upload_100(w: Where, repeats: int) -> list[float]:
    """Seconds to upload a 100-item mission (99 waypoints and an RTL) over loopback."""
    from gcs.client import Vehicle
    from hauv import mission as msn
    opt = w.options("upload", speedup=1.0)
    port = free_udp_port()
    opt.outs.append(f"udp:127.0.0.1:{port}")
    with Sitl(opt) as sitl:
        v = Vehicle(f"udpin:127.0.0.1:{port}", 15.0)
        try:
            v.wait(lambda: "HEARTBEAT" in v.last, "the heartbeat",
                   each=lambda: sitl.run_for(0.0))
            lat, lon, alt = v.origin()
            site = msn.Site(lat, lon, alt)
            items = []
            for k in range(99):
                la, lo = msn.from_local(3.0 + 0.1 * k, 2.0, site)
                items.append(msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=la, lon_deg=lo,
                                             alt_m=1.0 + 0.01 * k))
            items.append(msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH))
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                v.mission_upload(items)
                times.append(time.perf_counter() - t0)
            if len(v.mission_download()) != 100:
                raise RuntimeError("the 100 items did not all arrive")
            return times
        finally:
            v.close()


class BenchError(RuntimeError):
    """A part that could not measure on this vehicle (its flight did not complete)."""

