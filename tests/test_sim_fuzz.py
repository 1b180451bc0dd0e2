"""A bounded, seeded fuzz of the sim link through the real UDP sockets of both of its ends.

Autopilot side: hauv-autopilot runs as a process; this test is its simulator (valid frames from
an in-process Simulator, in lockstep) and, between valid frames, sends it thousands of hostile
datagrams: random bytes, truncated frames, frames with a flipped byte, MAVLink 1 and 2 messages
of any type with any fields, unknown message ids, HIL_SENSOR with NaN, infinite or huge fields
or odd times, absurd HIL_GPS, hostile ESC arrays, oversize datagrams, commands for the vehicle
or for other systems. After each burst a valid frame must be answered, stamped with its time,
with finite controls and disarmed; at the end the process is alive, still answers a ground
station, and neither armed nor changed mode.

Sim side: hauv-sim runs as a process in lockstep against this test as its autopilot; hostile
datagrams go to its socket between valid replies (random bytes, corrupted replies, replies with
NaN or infinite controls, +-1e9 controls or any controls on an older frame's time, other
messages, oversize). None may step the sim, and it must count each non-finite and each stale
reply; the answers themselves come with extreme controls (full thrust, +-1e9 mixes) and
sometimes odd stamps (0, max, random, ahead), which it takes. It must keep running and sending
frames, every field it sends finite.

Bursts fit a receive buffer (no datagram is dropped by the kernel) and the sim is answered
only on frames it waits on, so that each run processes the same datagrams the same way.
"""

from __future__ import annotations

import math
import random
import re
import socket
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v10 import common as mav1
from pymavlink.dialects.v20 import common as mav2

from sim.hil import HilCodec
from sim.model import load_config
from sim.simulator import Simulator
from sitl.launcher import free_udp_port
from tests.helpers.garbage import (
    F32_MAX,
    INF,
    NAN,
    Garbage,
    draw_burst,
    odd_float,
    packed,
    random_message,
)
from tests.helpers.hilpeer import Frame, HilPeer
from tests.helpers.sitlproc import end, exit_code

pytestmark = pytest.mark.sitl

ARMED = mav2.MAV_MODE_FLAG_SAFETY_ARMED
U64_MAX = 2**64 - 1
STEP_US = 2500  # one 400 Hz frame
REST = (0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.2, 0.0, 0.4)  # a level vehicle at rest: accel, gyro, mag


# ---------------------------------------------------------------- the autopilot's sim port

class Feeder:
    """A lockstep simulator on its own clock: valid datagrams (HIL_SENSOR, HIL_GPS, ESC,
    battery, truth) from an in-process Simulator standing still, disarmed."""

    def __init__(self, seed: int) -> None:
        self.sim = Simulator(load_config(), seed=seed, truth_rate_hz=50.0)
        self.off = [0.0] * len(self.sim.model.rotors)
        self.sim.step(self.off, False)  # no frame is stamped 0
        self.codec = HilCodec()

    @property
    def now_us(self) -> int:
        """The time of the next frame."""
        return self.sim.time_usec

    def frame(self) -> tuple[int, bytes]:
        """The next frame: its time and its datagram."""
        t, data = self.sim.time_usec, self.codec.frame(self.sim.output)
        self.sim.step(self.off, False)
        return t, data


class AutopilotProc:
    """hauv-autopilot on a free sim port, its GCS port read from its banner."""

    def __init__(self, tmp: Path) -> None:
        self.sim_port = free_udp_port()
        self.err_path, self.out_path = tmp / "ap.err", tmp / "ap.out"
        with open(self.err_path, "w") as err, open(self.out_path, "w") as out:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "autopilot.cli",
                 "--no-default-outs", "--sim",
                 f"udpin:127.0.0.1:{self.sim_port}", "--gcs-bind", "udpin:127.0.0.1:0"],
                stdout=out, stderr=err)
        deadline = time.monotonic() + 15
        while time.monotonic() < deadline:
            m = re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)", self.stderr())
            if m:
                self.gcs_port = int(m.group(1))
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        end(self.proc)
        raise AssertionError(f"hauv-autopilot did not start:\n{self.stderr()}")

    def stderr(self) -> str:
        return self.err_path.read_text()


