"""One seeded campaign run in one process: the simulator, the HIL codec, the autopilot with its
sim and ground-station links, and a scripted ground station, stepped together in lockstep on
the sim clock, every message as real MAVLink bytes through the links' handlers (the
two-process SITL's code, with stand-in transports instead of sockets).

A run is a pure function of its RunSpec: the campaign seed and run index seed the run's own
generator, which draws the sensor-noise seed, the moment the mission is started and each
varied parameter. The ground station's actions (the mission upload, MISSION_START, its 1 Hz
heartbeat) are scheduled in sim time, and the GCS link's clock is the sim clock. The figures
come from the simulated truth (sitl.sweep.truthtrack); the autopilot flies on its sensors.
"""

from __future__ import annotations

import math
import tempfile
import time
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sitl.sweep.draws import FLIGHT, shape
from sitl.sweep.groundstation import RunError
from sitl.sweep.truthtrack import Figures, TruthTrack

START_WINDOW_S = (2.0, 6.0)  # MISSION_START is first sent at a sim time drawn uniformly here
UPLOAD_AT_S = 0.5  # the upload, once the link has said its first heartbeat
START_RETRY_S = 0.5  # a refused MISSION_START (still booting) is sent again this often ...
START_GIVE_UP_S = 20.0  # ... for this long
RESENDS = 8  # a frame the autopilot does not answer is sent again this often, then the run fails
SIM_ADDR = ("127.0.0.1", 4560)  # the addresses the links see (no socket is opened)
GCS_ADDR = ("127.0.0.1", 14550)
FILES = ("vehicle", "world", "autopilot")  # params/: the first two are the sim's
Watch = Callable[[Any, bool], None]  # (sim.simulator.Simulator after a frame, armed)
Until = Callable[[TruthTrack], bool]  # the run's figures so far: end the run here?
UNTIL_REASON = "ended where asked"


@dataclass(frozen=True)
class Vary:
    """A declared parameter drawn uniformly in [lo, hi] per run (a whole number for an int
    one); `file` is its params/ file: vehicle or world change the sim, autopilot the
    autopilot; or a draw of where the mission is flown (file "flight", sitl.sweep.draws)."""

    name: str
    lo: float
    hi: float
    file: str
    is_int: bool = False


@dataclass(frozen=True)
class RunSpec:
    """Everything a run depends on. mission_text: the mission file's content (any format the
    project reads, told by content), so a worker on another machine needs no file; vehicle:
    what both the sim and the autopilot are built from (vehicles.load: a shipped vehicle by
    name, or a vehicle file by its absolute path, which a worker elsewhere must have there)."""

    mission_text: str
    mission_name: str
    campaign_seed: int
    run: int
    vary: tuple[Vary, ...] = ()
    sim_limit_s: float = 300.0
    vehicle: str | None = None  # a shipped name or a file's absolute path; None: the default


@dataclass(frozen=True)
class Draw:
    """What a run's generator drew: the sim's noise seed, the sim time of the first
    MISSION_START (s) and each varied value, in the campaign's order."""

    seed: int
    start_s: float
    values: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class RunRow:
    """One run's outcome: a row of runs.csv. The figures are None when the run had none (no
    dive, say). wall_s is the only field that depends on the machine."""

    run: int
    seed: int
    completed: bool
    reason: str
    figures: Figures
    sim_s: float
    wall_s: float
    values: tuple[tuple[str, float], ...]


def draw(spec: RunSpec) -> Draw:
    """The run's draws. Each varied name has a generator of its own (seeded by the campaign
    seed, the run and the name), so adding a --vary changes no other draw of a run."""
    rng = np.random.default_rng([spec.campaign_seed, spec.run])
    seed = int(rng.integers(0, 2 ** 31 - 1))
    start_s = float(rng.uniform(*START_WINDOW_S))
    values = []
    for v in spec.vary:
        g = np.random.default_rng([spec.campaign_seed, spec.run, zlib.crc32(v.name.encode())])
        x = float(g.integers(int(v.lo), int(v.hi) + 1)) if v.is_int else float(
            g.uniform(v.lo, v.hi))
        values.append((v.name, x))
    return Draw(seed, start_s, tuple(values))


class Sink:
    """A transport that keeps what is sent to it, for the other side to read."""

    def __init__(self) -> None:
        self.inbox: list[bytes] = []

    def sendto(self, data: bytes, _addr: object) -> int:
        self.inbox.append(data)
        return len(data)

    def take(self) -> list[bytes]:
        out, self.inbox = self.inbox, []
        return out

    def close(self) -> None:
        pass


