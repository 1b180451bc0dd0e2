"""A SITL for a test: both real processes (sitl.launcher) on free loopback ports, in a folder
of its own, with a connected ground-station client (`gcs.client.Vehicle` driven by
`gcs.actions`, the code `hauv-gcs` runs) whose waits count sim time. The pytest plugin
(sitl/pytest_plugin.py) hands one to each test as the `hauv_sitl` fixture; it works without
pytest too:

    with HauvSitl(Path("run")) as s:
        s.vehicle.takeoff(2.0)
        print(s.truth().up_m)
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from pathlib import Path

import yaml

from gcs import actions as act
from gcs.client import GcsError, Vehicle
from hauv import mission as msn
from hauv.ports import HOST
from sim.truthlog import OMEGA, WET, rotor_column, rotor_count
from sitl.launcher import LaunchError, Options, Sitl, free_udp_port

WET_FRACTION = 0.5  # a rotor counts as wet in truth() from this much of its disc under water
BOOT_TIMEOUT_S = 30.0  # wall time for the vehicle's first heartbeat and its calibration
LOG_TAIL_LINES = 15


class SitlError(AssertionError):
    """A refusal (with the vehicle's reason) or a wait that ran out (naming what it waited
    for). An AssertionError, so that pytest reports it as a test failure."""


@dataclass(frozen=True)
class Truth:
    """The simulator's ground truth at t_s (sim time, s): position from home (m, north, east,
    up: negative under water, the CG), attitude (deg, ZYX Euler), per rotor in motor order
    wet (at least WET_FRACTION of the disc under water) and speed (rad/s)."""

    t_s: float
    north_m: float
    east_m: float
    up_m: float
    roll_deg: float
    pitch_deg: float
    yaw_deg: float
    wet: tuple[bool, ...]
    omega_rad_s: tuple[float, ...]


@dataclass(frozen=True)
class Logs:
    """Where a run's logs are: the ground station's tlog, the sim's truth CSV and the two
    processes' own logs."""

    tlog: Path
    truth: Path
    autopilot: Path
    sim: Path


def last_row(path: Path) -> dict[str, float] | None:
    """The truth log's last complete row as {column: value}, None before the first."""
    with path.open("rb") as f:
        head = f.readline().decode().strip().split(",")
        size = f.seek(0, os.SEEK_END)
        start = max(0, size - 16384)
        f.seek(start)
        lines = f.read().decode(errors="replace").split("\n")
    # the first line read may be cut (unless read from the top); the last is after the
    # final newline (empty) or a row still being written
    for line in reversed(lines[1:-1] if start else lines[:-1]):
        cells = line.split(",")
        if len(cells) == len(head) and cells[0] != "t_s":
            try:
                return {h: float(x) for h, x in zip(head, cells, strict=True)}
            except ValueError:
                continue
    return None


def tail(path: Path, n: int = LOG_TAIL_LINES) -> str:
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return "(no log)"
    return "\n".join(lines[-n:]) or "(empty)"


class SitlVehicle:
    """The vehicle of a test's SITL as a ground station sees it. Every call raises SitlError
    with the vehicle's refusal or what it waited for; timeouts count sim time."""

    def __init__(self, v: Vehicle, alive) -> None:
        self.client = v  # the gcs.client.Vehicle, for anything below (param_get, command, ...)
        self._alive = alive

    def _do(self, fn, *args):
        try:
            return fn(self.client, *args)
        except GcsError as exc:
            self._alive()  # a dead process explains a timeout better than the timeout
            raise SitlError(str(exc)) from None

    def arm(self) -> None:
        self._do(act.arm)

    def disarm(self, force: bool = False) -> None:
        self._do(act.disarm, force)

    def mode(self, name: str) -> None:
        self._do(Vehicle.set_mode, name)

    def takeoff(self, alt_m: float, timeout_s: float = 60.0) -> None:
        """GUIDED, arm, climb to alt_m above the surface; returns there."""
        self._do(act.takeoff, alt_m)
        self._do(act.wait_height, alt_m, timeout_s)

    def goto(self, north_m: float, east_m: float, up_m: float, timeout_s: float = 120.0) -> None:
        """Fly in GUIDED to (north_m, east_m) from home at up_m above the surface (< 0: a
        depth; it dives or breaches on the way); returns there."""
        lat, lon = self._do(lambda v: msn.from_local(north_m, east_m, act.site(v)))
        self._do(act.reposition, lat, lon, up_m)
        self._do(act.wait_at, north_m, east_m, up_m, timeout_s)

    def land(self) -> None:
        self._do(act.land)

    def upload(self, path: str | Path) -> int:
        """Upload a mission file (YAML, QGC WPL 110, .plan); the number of items."""
        return self._do(act.upload, str(path))

    def start_mission(self) -> None:
        """MISSION_START; returns once the vehicle says it is armed (so that a wait_landed
        after it waits for the mission's landing, not the pad's disarmed state)."""
        self._do(act.start_mission)
        self._do(lambda v: v.wait(lambda: v.armed, "the armed heartbeat", timeout_s=10.0))

    def wait_landed(self, timeout_s: float = 300.0) -> None:
        """Until the vehicle has landed and disarmed."""
        self._do(act.wait_disarmed, timeout_s)

    def status(self) -> act.Status:
        """mode, armed, medium, up_m, north_m, east_m, wet: the telemetry's view."""
        return self._do(act.status)