class SimPort:
    """This test as the autopilot's simulator: sends datagrams to its sim port, reads and checks
    every HIL_ACTUATOR_CONTROLS answer."""

    def __init__(self, ap: AutopilotProc) -> None:
        self.ap = ap
        self.addr = ("127.0.0.1", ap.sim_port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", 0))
        self.parser = mav2.MAVLink(None, 1, 1)
        self.parser.robust_parsing = True
        self.stamps: set[int] = set()  # the time of every HIL_SENSOR sent
        self.answers = 0
        self.resends = 0
        self.stops = 0  # unasked "rotors stopped" (the link failsafe), on no frame's time

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)

    def _read(self, timeout_s: float) -> list[int]:
        """The stamps of the answers in the next datagram (none within timeout_s: [])."""
        self.sock.settimeout(timeout_s)
        try:
            data = self.sock.recv(65535)
        except TimeoutError:
            return []
        msgs = self.parser.parse_buffer(data) or []
        self.parser.buf, self.parser.buf_index = bytearray(), 0
        self.parser.expected_length = mav2.HEADER_LEN_V1 + 2
        got = []
        for m in msgs:
            assert m.get_type() == "HIL_ACTUATOR_CONTROLS", m
            assert all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in m.controls), m
            assert not m.mode & ARMED, f"the autopilot armed: {m}"
            if m.time_usec not in self.stamps:  # only a "rotors stopped" may come unasked
                assert not any(m.controls), f"an answer to no frame sent: {m}"
                self.stops += 1
            self.answers += 1
            got.append(m.time_usec)
        return got

    def drain(self) -> None:
        while self._read(0.0005):
            pass

    def lockstep(self, t_us: int, data: bytes, timeout_s: float = 2.0) -> float | None:
        """Send a valid frame until its answer comes, resent every 0.1 s as hauv-sim does; the
        wall time it took, None if no answer came within timeout_s (a hang)."""
        self.stamps.add(t_us)
        t0 = sent_at = time.monotonic()
        self.send(data)
        while time.monotonic() - t0 < timeout_s:
            if t_us in self._read(0.02):
                return time.monotonic() - t0
            if time.monotonic() - sent_at >= 0.1:
                assert self.ap.proc.poll() is None, f"hauv-autopilot died:\n{self.ap.stderr()}"
                self.send(data)
                self.resends += 1
                sent_at = time.monotonic()
        return None


