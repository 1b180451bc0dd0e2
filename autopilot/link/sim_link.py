"""The simulator link (PX4's HIL messages over UDP): one HIL_SENSOR frame, one tick, one reply.

Listens where the sim sends (`udpin:HOST:PORT`), turns HIL_SENSOR into an ImuFrame and
HIL_GPS into a GpsFix, runs the tick on the frame's time_usec and answers the sender with
HIL_ACTUATOR_CONTROLS stamped with that time. In lockstep the sim waits for the answer, so the
autopilot's clock is the sim's. Garbage is counted and dropped, never fatal.

One simulator at a time: once frames come from an address, another sender is heard only
after that one has been silent FS_SIM_TIMEOUT_S (a restarted sim on a new port). A frame with
a value beyond any sensor's full scale (PLAUSIBLE), or not finite, is not a reading: dropped.
While armed and the link is alive the clock cannot leap: a frame off it is dropped, however
many follow; after a loss, or disarmed, frames going on from one off the clock start a new one.

For a benchmark: `sock` takes any Transport in place of the UDP socket (handle() is then fed
the datagrams), and `stage_timer` is told the wall seconds of each frame's decoding and of
its reply's encoding.
"""

from __future__ import annotations

import contextlib
import errno
import math
import selectors
import socket
import time
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Protocol

from pymavlink.dialects.v20 import common as mavlink

from autopilot import failsafe as fs
from autopilot.link import extnav
from autopilot.loop import Autopilot, TickOutput
from autopilot.messages import EscTelemetry, GpsFix, ImuFrame, TruthState
from hauv.datagram import DatagramParser
from hauv.frames import EARTH_RADIUS_M
from hauv.hil import ESC_ARRAY_ID, esc_layout

ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
# beyond any IMU's full scale (200 g, 100 rad/s, 100 gauss), each axis: not a reading. The
# sim's IMU does not saturate; a rigid touchdown peaks near 60 g.
ACCEL_MAX, GYRO_MAX, MAG_MAX = 2000.0, 100.0, 100.0  # m/s^2, rad/s, gauss
PLAUSIBLE = (ACCEL_MAX,) * 3 + (GYRO_MAX,) * 3 + (MAG_MAX,) * 3
BATCH = 64  # datagrams read from one socket before the others get a turn ...
ROUND_S = 0.005  # ... or this much of its handlers' time (s), whichever comes first
IDLE_S = 0.02  # serve() calls idle() this often (wall s): the failsafe watch, the heartbeat
CONTROLS_LEN = 16  # HIL_ACTUATOR_CONTROLS' controls field
ZEROS = (0.0,) * CONTROLS_LEN  # its controls past the vehicle's rotors
TRUTH_ID = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION


class Transport(Protocol):
    """Where a link's datagrams go: a UDP socket, or a stand-in (a benchmark's sink)."""

    def sendto(self, data: bytes, address: tuple[str, int], /) -> int: ...

    def close(self) -> None: ...


def serve(socks: list[tuple[socket.socket, Callable[[bytes, tuple], None]]],
          should_stop: Callable[[], bool], idle: Callable[[], None] | None = None,
          one_each: Collection[socket.socket] = ()) -> None:
    """Read datagrams from every socket as they come and hand each to its handler, and call
    idle() every IDLE_S of wall time (first at the start); a socket error other than a refused
    port (ICMP) ends the loop. A socket in one_each gives one datagram per select (the sim's:
    lockstep keeps one frame in flight, so a second read would only find none; a backlog is
    still read, one per round); the others at most BATCH datagrams, or ROUND_S of their
    handling, per round: a flood on one (the GCS port) cannot starve another (the sim's
    frames) or the heartbeat."""
    sel = selectors.DefaultSelector()
    for sock, handler in socks:
        sock.setblocking(False)
        sel.register(sock, selectors.EVENT_READ, (handler, sock in one_each))
    clock = time.perf_counter
    next_idle = clock()
    try:
        while not should_stop():
            now = clock()
            if now >= next_idle:
                next_idle = now + IDLE_S
                if idle is not None:
                    try:
                        idle()
                    except Exception as exc:  # noqa: BLE001 - as for a datagram's handler
                        _report(exc)
            for key, _ in sel.select(max(0.0, next_idle - now)):
                sock = key.fileobj
                handler, single = key.data
                if single:
                    _read(sock, handler)  # type: ignore[arg-type]
                    continue
                until = clock() + ROUND_S
                for _ in range(BATCH):  # a GCS may burst
                    if not _read(sock, handler) or clock() >= until:  # type: ignore[arg-type]
                        break
    finally:
        sel.close()