def _vehicle_arg(vehicle: str | Path | None) -> str | None:
    """A vehicle name as it is, a vehicle file made absolute (the processes' folder is not
    the test's)."""
    if vehicle is None:
        return None
    return str(Path(vehicle).resolve()) if Path(vehicle).is_file() else str(vehicle)


class HauvSitl:
    """One SITL vehicle in `folder` (logs and state). speedup 0: as fast as lockstep allows;
    params / world: overrides of the declared parameters (autopilot) and of the world (both
    processes); mission: a file uploaded once the vehicle is up; vehicle: a shipped vehicle's
    name or a vehicle file (the default: naviator), for both processes."""

    def __init__(self, folder: Path, speedup: float = 0.0, seed: int = 0,
                 params: dict[str, float] | None = None, world: dict[str, float] | None = None,
                 mission: str | Path | None = None, vehicle: str | Path | None = None) -> None:
        folder.mkdir(parents=True, exist_ok=True)
        self.folder = folder
        self.mission = mission
        files = {}
        for name, values in (("params", params), ("world", world)):
            if values:
                files[name] = folder / f"{name}.yaml"
                files[name].write_text(yaml.safe_dump(dict(values)))
        self._client = Vehicle(f"udpin:{HOST}:0", timeout_s=10.0)
        self._client.sim_time = True
        gcs_port = self._client.conn.port.getsockname()[1]
        self.sitl = Sitl(Options(folder, "sitl", speedup=speedup, seed=seed,
                                 outs=[f"udp:{HOST}:{gcs_port}"],
                                 state_dir=str(folder / "state"),
                                 params=str(files["params"]) if "params" in files else None,
                                 world=str(files["world"]) if "world" in files else None,
                                 vehicle=_vehicle_arg(vehicle),
                                 sim_port=free_udp_port(), default_outs=False))
        self.vehicle = SitlVehicle(self._client, self.check)
        self._stop = threading.Event()
        self._tlog: threading.Thread | None = None

    @property
    def logs(self) -> Logs:
        s = self.sitl
        return Logs(s.tlog, s.truth, s.ap_log, s.sim_log)

    def start(self) -> HauvSitl:
        try:
            self.sitl.start()
        except LaunchError as exc:
            raise SitlError(str(exc)) from None
        self._tlog = threading.Thread(target=self._record, name="hauv-sitl tlog", daemon=True)
        self._tlog.start()
        v = self._client
        try:
            v.wait(lambda: "HEARTBEAT" in v.last and "LOCAL_POSITION_NED" in v.last,
                   "the vehicle's telemetry", timeout_s=BOOT_TIMEOUT_S)
            act.wait_armable(v, BOOT_TIMEOUT_S)
        except GcsError as exc:
            self.check()
            raise SitlError(str(exc)) from None
        if self.mission is not None:
            self.vehicle.upload(self.mission)
        return self

    def _record(self) -> None:
        while not self._stop.is_set():
            rec = self.sitl.recorder
            if rec is None:
                return
            rec.poll(0.1)

    def check(self) -> None:
        """SitlError if a process has died, with its last log line."""
        try:
            self.sitl.check()
        except LaunchError as exc:
            raise SitlError(str(exc)) from None

    def truth(self) -> Truth:
        """The sim's latest ground truth (its truth log's last row)."""
        row = None
        if self.sitl.truth.exists():
            row = last_row(self.sitl.truth)
        if row is None:
            self.check()
            raise SitlError(f"no ground truth yet in {self.sitl.truth}")
        n = rotor_count(row)
        return Truth(row["t_s"], row["n_m"], row["e_m"], row["up_m"], row["roll_deg"],
                     row["pitch_deg"], row["yaw_deg"],
                     tuple(row[rotor_column(WET, i)] >= WET_FRACTION for i in range(n)),
                     tuple(row[rotor_column(OMEGA, i)] for i in range(n)))

    def report(self) -> str:
        """The log paths and the last lines of both processes' logs (for a failed test)."""
        lg = self.logs
        return (f"tlog:  {lg.tlog}\ntruth: {lg.truth}\nautopilot log: {lg.autopilot}\n"
                f"sim log: {lg.sim}\n--- last lines of {lg.autopilot.name} ---\n"
                f"{tail(lg.autopilot)}\n--- last lines of {lg.sim.name} ---\n{tail(lg.sim)}")

    def close(self) -> None:
        """End both processes (by PID) and close the tlog and the client."""
        self._stop.set()
        if self._tlog is not None:
            self._tlog.join(timeout=5.0)
        self.sitl.stop()
        self._client.close()

    def __enter__(self) -> HauvSitl:
        try:
            return self.start()
        except BaseException:
            self.close()
            raise

    def __exit__(self, *_: object) -> None:
        self.close()