class Hostile(Garbage):
    """Makers of hostile datagrams for the autopilot's sim port, by kind."""

    def __init__(self, rng: random.Random, port: SimPort, feeder: Feeder) -> None:
        self.rng, self.port, self.feeder = rng, port, feeder
        self.m1 = mav1.MAVLink(None, 1, mav1.MAV_COMP_ID_USER1)
        self.m2 = mav2.MAVLink(None, 1, mav2.MAV_COMP_ID_USER1)
        self.kinds: dict[str, tuple[int, Callable[[], bytes]]] = {  # weight, maker
            "random bytes": (10, self.random_bytes),
            "magic + random": (5, self.magic_random),
            "truncated frame": (8, self.truncated),
            "flipped byte": (8, self.flipped),
            "mavlink1 any id": (8, self.mavlink1),
            "mavlink2 any id": (10, self.mavlink2),
            "unknown msg id": (4, self.unknown_id),
            "sensor NaN/inf": (10, self.sensor_nonfinite),
            "sensor huge": (3, self.sensor_huge),
            "sensor odd time": (6, self.sensor_time),
            "gps absurd": (8, self.gps),
            "esc array": (8, self.esc),
            "battery/truth": (4, self.battery_truth),
            "commands, other systems": (6, self.commands),
            "oversize": (2, self.oversize),
        }

    # pieces
    def sensor(self, t_us: int, fields=REST, pressure: float = 1013.25):
        self.port.stamps.add(t_us)
        return mav2.MAVLink_hil_sensor_message(t_us, *fields, pressure, 0.0, 0.0, 20.0, 0x1BFF)

    def any_time(self) -> int:
        """A time from now, from the past, 0, or anything."""
        r = self.rng
        now = self.feeder.now_us
        return r.choice([now, now, 0, U64_MAX, r.getrandbits(64), max(1, now - 3_000_000),
                         now + r.randint(1, 10**12)])

    def valid(self) -> bytes:
        """A frame the autopilot would fly on (a sensor frame at the next time)."""
        return self.sensor(self.feeder.now_us).pack(self.m2)

    # kinds
    def truncated(self) -> bytes:
        return self.cut(self.valid() if self.rng.random() < 0.6 else self.mavlink2())

    def flipped(self) -> bytes:
        return self.flip(self.valid() if self.rng.random() < 0.6 else self.gps())

    def mavlink1(self) -> bytes:
        self.m1.srcSystem = self.rng.randint(0, 255)
        return packed(self.rng, lambda: random_message(self.rng, mav1), self.m1)

    def mavlink2(self) -> bytes:
        return packed(self.rng, lambda: random_message(self.rng, mav2), self.m2)

    def unknown_id(self) -> bytes:
        data = bytearray(self.mavlink2())
        while True:
            mid = self.rng.getrandbits(24)
            if mid not in mav2.mavlink_map:
                break
        data[7:10] = mid.to_bytes(3, "little")
        return bytes(data)

    def sensor_nonfinite(self) -> bytes:
        fields = [*REST, 1013.25]
        for i in self.rng.sample(range(10), self.rng.randint(1, 10)):
            fields[i] = self.rng.choice([NAN, INF, -INF])
        return self.sensor(self.feeder.now_us, fields[:9], fields[9]).pack(self.m2)

    def sensor_huge(self) -> bytes:
        fields = [*REST, 1013.25]
        for i in self.rng.sample(range(10), self.rng.randint(1, 10)):
            fields[i] = self.rng.choice([F32_MAX, -F32_MAX, 1e30, -1e30, 1e9, -1e9])
        return self.sensor(self.feeder.now_us, fields[:9], fields[9]).pack(self.m2)

    def sensor_time(self) -> bytes:
        r, last = self.rng, self.feeder.now_us
        t = r.choice([0, U64_MAX, 2**63, last, last - r.randint(1, 400_000),  # back a little
                      r.randint(1, max(1, last - 600_000)),  # far back: a new simulation
                      last + r.randint(1, 900_000),  # a leap it takes
                      last + r.randint(1_100_000, 10**13)])  # a leap it drops
        return self.sensor(max(0, t)).pack(self.m2)

    def gps(self) -> bytes:
        r = self.rng
        deg = [0, 2**31 - 1, -(2**31), 900_000_000, -900_000_001, 1_800_000_001,
               r.getrandbits(31), 473_977_420]
        msg = mav2.MAVLink_hil_gps_message(
            self.any_time(), r.choice([0, 1, 2, 3, 4, 5, 6, 7, 8, 255, r.getrandbits(8)]),
            r.choice(deg), r.choice(deg), r.choice([0, 2**31 - 1, -(2**31), 500_000]),
            r.choice([0, 65535, 100]), r.choice([0, 65535, 100]), r.choice([0, 65535]),
            r.choice([0, 32767, -32768]), r.choice([0, 32767, -32768]),
            r.choice([0, 32767, -32768]), r.choice([0, 65535, 36000]),
            r.choice([0, 255, 12]), r.getrandbits(8), r.getrandbits(16))
        return msg.pack(self.m2)

    def esc(self) -> bytes:
        r = self.rng
        data = [0.0] * 16 + [16.0, 0.0] + [0.0] * 40
        for i in r.sample(range(58), r.randint(1, 20)):
            data[i] = odd_float(r)
        array_id = 1 if r.random() < 0.6 else r.getrandbits(16)
        name = b"ESC" if r.random() < 0.7 else r.randbytes(10)
        return mav2.MAVLink_debug_float_array_message(self.any_time(), name, array_id,
                                                      data).pack(self.m2)

    def battery_truth(self) -> bytes:
        r = self.rng
        if r.random() < 0.5:
            return packed(r, lambda: random_message(r, mav2,
                                                    mav2.MAVLink_battery_status_message), self.m2)
        return mav2.MAVLink_hil_state_quaternion_message(
            self.any_time(), [odd_float(r) for _ in range(4)], *(odd_float(r) for _ in range(3)),
            *(r.getrandbits(31) for _ in range(3)), *(r.randint(-32768, 32767) for _ in range(3)),
            r.getrandbits(16), r.getrandbits(16),
            *(r.randint(-32768, 32767) for _ in range(3))).pack(self.m2)

    def commands(self) -> bytes:
        """Arm, mode and take-off commands (to us and to other systems) on the sim port, and
        messages of any type from other systems: the sim link takes only HIL messages."""
        r = self.rng
        mav = mav2.MAVLink(None, r.choice([1, 2, 42, 255]), r.randint(0, 255))
        target = r.choice([0, 1, 2, 42, 255])
        msg = r.choice([
            lambda: mav2.MAVLink_command_long_message(target, r.choice([0, 1]), 400, 0, 1.0,
                                                      21196.0, 0, 0, 0, 0, 0),
            lambda: mav2.MAVLink_command_long_message(target, 1, 176, 0, 1.0, r.getrandbits(8),
                                                      0, 0, 0, 0, 0),
            lambda: mav2.MAVLink_command_long_message(target, 1, 22, 0, 0, 0, 0, 0, 0, 0, 10.0),
            lambda: mav2.MAVLink_set_mode_message(target, 0x81 | r.getrandbits(8),
                                                  r.getrandbits(32)),
            lambda: mav2.MAVLink_hil_actuator_controls_message(
                self.any_time(), [1.0] * 16, ARMED, 0),
            lambda: random_message(r, mav2),
        ])
        return packed(r, msg, mav)

    def oversize(self) -> bytes:
        r = self.rng
        size = r.randint(1500, 65000)
        choice = r.randrange(3)
        if choice == 0:
            return r.randbytes(size)
        if choice == 1:  # a valid frame, then padding of start bytes
            return self.valid() + bytes([0xFD]) * (size - 100)
        parts, n = [], 0  # many hostile messages in one datagram
        while n < size:
            part = r.choice([self.sensor_nonfinite, self.esc, self.mavlink2, self.flipped,
                             self.random_bytes])()
            parts.append(part)
            n += len(part)
        return b"".join(parts)[:65000]