def mission_items(text: str, name: str, site):
    """The items of a mission file's text, read as hauv-sitl reads the file."""
    from hauv import missionfile as mf
    with tempfile.TemporaryDirectory(prefix="hauv-sweep-") as d:
        path = Path(d) / Path(name).name
        path.write_text(text)
        return mf.read_items(path, site)


def fly(spec: RunSpec, watch: Watch | None = None, until: Until | None = None) -> RunRow:
    """Fly one run to the landing, a failure or the sim-time limit; never raises for the
    flight's sake (a failure is the row's reason). watch(sim, armed) after every frame (a
    truth log); until(track) after every frame: once true the run ends there, not completed,
    its reason UNTIL_REASON (a test that needs only part of a flight)."""
    t0 = time.perf_counter()
    d = draw(spec)
    track = TruthTrack()
    sim_s = 0.0
    completed, reason = False, ""
    try:
        completed, reason, sim_s = _fly(spec, d, track, watch, until)
    except RunError as exc:
        reason, sim_s = str(exc), track.t_s
    except Exception as exc:  # noqa: BLE001 - a run that raises is a failed row
        import traceback
        where = traceback.extract_tb(exc.__traceback__)[-1]
        reason = (f"raised {type(exc).__name__}: {exc} (at {Path(where.filename).name}:"
                  f"{where.lineno}, t={track.t_s:.2f} s)")
        sim_s = track.t_s
    return RunRow(spec.run, d.seed, completed, reason, track.figures(), sim_s,
                  time.perf_counter() - t0, d.values)


def build(spec: RunSpec, d: Draw):
    """The run's simulator and autopilot, both of spec.vehicle, and its flight draws: a varied
    vehicle or world value changes only the simulated one (the autopilot keeps the vehicle
    file's model, as a real vehicle's would), an autopilot value the autopilot."""
    import vehicles
    from autopilot import paramtable
    from autopilot.loop import Autopilot
    from sim.model import load_config
    from sim.simulator import Simulator

    files = {v.name: v.file for v in spec.vary}
    sim_over = {n: x for n, x in d.values if files[n] in FILES[:2]}
    ap_over = {n: x for n, x in d.values if files[n] == FILES[2]}
    flight = {n: x for n, x in d.values if files[n] == FLIGHT}
    # as hauv-sitl starts hauv-sim: 400 Hz, one physics step a frame, no truth on the link
    sim = Simulator(load_config(vehicle_file=spec.vehicle, overrides=sim_over), seed=d.seed,
                    truth_rate_hz=0.0, yaw_rad=math.radians(flight.get("start_yaw_deg", 0.0)))
    ap = Autopilot(paramtable.load(ap_over, vehicle=vehicles.load(spec.vehicle)))
    return sim, ap, flight


def _fly(spec: RunSpec, d: Draw, track: TruthTrack, watch: Watch | None,
         until: Until | None = None) -> tuple[bool, str, float]:
    from autopilot.link.gcs_link import GcsLink
    from autopilot.link.sim_link import SimLink
    from sim.hil import HilCodec
    from sitl.sweep.groundstation import GroundStation

    sim, ap, flight = build(spec, d)
    codec = HilCodec()
    sim_sink, gcs_sink = Sink(), Sink()
    sim_link = SimLink(ap, sock=sim_sink)
    link = GcsLink(ap, [GCS_ADDR], sock=gcs_sink)
    link.clock = lambda: sim.time_s  # the GCS failsafe's clock: sim time
    sim_link.after_tick.append(link.after_tick)
    gcs = GroundStation(link, gcs_sink, lambda: sim.time_s, GCS_ADDR)
    script = Script(gcs, spec, d.start_s, flight)
    controls: tuple[float, ...] = (0.0,) * len(sim.model.rotors)
    armed = False
    fix_s: float | None = None  # the last GPS fix taken before this frame's tick
    sim.step(controls, False)  # as hauv-sim: the first frame after one stopped step
    limit = spec.sim_limit_s
    while True:
        frame = codec.frame(sim.output)
        usec = sim.time_usec
        for _ in range(RESENDS):
            sim_link.handle(frame, SIM_ADDR)
            got = [r for data in sim_sink.take() for r in codec.decode(data)
                   if r.time_usec in (usec, 0)]
            if got:
                controls, armed = got[-1].controls, got[-1].armed
                break
        else:
            raise RunError(f"the autopilot stopped answering at t={sim.time_s:.2f} s")
        sim.step(controls, armed)
        track.step(sim)
        if ap.state is not None:
            track.estimate(sim, ap.state.pos_ne_m, fix_s, *aiding(ap))
        fix_s = ap.hor_est.last_fix_s  # a fix in this frame came after its tick: the next's
        out = ap.last_output
        if out is not None and out.armed:
            track.held(sim, ap.wet, out.cut_scale)
        if watch is not None:
            watch(sim, armed)
        link.wall(sim.time_s)
        done = script.step(sim.time_s)
        if done is not None:
            return done[0], done[1], sim.time_s
        if until is not None and until(track):
            return False, UNTIL_REASON, sim.time_s
        if sim.time_s >= limit:
            return (False, f"sim-time limit {limit:g} s reached: {gcs.where()}; truth: "
                    f"{track.story()}", sim.time_s)