def _read(sock: socket.socket, handler: Callable[[bytes, tuple], None]) -> bool:
    """One datagram from sock to its handler; False if there was none."""
    try:
        data, addr = sock.recvfrom(65535)
    except (BlockingIOError, InterruptedError):
        return False
    except OSError as exc:
        if exc.errno == errno.ECONNREFUSED:
            return False
        raise
    try:
        handler(data, addr)
    except Exception as exc:  # noqa: BLE001 - one bad datagram never ends it
        _report(exc)
    return True


_reported: set[str] = set()


def _report(exc: Exception) -> None:
    """Say once per kind of failure what a datagram's handler raised."""
    import sys
    import traceback
    where = traceback.extract_tb(exc.__traceback__)[-1]
    key = f"{type(exc).__name__} at {where.filename}:{where.lineno}"
    if key not in _reported:
        _reported.add(key)
        print(f"hauv-autopilot: a datagram's handler failed ({key}: {exc}); dropped, "
              "going on", file=sys.stderr, flush=True)


def _reading(m) -> bool:
    """A HIL_SENSOR whose IMU axes are within PLAUSIBLE and whose pressure is finite (a NaN
    is within no bound)."""
    a, g, b = ACCEL_MAX, GYRO_MAX, MAG_MAX
    return (-a <= m.xacc <= a and -a <= m.yacc <= a and -a <= m.zacc <= a
            and -g <= m.xgyro <= g and -g <= m.ygyro <= g and -g <= m.zgyro <= g
            and -b <= m.xmag <= b and -b <= m.ymag <= b and -b <= m.zmag <= b
            and math.isfinite(m.abs_pressure))


def parse_udpin(url: str, any_port: bool = False) -> tuple[str, int]:
    """'udpin:HOST:PORT' -> (HOST, PORT); ValueError otherwise. any_port: 0 (a free one) too."""
    scheme, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme != "udpin" or not port.isdigit() or not (0 if any_port else 1) <= int(port) < 65536:
        raise ValueError(f"expected udpin:HOST:PORT, got {url!r}")
    return host or "127.0.0.1", int(port)


@dataclass
class SimLinkStats:
    frames: int = 0
    gps: int = 0
    bad_datagrams: int = 0
    losses: int = 0  # times the link was lost (FS_SIM_TIMEOUT_S without a frame)
    foreign: int = 0  # messages from a second sender while the first is alive
    extnav: int = 0  # external navigation messages (the sim's DVL, acoustic fix)