class Gcs:
    """A pymavlink ground station on the autopilot's GCS port."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255,
                                               dialect="development")

    def close(self) -> None:
        self.conn.close()

    def heartbeat(self, timeout_s: float = 5.0):
        end_t = time.monotonic() + timeout_s
        while time.monotonic() < end_t:
            self.conn.mav.command_long_send(1, 1, mav2.MAV_CMD_REQUEST_MESSAGE, 0,
                                            mav2.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
            m = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3)
            if m is not None and m.get_srcSystem() == 1:
                return m
        raise AssertionError("no HEARTBEAT from the autopilot")

    def param(self, name: bytes, timeout_s: float = 5.0) -> float:
        end_t = time.monotonic() + timeout_s
        while time.monotonic() < end_t:
            self.conn.mav.param_request_read_send(1, 1, name, -1)
            m = self.conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.3)
            if m is not None and m.param_id == name.decode():
                return m.param_value
        raise AssertionError(f"no PARAM_VALUE {name!r}")


AP_HOSTILE = 4000  # hostile datagrams to the autopilot's sim port
MAX_HANGS = 3  # stop early after this many (each costs the timeout)


def boot(port: SimPort, feeder: Feeder, frames: int) -> None:
    for _ in range(frames):
        t, data = feeder.frame()
        assert port.lockstep(t, data) is not None, \
            f"a valid frame at {t} us was not answered\n{port.ap.stderr()[-2000:]}"


def test_the_autopilot_sim_port_survives_a_seeded_fuzz(tmp_path):
    """Thousands of hostile datagrams to hauv-autopilot's sim port, in bursts, each followed
    by a valid frame that must be answered; no handler may raise; still disarmed, in the same
    mode, and answering a ground station at the end."""
    t0 = time.monotonic()
    rng = random.Random(2024)
    ap = AutopilotProc(tmp_path)
    port = SimPort(ap)
    gcs = Gcs(ap.gcs_port)
    hangs: list[str] = []
    try:
        feeder = Feeder(seed=5)
        boot(port, feeder, 480)  # 1.2 s of valid frames
        hb0 = gcs.heartbeat()
        assert not hb0.base_mode & ARMED
        hostile = Hostile(rng, port, feeder)
        counts: Counter[str] = Counter()
        size = bursts = 0
        worst = 0.0
        while sum(counts.values()) < AP_HOSTILE and len(hangs) < MAX_HANGS:
            burst = []
            for kind, data in draw_burst(rng, hostile.pick):
                port.send(data)
                burst.append((kind, data))
                counts[kind] += 1
                size += len(data)
            bursts += 1
            port.drain()
            t, data = feeder.frame()
            took = port.lockstep(t, data)
            if took is not None:
                worst = max(worst, took)
                continue
            # a hang: keep the burst for the report, start a new simulation and go on
            path = tmp_path / f"hang{len(hangs)}.txt"
            path.write_text("".join(f"{k}: {d.hex()}\n" for k, d in burst))
            kinds = Counter(k for k, _ in burst)
            hangs.append(f"no answer within 2 s to the valid frame at {t} us (resent every "
                         f"0.1 s, as a lockstep sim does) after a burst of {len(burst)}: "
                         f"{', '.join(f'{k} {n}' for k, n in sorted(kinds.items()))}; "
                         f"datagrams in {path}")
            feeder = hostile.feeder = Feeder(seed=5 + len(hangs))
            boot(port, feeder, 40)
        assert ap.proc.poll() is None, ap.stderr()
        assert gcs.param(b"HGT_KP") > 0
        hb = gcs.heartbeat()
        assert not hb.base_mode & ARMED and hb.custom_mode == hb0.custom_mode, (hb0, hb)
    finally:
        gcs.close()
        port.sock.close()
        code = exit_code(ap.proc)
    err = ap.stderr()
    failed = re.findall(r"a datagram's handler failed \((.*?)\); dropped", err)
    summary = re.search(r"frames=\d+ gps=\d+ bad_datagrams=\d+", err)
    print(f"\nsim-link fuzz (autopilot side): {sum(counts.values())} datagrams "
          f"({size / 1e6:.1f} MB) in {bursts} bursts, each followed by a valid frame "
          f"(answered in at most {worst * 1000:.0f} ms, {port.resends} resends); "
          f"{port.answers} answers ({port.stops} unasked stops), "
          f"{summary.group(0) if summary else '?'}; "
          f"hangs {len(hangs)}, handler errors {len(failed)}, crashes {int(code != 0)}, "
          f"{time.monotonic() - t0:.1f} s")
    print("  by kind: " + ", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
    for h in hangs:
        print(f"  hang: {h}")
    for f in failed:
        print(f"  handler error: {f}")
    assert code == 0, err[-2000:]
    assert "Traceback" not in err, err[-2000:]
    problems = [f"hang: {h}" for h in hangs] + [
        f"a datagram's handler raised (caught and dropped, but the frame it was flying on got "
        f"no answer): {f}" for f in failed]
    assert not problems, "\n".join(problems)


# ---------------------------------------------------------------- the sim's socket

SIM_HOSTILE = 3000  # hostile datagrams to hauv-sim's socket


def finite_frame(frame: Frame) -> None:
    """Every float the sim sent in this frame is finite."""
    assert frame.get("HIL_SENSOR") is not None, frame.msgs
    for msgs in frame.msgs.values():
        for m in msgs:
            assert m.get_type() != "BAD_DATA", m
            for name in m.get_fieldnames():
                v = getattr(m, name)
                for x in v if isinstance(v, list) else [v]:
                    assert not isinstance(x, float) or math.isfinite(x), (name, m)


class SimHostile(Garbage):
    """Makers of hostile datagrams for hauv-sim's socket, by kind. None of them may step the
    sim: garbage, replies it cannot decode, non-finite controls (dropped and counted) and
    replies stamped with an older frame's time (stale: ignored and counted)."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng
        self.mav = mav2.MAVLink(None, 1, 1)
        self.m1 = mav1.MAVLink(None, 1, 1)
        self.frame_us = 0  # the frame the sim waits on
        self.recent: list[int] = []  # the frames before it, oldest first
        self.non_finite = 0  # replies sent with a non-finite control
        self.packed_non_finite = 0  # of which in an oversize datagram (garbage before one
        # may swallow it: a bogus header's length runs over it)
        self.stale = 0  # replies sent with an older frame's time
        self.kinds: dict[str, tuple[int, Callable[[], bytes]]] = {
            "random bytes": (8, self.random_bytes),
            "truncated reply": (6, self.truncated),
            "flipped byte": (6, self.flipped),
            "controls NaN/inf": (12, self.controls_nonfinite),
            "controls +-1e9, stale": (6, self.controls_huge),
            "reply stale time": (8, self.stale_time),
            "other messages": (8, self.other),
            "oversize": (2, self.oversize),
        }

    def reply(self, controls, t_us: int | None = None, mode: int | None = None) -> bytes:
        r = self.rng
        return mav2.MAVLink_hil_actuator_controls_message(
            self.frame_us if t_us is None else t_us, list(controls),
            r.choice([0, ARMED, 255]) if mode is None else mode, r.getrandbits(64)).pack(self.mav)

    def an_old_time(self) -> int:
        return self.rng.choice(self.recent[-15:])

    def truncated(self) -> bytes:
        return self.cut(self.reply([self.rng.random() for _ in range(16)]))

    def flipped(self) -> bytes:
        return self.flip(self.reply([self.rng.random() for _ in range(16)]))

    def controls_nonfinite(self) -> bytes:
        r = self.rng
        ctl = [r.random() for _ in range(16)]
        for i in r.sample(range(16), r.randint(1, 16)):
            ctl[i] = r.choice([NAN, INF, -INF])
        t = r.choice([self.frame_us, 0, U64_MAX])  # times it would take
        self.non_finite += 1
        return self.reply(ctl, t, mode=ARMED)

    def controls_huge(self) -> bytes:
        if not self.recent:
            return self.controls_nonfinite()
        ctl = [self.rng.choice([1e9, -1e9, F32_MAX, -F32_MAX, 0.5]) for _ in range(16)]
        self.stale += 1
        return self.reply(ctl, self.an_old_time(), mode=ARMED)

    def stale_time(self) -> bytes:
        if not self.recent:
            return self.controls_nonfinite()
        self.stale += 1
        return self.reply([self.rng.random() for _ in range(16)], self.an_old_time())

    def other(self) -> bytes:
        """A message of any other type (MAVLink 1 or 2), any fields."""
        r = self.rng
        v1 = r.random() < 0.3
        dialect, mav = (mav1, self.m1) if v1 else (mav2, self.mav)
        ids = [i for i in sorted(dialect.mavlink_map)
               if i != mav2.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS]
        cls = dialect.mavlink_map[r.choice(ids)]
        return packed(r, lambda: random_message(r, dialect, cls), mav)

    def oversize(self) -> bytes:
        r = self.rng
        if r.random() < 0.5:
            return r.randbytes(r.randint(1500, 65000))
        parts, n, size = [], 0, r.randint(1500, 65000)
        while True:
            counted = self.non_finite
            part = r.choice([self.controls_nonfinite, self.flipped, self.other,
                             self.random_bytes])()
            if n + len(part) > size and parts:
                self.non_finite = counted  # not sent
                break
            self.packed_non_finite += self.non_finite - counted
            parts.append(part)
            n += len(part)
        return b"".join(parts)