def aiding(ap) -> tuple[bool, bool]:
    """Whether an external velocity aid and an external position aid are in use by the
    autopilot's estimate now (its last tick): one of that kind was fused within the time the
    estimator keeps a source in use without a new one (autopilot.estimation.extnav: DROP_AGES
    times the kind's age limit, EV_MAX_AGE_S or EV_POS_MAX_AGE_S)."""
    from autopilot.estimation.extnav import DROP_AGES, POSITION, VELOCITY
    ext, now = ap.extnav, ap.last_time_s
    if now is None:
        return False, False
    vel, pos = ext.last_vel_s, ext.last_pos_s
    return (vel is not None and now - vel <= DROP_AGES * ext.age_s(VELOCITY),
            pos is not None and now - pos <= DROP_AGES * ext.age_s(POSITION))


class Script:
    """The ground station's part, on the sim clock: upload once the vehicle is heard, start
    the mission at the drawn moment (again every START_RETRY_S while refused), then wait for
    the disarm and ask whether the mission completed; a failsafe that takes the armed vehicle
    out of AUTO ends the run there, failed, with its text (as hauv-sitl --auto ends)."""

    def __init__(self, gcs, spec: RunSpec, start_s: float,
                 flight: dict[str, float] | None = None) -> None:
        """flight: the run's draws of where the mission is flown (sitl.sweep.draws)."""
        self.gcs, self.spec, self.flight = gcs, spec, flight or {}
        self.first_start_s = self.start_s = start_s  # the drawn moment; the next try
        self.uploaded = False
        self.started_at: float | None = None
        self.was_armed = False

    def step(self, t_s: float) -> tuple[bool, str] | None:
        """Once a frame; (completed, reason) once the run is over, else None."""
        g = self.gcs
        g.tick()
        if not self.uploaded:
            if t_s >= UPLOAD_AT_S and g.heard:
                self.upload()
                self.uploaded = True
            return None
        if self.started_at is None:
            if t_s < self.start_s:
                return None
            ok, why = g.start_mission()
            if ok:
                self.started_at = t_s
            elif t_s - self.first_start_s > START_GIVE_UP_S:
                raise RunError(f"MISSION_START refused for {START_GIVE_UP_S:g} s: {why}")
            else:
                self.start_s = t_s + START_RETRY_S
            return None
        if g.armed:
            self.was_armed = True
            if g.mode() != "AUTO":  # a failsafe took over: the mission will not go on
                return False, f"the vehicle left AUTO in flight: {g.where()}"
            return None
        if not self.was_armed:
            if t_s - self.started_at > START_GIVE_UP_S:
                raise RunError("the mission started but the vehicle never armed")
            return None
        complete, where = g.mission_state()
        if complete:
            return True, ""
        return False, f"disarmed before the mission completed: {where}"

    def upload(self) -> None:
        """Read the mission against the origin the vehicle reports, check it as hauv-sitl does,
        and upload it; RunError if the file or the vehicle refuses it."""
        from hauv import mission as msn
        from hauv import missionfile as mf
        site = self.gcs.origin()
        try:
            items = shape(mission_items(self.spec.mission_text, self.spec.mission_name,
                                        site), site, self.flight)
            msn.validate(items, site)
        except (mf.MissionFileError, msn.MissionError) as exc:
            raise RunError(f"{self.spec.mission_name}: {exc}") from None
        self.gcs.upload(items)