class SimLink:
    """Serves one Autopilot to one simulator over UDP."""

    def __init__(self, autopilot: Autopilot, listen: tuple[str, int] = ("127.0.0.1", 0),
                 sock: Transport | None = None) -> None:
        """sock: where replies go instead of a UDP socket bound to listen (not opened then)."""
        self.ap = autopilot
        if sock is None:
            sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            sock.bind(listen)
        self.sock = sock
        # told (stage, wall s) of "autopilot decode" and "autopilot encode" when set
        self.stage_timer: Callable[[str, float], None] | None = None
        self.mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
        self.mav.robust_parsing = True
        self._parser = DatagramParser(self.mav)
        self._reply = mavlink.MAVLink_hil_actuator_controls_message(0, [0.0] * CONTROLS_LEN, 0, 0)
        self.stats = SimLinkStats()
        self.last_height_m = float("nan")
        self._stop = False
        self.after_tick: list[Callable[[TickOutput], None]] = []  # start-up script, GCS streams
        self.last_frame_wall: float | None = None  # monotonic s of the last frame flown on
        self._sim_addr: tuple[str, int] | None = None
        self._off_s: float | None = None  # a frame off the clock: a new clock if more follow
        self._prev_usec = 0  # the frame before the last one flown on
        self._last_usec = 0
        self._stop_due = 0.0  # while the link is lost, the stop command is sent again then
        v = autopilot.v  # the site, to turn ground-truth lat/lon/alt into NED (debugging only)
        self._site = (v["home_lat_deg"], v["home_lon_deg"], v["surface_alt_amsl_m"])

    def stop(self) -> None:
        self._stop = True

    def close(self) -> None:
        self.sock.close()

    def _parsed(self, data: bytes) -> list:
        """The messages of a datagram (garbage counted, never raised)."""
        msgs = self._parser.messages(data)
        if msgs is None:
            self.stats.bad_datagrams += 1
            return []
        return msgs

    def run(self, others: list[tuple[socket.socket, Callable[[bytes, tuple], None]]] = (),
            idle: Callable[[], None] | None = None) -> SimLinkStats:
        """Serve until stop(): this link's socket (a UDP one, not a transport) and any others
        (socket, handler), one datagram at a time as they come; idle() every IDLE_S."""
        def _idle() -> None:
            self.watch()
            if idle is not None:
                idle()
        serve([(self.sock, self.handle), *others],  # type: ignore[list-item]
              lambda: self._stop, _idle, one_each=(self.sock,))  # type: ignore[arg-type]
        return self.stats

    def watch(self, now: float | None = None) -> None:
        """The simulator link failsafe, on the wall clock (now: monotonic s): once no frame
        has come for FS_SIM_TIMEOUT_S, the rotors are told to stop and it is reported."""
        if self.last_frame_wall is None:
            return
        now = time.monotonic() if now is None else now
        ap = self.ap
        trip = ap.failsafes.sim_link(now - self.last_frame_wall, ap.last_time_s or 0.0)
        if trip is None:
            if fs.SIM in ap.failsafes.active and now >= self._stop_due:
                self._send_stop(now)  # again, in case the first was lost
            return
        c = ap.commander
        if not trip.cleared:
            self.stats.losses += 1
            if ap.v["FS_SIM_ACTION"] == 1 and ap.state is not None:
                c.disarm(ap.state, force=True)
            self._send_stop(now)
        if ap.state is not None:
            c.failsafe(trip, ap.state)
        else:
            c.say(trip.text, trip.severity)

    def _send_stop(self, now: float) -> None:
        """Rotors stopped and the armed flag clear, to wherever the frames came from (a
        free-running sim flies the latest commands; a lockstep one, whose physics waits for
        the autopilot, drops it as stale: it carries the time of the frame before the last,
        so it is never taken as the answer to a frame whose answer was lost)."""
        self._stop_due = now + 0.5
        if self._sim_addr is None or not self._prev_usec:
            return
        r = mavlink.MAVLink_hil_actuator_controls_message(self._prev_usec,
                                                          [0.0] * CONTROLS_LEN, 0, 0)
        with contextlib.suppress(OSError):
            self.sock.sendto(r.pack(self.mav), self._sim_addr)

    def handle(self, data: bytes, addr: tuple) -> None:
        """One datagram from the simulator (or anyone: garbage is counted and dropped)."""
        timer = self.stage_timer
        self._handle_parsed(data, addr, 0.0 if timer is None else time.perf_counter())

    def _handle_parsed(self, data: bytes, addr: tuple, t0: float) -> None:
        timer = self.stage_timer
        msgs = self._parsed(data)
        if timer is not None:
            timer("autopilot decode", time.perf_counter() - t0)
        if msgs and not self._from_sim(addr):
            self.stats.foreign += 1
            return
        for m in msgs:
            self._dispatch(m, addr)

    def _dispatch(self, m, addr: tuple) -> None:
        mid = m.get_msgId()
        if mid == mavlink.MAVLINK_MSG_ID_HIL_SENSOR:
            self._frame(m, addr)
        elif mid == mavlink.MAVLINK_MSG_ID_HIL_GPS:
            self.stats.gps += 1
            self.ap.gps(GpsFix(m.time_usec * 1e-6, m.fix_type >= 3,
                               (m.vn / 100.0, m.ve / 100.0, m.vd / 100.0),
                               m.lat * 1e-7, m.lon * 1e-7, m.alt / 1000.0,
                               m.satellites_visible))
        elif mid == mavlink.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY and m.array_id == ESC_ARRAY_ID:
            speed, current, bus_v, bus_a = esc_layout(len(self.ap.geom))
            d = m.data
            self.ap.esc(EscTelemetry(m.time_usec * 1e-6, tuple(d[speed]), tuple(d[current]),
                                     d[bus_v], d[bus_a]))
        elif mid == TRUTH_ID and self.ap.ground_truth:
            self.ap.truth(self._truth(m))
        elif mid in extnav.MESSAGE_IDS:  # the sim's DVL, its acoustic fix
            self.stats.extnav += 1
            extnav.on_message(self.ap, m)

    def _from_sim(self, addr: tuple) -> bool:
        """The simulator's address, or any once it has been silent FS_SIM_TIMEOUT_S."""
        if self._sim_addr is None or addr == self._sim_addr or self.last_frame_wall is None:
            return True
        return time.monotonic() - self.last_frame_wall >= self.ap.v["FS_SIM_TIMEOUT_S"]

    def _truth(self, m) -> TruthState:
        lat0, lon0, alt0 = self._site
        n = math.radians(m.lat * 1e-7 - lat0) * EARTH_RADIUS_M
        e = math.radians(m.lon * 1e-7 - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
        return TruthState(m.time_usec * 1e-6, tuple(m.attitude_quaternion),
                          (m.rollspeed, m.pitchspeed, m.yawspeed),
                          (n, e, alt0 - m.alt / 1000.0), (m.vx / 100.0, m.vy / 100.0, m.vz / 100.0))

    def _frame(self, m, addr: tuple[str, int]) -> None:
        if not _reading(m):
            self.stats.bad_datagrams += 1  # not a sensor frame to fly on
            return
        last = self.ap.last_time_s
        t = m.time_usec * 1e-6
        if last is not None and not last - 0.5 <= t <= last + 1.0:
            # off this clock: one such frame is garbage (or spoofed), but frames going on
            # from it (a resend included) are a new clock: a restarted sim, or a leap
            prev, self._off_s = self._off_s, t
            c, f = self.ap.commander, self.ap.failsafes
            if (prev is None or not 0.0 <= t - prev < 0.1
                    or c.armed and fs.SIM not in f.active):  # a real one leaves a gap first
                self.stats.bad_datagrams += 1
                return
            if t < last:
                self.ap.restart()  # a new simulation: booting again, disarmed
        self._off_s = None
        self.last_frame_wall = time.monotonic()
        self._sim_addr = addr
        if fs.SIM in self.ap.failsafes.active:
            self.watch(self.last_frame_wall)  # back: say so before flying on
        imu = ImuFrame(t, (m.xacc, m.yacc, m.zacc), (m.xgyro, m.ygyro, m.zgyro),
                       (m.xmag, m.ymag, m.zmag), m.abs_pressure)
        out = self.ap.tick(imu)
        if m.time_usec != self._last_usec:
            self._prev_usec, self._last_usec = self._last_usec, m.time_usec
        self.stats.frames += 1
        self.last_height_m = out.height_m
        timer = self.stage_timer
        t0 = 0.0 if timer is None else time.perf_counter()
        r = self._reply
        r.time_usec = m.time_usec
        cmds = out.commands
        r.controls = tuple(cmds) + ZEROS[len(cmds):]
        r.mode = ARMED if out.armed else 0
        data = r.pack(self.mav)
        if timer is not None:
            timer("autopilot encode", time.perf_counter() - t0)
        try:  # noqa: SIM105 - every frame: suppress() costs half a microsecond
            self.sock.sendto(data, addr)
        except OSError:  # the sim may be gone; it resends if it is not
            pass
        for fn in self.after_tick:  # the answer is out first: nothing here can hold it up
            try:
                fn(out)
            except Exception as exc:  # noqa: BLE001 - telemetry never stops the flight
                _report(exc)
