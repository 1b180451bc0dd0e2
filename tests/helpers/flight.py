"""A lockstep SITL flight in process: the simulator core, the autopilot tick and its GCS link,
stepped together on the sim clock (the GCS link's wall clock is the sim clock too, as if run
at real time). What the link sends is kept, parsed, so a test reads the STATUSTEXTs,
HEARTBEATs and SYS_STATUS a ground station would get; requests go in as MAVLink bytes."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, TickOutput, load_values
from autopilot.messages import EscTelemetry, GpsFix, ImuFrame
from sim.model import load_config
from sim.simulator import Simulator

GCS_ADDR = ("127.0.0.1", 9)


def frame(sim: Simulator, ap: Autopilot) -> TickOutput:
    """One lockstep frame: the sim's output for this frame (GPS when due, ESC telemetry at its
    rate, the sensor frame) to the autopilot, its commands back to the sim for one step. A sim
    at time 0 first takes one step with the motors stopped, as hauv-sim does."""
    if sim.frame == 0:
        sim.step([0.0] * len(sim.model.rotors), False)
    o = sim.output
    fix = o.gps
    if fix is not None:
        ap.gps(GpsFix(o.time_s, fix.fix_type >= 3, tuple(c / 100 for c in fix.vel_ned_cm_s),
                      fix.lat_e7 * 1e-7, fix.lon_e7 * 1e-7))
    esc = o.esc
    if esc is not None:
        ap.esc(EscTelemetry(o.time_s, esc.omega_rad_s, esc.current_a, esc.bus_voltage_v,
                            esc.bus_current_a))
    imu = o.imu
    out = ap.tick(ImuFrame(o.time_s, imu.accel_frd_m_s2, imu.gyro_frd_rad_s,
                           imu.mag_frd_gauss, imu.abs_pressure_hpa))
    sim.step(out.commands, out.armed)
    return out


class SimTruth:
    """The simulator's truth, for the checks (the autopilot flies on its estimate)."""

    sim: Simulator

    @property
    def height(self) -> float:
        return -self.sim.body.state[2]

    @property
    def pos(self) -> tuple[float, float]:
        return self.sim.body.state[0], self.sim.body.state[1]


class Flight(SimTruth):
    def __init__(self, params: dict | None = None, sim: dict | None = None,
                 seed: int = 3) -> None:
        self.ap = Autopilot(load_values(params))
        self.sim = Simulator(load_config(overrides=sim), seed=seed)
        self.link = GcsLink(self.ap, [])
        for name, value in (params or {}).items():
            if name in self.link.table.decls:
                assert self.link.table.set(name, value)[0], name
        self.link.clock = lambda: self.sim.time_s
        self.sent: list = []
        self.link._send = lambda msg, to=None: self.sent.append(msg)
        self.g = mav.MAVLink(None, 255, 190)
        self.gcs_heartbeat = False  # send a GCS HEARTBEAT every second of sim time
        self._next_hb = 0.0
        self.last_hb_s: float | None = None

    @property
    def c(self):
        return self.ap.commander

    @property
    def t(self) -> float:
        return self.sim.time_s

    def send(self, msg) -> None:
        """A message from the ground station, as bytes through the link's handler."""
        self.link.handle(msg.pack(self.g), GCS_ADDR)

    def param(self, name: str, value: float) -> None:
        self.send(self.g.param_set_encode(1, 1, name.encode(), value,
                                          mav.MAV_PARAM_TYPE_REAL32))
        assert self.ap.v[name] == value, name

    def step(self) -> None:
        sim = self.sim
        out = frame(sim, self.ap)
        if self.gcs_heartbeat and sim.time_s >= self._next_hb:
            self._next_hb = sim.time_s + 1.0
            self.last_hb_s = sim.time_s
            self.send(self.g.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                              0, 0, 0))
        self.link.after_tick(out)
        self.link.wall(sim.time_s)

    def run(self, seconds: float, until=None) -> bool:
        """Fly for up to `seconds` of sim time; True as soon as until() holds."""
        end = self.t + seconds
        while self.t < end:
            self.step()
            if until is not None and until():
                return True
        return until is None

    def boot(self) -> None:
        """Until the pre-arm checks pass (bounded)."""
        assert self.run(30.0, lambda: self.ap.state is not None
                        and not self.c.prearm_failures()), self.c.prearm_failures()

    def takeoff(self, height_m: float = 1.5) -> None:
        self.boot()
        st = self.ap.state
        assert self.c.arm(st).ok
        assert self.c.takeoff(height_m, st).ok
        assert self.run(20.0, lambda: abs(self.height - height_m) < 0.1)

    def goto(self, n: float, e: float, h: float, within_s: float = 60.0) -> None:
        assert self.c.goto(n, e, h, self.ap.state).ok
        assert self.run(within_s, lambda: abs(self.height - h) < 0.15
                        and math.hypot(self.pos[0] - n, self.pos[1] - e) < 1.0)

    # what the ground station got
    def of(self, kind: str) -> list:
        return [m for m in self.sent if m.get_type() == kind]

    def texts(self) -> list[tuple[int, str]]:
        """(severity, text), a chunked text joined (chunks share an id)."""
        out: list[tuple[int, str]] = []
        open_id = 0
        for m in self.of("STATUSTEXT"):
            if m.id and m.id == open_id and m.chunk_seq > 0:
                out[-1] = (m.severity, out[-1][1] + m.text)
            else:
                out.append((m.severity, m.text))
            open_id = m.id
        return out

    def said(self, part: str) -> tuple[int, str]:
        hits = [(s, t) for s, t in self.texts() if part in t]
        assert hits, f"no STATUSTEXT with {part!r}: {self.texts()[-8:]}"
        return hits[0]

    def system_status(self) -> int:
        return self.of("HEARTBEAT")[-1].system_status

    def healthy(self, bit: int) -> bool:
        """The bit in a SYS_STATUS asked for now (REQUEST_MESSAGE, as a GCS would)."""
        self.send(self.g.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                             mav.MAVLINK_MSG_ID_SYS_STATUS, 0, 0, 0, 0, 0, 0))
        return bool(self.of("SYS_STATUS")[-1].onboard_control_sensors_health & bit)


def run(sim: Simulator, ap: Autopilot, seconds: float, each=None) -> TickOutput | None:
    """Fly `seconds` of 400 Hz frames in process; each(out) after every tick; the last output."""
    out = None
    for _ in range(round(seconds * 400)):
        out = frame(sim, ap)
        if each:
            each(out)
    return out