def answer_time(rng: random.Random, frame_us: int) -> tuple[str | None, int]:
    """The time an answer is stamped with: mostly the frame's, else one the sim takes for the
    frame it waits on all the same (0: unstamped; a time of no recent frame: an autopilot on
    its own clock)."""
    if rng.random() < 0.85:
        return None, frame_us
    return "answer stamped 0/max/random/ahead", rng.choice(
        [0, U64_MAX, rng.getrandbits(64), frame_us + STEP_US * rng.randint(1, 1000)])


def test_the_sim_socket_survives_a_seeded_fuzz():
    """Thousands of hostile datagrams to hauv-sim's socket between lockstep answers: it keeps
    stepping exactly once per answer, counts the bad replies, and its physics stays finite."""
    t0 = time.monotonic()
    rng = random.Random(4048)
    hostile = SimHostile(rng)
    counts: Counter[str] = Counter()
    alts: list[int] = []
    speed = 0
    with HilPeer("--speedup", "0", "--seed", "3", timeout_s=40.0) as peer:
        frame = peer.recv(10.0)
        frames = 1
        while sum(counts.values()) < SIM_HOSTILE or frames < 2400:
            assert peer.proc.poll() is None, peer.close()
            finite_frame(frame)
            truth = frame.get("HIL_STATE_QUATERNION")
            alts.append(truth.alt)
            speed = max(speed, truth.true_airspeed)
            index = frame.time_usec // STEP_US
            hostile.frame_us = frame.time_usec
            if index % 4 == 0 and sum(counts.values()) < SIM_HOSTILE:
                for kind, data in draw_burst(rng, hostile.pick):  # a burst every 4 frames
                    peer.send_raw(data)
                    counts[kind] += 1
            # the answer: by 0.25 s of sim time, idle, full thrust, or a mix of extremes
            seg = random.Random(index // 100)
            armed = seg.random() < 0.6
            ctl = seg.choice([[1e9] * 8, [seg.choice([1e9, -1e9, F32_MAX, -F32_MAX, 0.5])
                                          for _ in range(8)]]) if armed else [0.0] * 8
            kind, t_us = answer_time(rng, frame.time_usec)
            if kind:
                counts[kind] += 1
            peer.reply(frame, ctl, armed=armed, time_usec=t_us)
            hostile.recent = [*hostile.recent[-15:], frame.time_usec]
            while True:  # the next frame; nothing in the burst may have stepped the sim
                nxt = peer.recv(3.0)  # a lockstep sim resends within 0.1 s: never silent
                if nxt.time_usec != frame.time_usec:  # not a resend of the frame answered
                    break
            assert nxt.time_usec == frame.time_usec + STEP_US, (frame.time_usec, nxt.time_usec)
            frame, frames = nxt, frames + 1
        alive = peer.proc.poll() is None
        err = peer.close()
    assert alive, err
    m = re.search(r"hauv-sim: t=([\d.]+) s at N,E,U=(\S+) m frames=(\d+) resends=\d+ "
                  r"stale=(\d+) .* bad_datagrams=(\d+) bad_messages=(\d+) "
                  r"invalid_controls=(\d+)", err)
    assert m, err
    sim_t, where = float(m.group(1)), m.group(2)
    stale, bad, bad_msgs, invalid = (int(m.group(i)) for i in range(4, 8))
    print(f"\nsim-link fuzz (sim side): {sum(counts.values())} datagrams; {frames} frames, "
          f"all finite (height {(min(alts) - alts[0]) / 1000:.2f} to "
          f"{(max(alts) - alts[0]) / 1000:.2f} m, up to {speed / 100:.1f} m/s); sim "
          f"t={sim_t:.3f} s at N,E,U={where} m; it counted stale {stale}, bad_datagrams {bad}, "
          f"bad_messages {bad_msgs}, invalid_controls {invalid}; crashes 0, "
          f"{time.monotonic() - t0:.1f} s")
    print("  by kind: " + ", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
    assert "Traceback" not in err, err[-2000:]
    assert sim_t >= 5.9 and all(math.isfinite(float(x)) for x in where.split(","))
    # every hostile reply arrived and was recognised for what it was
    assert stale == hostile.stale
    assert hostile.non_finite - hostile.packed_non_finite <= invalid <= hostile.non_finite
