"""A bounded, seeded fuzz of the ground-station link through the autopilot's real UDP socket, in
flight: hauv-autopilot (`--height 1.5`) flies on a real-time hauv-sim in lockstep, a legit
ground station (pymavlink, its own socket) has recorded its state, and a separate hostile socket
sends seeded bursts to the same GCS port.

The bursts: random bytes, truncated frames, bad CRCs and flipped bytes (of valid frames that
would change the vehicle's state), MAVLink 1 and 2 messages of any type (those of a type the
link handles addressed to other systems), unknown message ids, commands of random ids (unknown
or read-only) with NaN, infinite and out-of-range params, the commands that change state (arm,
modes, take-off, speed, reposition, mission current, message intervals, standard modes, reboot)
with invalid params only, SET_MODE, position targets and GUIDED mission items that must be
refused, any MANUAL_CONTROL (GUIDED flies no sticks), PARAM_SET with NaN, infinite or
out-of-bounds values and with garbage names, MISSION_COUNT 65535 with nothing after,
MISSION_COUNT for other mission types, items out of sequence, whole uploads with one invalid
item, valid state-changing messages for other systems and components (a valid disarm for
system 7 must be ignored), and oversize datagrams. Not sent to this vehicle: what would validly
change its state (LAND, RTL and MISSION_START take any params; a finite local target is flown
however far, the fences being the bound).

After each burst the legit ground station asks: a PARAM_REQUEST_READ, REQUEST_MESSAGE HEARTBEAT
and GLOBAL_POSITION_INT (and AUTOPILOT_VERSION every third burst), each acked and answered; the
vehicle must still be armed in its mode, at about 1.5 m, where it hovered, and the value
unchanged. Every tenth burst (and at the end) the mission it uploaded downloads identical and
every recorded parameter reads the same; at the end every parameter does, the streams still
flow, and the process exits cleanly on SIGTERM, having reported no handler failure and no
commander message. What the ground station is sent unasked is checked as well (a set taken is
echoed to every GCS, a new mission or current item shows at once), and so are the replies to
the hostile socket: no command that changes state acked ACCEPTED, no mission write accepted,
no message for another system answered at all. On a failure the last bursts are kept, hex, in
a file named in the message: the reproducer.

Bursts fit a receive buffer (tests.helpers.garbage.draw_burst), so that every datagram is taken.
"""

from __future__ import annotations

import math
import random
import re
import socket
import struct
import subprocess
import sys
import time
from collections import Counter, deque
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import pytest
from pymavlink.dialects.v10 import development as mav1
from pymavlink.dialects.v20 import development as mav2

import params
from autopilot import paramtable
from autopilot.link import telemetry
from autopilot.loop import load_values
from hauv import mission as msn
from hauv.frames import EARTH_RADIUS_M
from hauv.modes import BY_NAME, BY_NUMBER
from sitl.launcher import free_udp_port
from tests.helpers.garbage import (
    F32_MAX,
    Garbage,
    draw_burst,
    field_value,
    odd_float,
    packed,
    random_message,
)
from tests.helpers.garbage import GCS_TYPES as TYPES
from tests.helpers.missiongcs import MissionGcs, mission_of
from tests.helpers.sitlproc import end, exit_code

pytestmark = pytest.mark.sitl

NAN, INF = math.nan, math.inf
INT32_MAX = 2**31 - 1  # COMMAND_INT x, y: not given (NaN)
ARMED = mav2.MAV_MODE_FLAG_SAFETY_ARMED
ACCEPTED = mav2.MAV_RESULT_ACCEPTED
REQUEST_MESSAGE = mav2.MAV_CMD_REQUEST_MESSAGE
HEIGHT_M, ALT_TOL_M = 1.5, 0.4  # --height, and how far from it the vehicle may be
GCS_HOSTILE = 10000  # hostile datagrams
FUZZ_WALL_S = 14.0  # a slow machine stops sending early (and says so) rather than time out
MAX_HANGS = 3  # stop early after this many unanswered rounds of questions (each costs 3 s)
DRIFT_M = 1.2  # how far it may wander from where it hovered (it does 0.5 m in 10 s)
HISTORY = 300  # bursts kept for a reproducer
FULL_EVERY = 10  # bursts between full checks (mission download, every recorded parameter)
OTHERS_COMP = 77  # the source component of every message for another system (and no other)
RECORDED = ("HGT_KP", "TKOFF_ALT_M", "WP_RADIUS_M", "FENCE_ALT_M", "FS_SIM_ACTION",
            "ALLOC_ITER")
HANDLED = frozenset({*TYPES, "HEARTBEAT", "SET_POSITION_TARGET_GLOBAL_INT"})  # by the link

V = load_values()
HOME = (V["home_lat_deg"], V["home_lon_deg"])
HOME_E7 = (round(HOME[0] * 1e7), round(HOME[1] * 1e7))
SURFACE_AMSL_M = V["surface_alt_amsl_m"]
DECLS = params.load("autopilot")  # what the GCS port serves (no --params, no state dir)
UPPER_NAMES = {n.upper() for n in DECLS}
N_PARAMS = len(paramtable.load())  # with the read-only CA_ROTOR_COUNT

_CMD = mav2.enums["MAV_CMD"]
DEFINED_CMDS = {c for c, e in _CMD.items() if not e.name.endswith("ENUM_END")}
READ_ONLY_CMDS = {c for c, e in _CMD.items()
                  if e.name.startswith(("MAV_CMD_REQUEST_", "MAV_CMD_GET_"))
                  or e.name == "MAV_CMD_RUN_PREARM_CHECKS"}
ARM = mav2.MAV_CMD_COMPONENT_ARM_DISARM
# the commands the link carries out that change state: sent to us with invalid params only
# (LAND, RTL and MISSION_START have none that are invalid: they go to other systems only)
INVALID_ONLY = (ARM, mav2.MAV_CMD_DO_SET_MODE, mav2.MAV_CMD_NAV_TAKEOFF,
                mav2.MAV_CMD_DO_CHANGE_SPEED, mav2.MAV_CMD_DO_REPOSITION,
                mav2.MAV_CMD_DO_SET_MISSION_CURRENT, mav2.MAV_CMD_SET_MESSAGE_INTERVAL,
                mav2.MAV_CMD_DO_SET_STANDARD_MODE, mav2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN)
NOT_MODES = [n for n in range(64) if n not in BY_NUMBER] + [255, 65535, 2**31, 2**32 - 1]
NOT_STANDARD = [n for n in range(16) if telemetry.mode_by_standard(n, False) is None
                and telemetry.mode_by_standard(n, True) is None] + [255, 65535, -1]
STREAM_IDS = sorted({*telemetry.STREAMS, *telemetry.ALIASES})
NOT_STREAMS = [n for n in (0, 1, 2, 4, 76, 77, 253, 512, 65535) if n not in STREAM_IDS]
BAD_FRAMES = [1, 2, 4, 7, 8, 9, 10, 11, 12, 13, 20, 21, 255]  # no global target in these
GOOD_FRAMES = [0, 3, 5, 6]  # GLOBAL(_INT) AMSL, GLOBAL_RELATIVE_ALT(_INT)
LOCAL_FRAMES = [1, 7, 8, 9]  # LOCAL_NED, LOCAL_OFFSET_NED, BODY_NED, BODY_OFFSET_NED
POS_ONLY = 0xDF8  # SET_POSITION_TARGET_*: positions taken, the rest ignored
UNSUPPORTED_ITEMS = [c for c in (0, 17, 18, 31, 84, 85, 92, 115, 176, 183, 189, 192, 400,
                                 65535) if c not in msn.COMMAND_NAMES]


def f32(x: float) -> str:
    """A float as it travels (REAL32), NaN included, for comparing."""
    return struct.pack("<f", x).hex()


def item_key(m) -> tuple:
    """Every field of a downloaded MISSION_ITEM_INT."""
    return (m.seq, m.frame, m.command, m.current, m.autocontinue, f32(m.param1), f32(m.param2),
            f32(m.param3), f32(m.param4), m.x, m.y, f32(m.z), m.mission_type)


# ---------------------------------------------------------------- the processes

class Flight:
    """hauv-autopilot told to fly at 1.5 m, its GCS port read from its banner, and a real-time
    lockstep hauv-sim flying it."""

    def __init__(self, tmp: Path) -> None:
        self.err_path, self.sim_err_path = tmp / "ap.err", tmp / "sim.err"
        self.sim_port = free_udp_port()
        self.sim: subprocess.Popen | None = None
        with open(self.err_path, "w") as err:
            self.ap = subprocess.Popen(
                [sys.executable, "-m", "autopilot.cli",
                 "--no-default-outs", "--sim",
                 f"udpin:127.0.0.1:{self.sim_port}", "--gcs-bind", "udpin:127.0.0.1:0",
                 "--height", f"{HEIGHT_M:g}"], stdout=subprocess.DEVNULL, stderr=err)
        m = None
        deadline = time.monotonic() + 15
        while m is None and time.monotonic() < deadline and self.ap.poll() is None:
            if (m := re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)", self.stderr())) is None:
                time.sleep(0.05)
        if m is None:
            end(self.ap)
            raise AssertionError(f"hauv-autopilot did not start:\n{self.stderr()}")
        self.gcs_port = int(m.group(1))
        try:
            with open(self.sim_err_path, "w") as err:
                self.sim = subprocess.Popen(
                    [sys.executable, "-m", "sim.cli", "--autopilot",
                     f"127.0.0.1:{self.sim_port}", "--speedup", "1", "--seed", "3",
                     "--duration", "120"], stdout=subprocess.DEVNULL, stderr=err)
        except BaseException:
            end(self.ap)
            raise

    def stderr(self) -> str:
        return self.err_path.read_text()

    def close(self) -> int:
        """SIGTERM to the autopilot (its exit code), then to the sim; both by PID."""
        code = exit_code(self.ap)
        if self.sim is not None:
            end(self.sim)
        return code


# ---------------------------------------------------------------- the legit ground station

class Legit:
    """The operator's ground station on its own socket (tests.helpers.missiongcs'
    MissionGcs for the mission protocol); a hook sees every message it receives."""

    def __init__(self, port: int) -> None:
        self.gcs = MissionGcs(port)
        self.conn, self.mav = self.gcs.conn, self.gcs.mav
        self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.conn.message_hooks.append(self._seen)
        self.hb, self.hb_at = None, 0.0
        self.gpi, self.gpi_at = None, 0.0
        self.version_at = 0.0
        self.texts: list[str] = []
        self.param_values: list[tuple[str, float]] = []
        self.progress: set[tuple] = set()  # MISSION_CURRENT (seq, total, state, mode) seen
        self.statuses: Counter[int] = Counter()  # HEARTBEAT system_status
        self.attitudes = 0
        self.rounds = 0
        self.worst_s = 0.0

    def close(self) -> None:
        self.gcs.close()

    def _seen(self, _conn, m) -> None:
        if m.get_srcSystem() != 1:
            return
        t, now = m.get_type(), time.monotonic()
        if t == "HEARTBEAT":
            self.hb, self.hb_at = m, now
            self.statuses[m.system_status] += 1
        elif t == "GLOBAL_POSITION_INT":
            self.gpi, self.gpi_at = m, now
        elif t == "AUTOPILOT_VERSION":
            self.version_at = now
        elif t == "STATUSTEXT":
            self.texts.append(m.text)
        elif t == "PARAM_VALUE":
            self.param_values.append((m.param_id, m.param_value))
        elif t == "MISSION_CURRENT":
            self.progress.add((m.seq, m.total, m.mission_state, m.mission_mode))
        elif t == "ATTITUDE":
            self.attitudes += 1

    def heartbeat(self) -> None:
        self.mav.srcComponent = 190
        self.mav.heartbeat_send(mav2.MAV_TYPE_GCS, mav2.MAV_AUTOPILOT_INVALID, 0, 0,
                                mav2.MAV_STATE_ACTIVE)

    def pump(self, seconds: float) -> None:
        end_t = time.monotonic() + seconds
        while (left := end_t - time.monotonic()) > 0:
            self.conn.recv_match(blocking=True, timeout=left)

    def climbed(self, timeout_s: float = 30.0) -> None:
        """Wait until GLOBAL_POSITION_INT says the vehicle is above 1.3 m."""
        end_t = time.monotonic() + timeout_s
        while time.monotonic() < end_t:
            self.heartbeat()  # a ground station: it is sent the streams
            self.pump(0.3)
            if self.gpi is not None and self.gpi.relative_alt > 1300:
                return
        raise AssertionError(f"no climb above 1.3 m in {timeout_s:g} s (last: {self.gpi})")

    def questions(self, name: str, version: bool, timeout_s: float = 3.0) -> dict | None:
        """PARAM_REQUEST_READ `name` and REQUEST_MESSAGE HEARTBEAT, GLOBAL_POSITION_INT (and
        AUTOPILOT_VERSION), each from its own component so that its COMMAND_ACK says which;
        resent every 0.5 s. What came back: the value, the heartbeat and the position that
        answered (None if refused, and the refusals in "refused"); None if not all of it
        within timeout_s."""
        self.rounds += 1
        comp = 100 + 3 * (self.rounds % 40)
        wants = {comp: "hb", comp + 1: "gpi"}
        ids = {"hb": mav2.MAVLINK_MSG_ID_HEARTBEAT, "gpi": mav2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
               "version": mav2.MAVLINK_MSG_ID_AUTOPILOT_VERSION}
        if version:
            wants[comp + 2] = "version"
        got: dict = {"refused": []}
        t0 = time.monotonic()
        sent = -INF
        while (now := time.monotonic()) - t0 < timeout_s:
            if now - sent >= 0.5:
                sent = now
                self.heartbeat()
                self.mav.param_request_read_send(1, 1, name.encode(), -1)
                for c, want in wants.items():
                    self.mav.srcComponent = c
                    self.mav.command_long_send(1, 1, REQUEST_MESSAGE, 0, ids[want], 0, 0, 0, 0,
                                               0, 0)
                self.mav.srcComponent = 190
            m = self.conn.recv_match(blocking=True, timeout=0.05)
            if m is None or m.get_srcSystem() != 1:
                continue
            if m.get_type() == "PARAM_VALUE" and m.param_id == name:
                got.setdefault("param", m.param_value)
            elif (m.get_type() == "COMMAND_ACK" and m.command == REQUEST_MESSAGE
                  and m.target_system == 255 and m.target_component in wants):
                want = wants[m.target_component]
                if want in got:
                    pass  # the answer to a resend
                elif m.result != ACCEPTED:
                    got[want] = None
                    got["refused"].append(f"REQUEST_MESSAGE {ids[want]}: result {m.result}")
                elif want == "hb" and self.hb_at >= t0:
                    got["hb"] = self.hb  # sent just before its ack
                elif want == "gpi" and self.gpi_at >= t0:
                    got["gpi"] = self.gpi
                elif want == "version" and self.version_at >= t0:
                    got["version"] = True
            if "param" in got and all(w in got for w in wants.values()):
                got["took_s"] = time.monotonic() - t0
                self.worst_s = max(self.worst_s, got["took_s"])
                return got
        return None

    def mission(self) -> list[tuple]:
        """The mission as downloaded, every field of every item (MissionGcs._wait resends)."""
        ask = partial(self.mav.mission_request_list_send, 1, 1, 0)
        ask()
        count = self.gcs._wait(["MISSION_COUNT"], ask, "MISSION_COUNT").count
        items = []
        for seq in range(count):
            ask = partial(self.mav.mission_request_int_send, 1, 1, seq, 0)
            ask()
            while (m := self.gcs._wait(["MISSION_ITEM_INT"], ask, f"item {seq}")).seq != seq:
                pass
            items.append(item_key(m))
        return items

    def param(self, name: str) -> float:
        ask = partial(self.mav.param_request_read_send, 1, 1, name.encode(), -1)
        ask()
        while (m := self.gcs._wait(["PARAM_VALUE"], ask, name)).param_id != name:
            pass
        return m.param_value

    def all_params(self, timeout_s: float = 10.0) -> dict[str, float]:
        """PARAM_REQUEST_LIST, the missing ones asked for again by index."""
        self.mav.param_request_list_send(1, 1)
        got: dict[int, tuple[str, float]] = {}
        count = None
        end_t, quiet = time.monotonic() + timeout_s, time.monotonic()
        while time.monotonic() < end_t:
            m = self.conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.1)
            if m is not None and m.get_srcSystem() == 1:
                got[m.param_index] = (m.param_id, m.param_value)
                count, quiet = m.param_count, time.monotonic()
                if len(got) == count:
                    break
            elif time.monotonic() - quiet > 0.5:  # the list again, or the missing ones
                if count is None:
                    self.mav.param_request_list_send(1, 1)
                for i in set(range(count or 0)) - set(got):
                    self.mav.param_request_read_send(1, 1, b"", i)
                quiet = time.monotonic()
        assert count is not None and len(got) == count, f"{len(got)} of {count} parameters"
        return dict(got.values())


# ---------------------------------------------------------------- the hostile socket

class Hostile(Garbage):
    """Makers of hostile datagrams for the autopilot's GCS port, by kind, and what came back."""

    def __init__(self, rng: random.Random, port: int) -> None:
        self.rng = rng
        self.addr = ("127.0.0.1", port)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.m1 = mav1.MAVLink(None, 255, 190)
        self.m2 = mav2.MAVLink(None, 255, 190)
        self.parser = mav2.MAVLink(None, 255, 190)
        self.parser.robust_parsing = True
        self.queue: list[tuple[str, bytes]] = []  # the rest of a sequence, sent next
        self.replies: Counter[str] = Counter()
        self.results: Counter[str] = Counter()
        self.kinds = {  # weight, maker
            "random bytes": (6, self.random_bytes),
            "magic + random": (4, self.magic_random),
            "truncated frame": (6, self.truncated),
            "bad crc": (6, self.bad_crc),
            "flipped byte": (6, self.flipped),
            "mavlink1 any id": (5, self.mavlink1),
            "mavlink2 any id": (6, self.mavlink2),
            "unknown msg id": (3, self.unknown_id),
            "command random id": (8, self.command_random),
            "state command, invalid params": (10, self.command_invalid),
            "SET_MODE invalid": (3, self.set_mode_invalid),
            "MANUAL_CONTROL": (2, self.manual_control),
            "position target invalid": (5, self.position_invalid),
            "guided item invalid": (3, self.guided_item_invalid),
            "PARAM_SET invalid value": (6, self.param_invalid),
            "PARAM_SET garbage name": (3, self.param_garbage),
            "param reads": (2, self.param_reads),
            "MISSION_COUNT huge": (2, self.count_huge),
            "MISSION_COUNT other types": (2, self.count_other_types),
            "items out of sequence": (3, self.out_of_sequence),
            "upload, one item invalid": (3, self.upload_invalid),
            "mission misc": (3, self.mission_misc),
            "streams, ftp, heartbeat": (2, self.streams_ftp),
            "other systems": (8, self.others),
            "oversize": (2, self.oversize),
        }

    def pick(self) -> tuple[str, bytes]:
        if self.queue:
            return self.queue.pop(0)
        name, data = super().pick()
        if isinstance(data, list):  # a sequence: one datagram now, the rest next
            self.queue += [(name, d) for d in data[1:]]
            data = data[0]
        return name, data

    def send(self, data: bytes) -> None:
        self.sock.sendto(data, self.addr)

    # packing
    def pack(self, msg, v1: bool = True, others: bool = False) -> bytes:
        """A development message packed by a random system and component (OTHERS_COMP only
        for a message to another system), as MAVLink 1 now and then if v1 (its extension
        fields are then lost: mission_type reads 0) and its id fits."""
        r = self.rng
        sysid = r.choice([255, 254, 250, 1, 0, r.randint(0, 255)])
        comp = OTHERS_COMP if others else r.choice([190, 0, 1, 250, r.randint(0, 255)])
        if comp == OTHERS_COMP and not others:
            comp += 1
        cls1 = mav1.mavlink_map.get(msg.get_msgId())
        if v1 and cls1 is not None and r.random() < 0.35:
            self.m1.srcSystem, self.m1.srcComponent = sysid, comp
            return cls1(*(getattr(msg, f"_{f}_raw", getattr(msg, f))  # char[]: the bytes
                          for f in cls1.fieldnames)).pack(self.m1)
        self.m2.srcSystem, self.m2.srcComponent = sysid, comp
        return msg.pack(self.m2)

    # values
    def us(self) -> tuple[int, int]:
        """A target that is this autopilot: system 1 or broadcast, component 1 or broadcast."""
        return self.rng.choice([1, 1, 1, 0]), self.rng.choice([1, 1, 0])

    def any_float(self) -> float:
        r = self.rng
        return r.choice([odd_float(r), field_value(r, "float", 1), float(r.randint(0, 600)),
                         r.choice([-1.0, -2.0, 0.5, 21196.0])])

    def any_i32(self) -> int:
        return self.rng.choice([field_value(self.rng, "int32_t", 1), INT32_MAX, *HOME_E7])

    def random_cmd_id(self) -> int:
        """A command that changes nothing: undefined, or a defined read-only one."""
        r = self.rng
        while True:
            c = r.choice([r.getrandbits(16), r.getrandbits(16), r.choice(sorted(READ_ONLY_CMDS)),
                          0, 65535, 31999])
            if c not in DEFINED_CMDS or c in READ_ONLY_CMDS:
                return c

    def bad_global_deg(self) -> tuple[float, float, float]:
        """Latitude, longitude (deg) and altitude of a global target that must be refused."""
        r = self.rng
        lat, lon = HOME
        alt = r.choice([SURFACE_AMSL_M + HEIGHT_M, HEIGHT_M, NAN])
        k = r.randrange(6)
        if k == 0:
            return NAN, lon, alt  # one of the two given
        if k == 1:
            return lat, NAN, alt
        if k == 2:
            return r.choice([INF, -INF, 90.5, -90.5, 1e30, F32_MAX]), lon, alt
        if k == 3:
            return lat, r.choice([INF, -INF, 180.5, -181.0, 1e30]), alt
        if k == 4:  # beyond 5 km
            return lat + r.choice([0.1, -0.1, 1.0, 40.0]), lon + r.choice([0.0, 0.2]), alt
        return NAN, NAN, r.choice([INF, -INF, -1e6, -F32_MAX])  # here, at no height it flies

    def bad_global_int(self) -> tuple[int, int, int, float]:
        """Frame, x, y (degE7) and z of a global target that must be refused."""
        r = self.rng
        x0, y0 = HOME_E7
        frame, z = r.choice(GOOD_FRAMES), r.choice([HEIGHT_M, SURFACE_AMSL_M + HEIGHT_M, NAN])
        k = r.randrange(6)
        if k == 0:
            return r.choice(BAD_FRAMES), x0, y0, HEIGHT_M
        if k == 1:  # INT32_MAX: not given
            return (frame, *r.choice([(INT32_MAX, y0), (x0, INT32_MAX)]), z)
        if k == 2:
            return frame, r.choice([900_000_001, -900_000_001, 2**31 - 2, -(2**31)]), y0, z
        if k == 3:
            return frame, x0, r.choice([1_800_000_001, -1_800_000_001, 2**31 - 2, -(2**31)]), z
        if k == 4:
            return frame, x0 + r.choice([1_000_000, -1_000_000, 100_000_000]), y0, z
        return frame, INT32_MAX, INT32_MAX, r.choice([INF, -INF, -1e6, -F32_MAX])

    def bad_params(self, cmd: int) -> list[float]:
        """Params for one of INVALID_ONLY that it must refuse (the others random)."""
        r = self.rng
        p = [self.any_float() for _ in range(7)]
        if cmd == ARM:
            p[0] = r.choice([NAN, INF, -INF, 2.0, -1.0, 0.5, 1e30, 21196.0, 1.0000001])
        elif cmd == mav2.MAV_CMD_DO_SET_MODE:
            if r.random() < 0.5:  # no custom-mode flag, or not a whole number
                p[0] = r.choice([NAN, INF, -INF, 0.0, 2.0, 128.0, 0.5, 1.5, -1.0, 2.0**32])
            else:
                p[0] = r.choice([1.0, 129.0, 209.0, 217.0])
                p[1] = r.choice([*map(float, NOT_MODES), NAN, INF, -INF, 2.5, -4.0, 1e30])
        elif cmd == mav2.MAV_CMD_NAV_TAKEOFF:
            p[6] = r.choice([INF, -INF, 0.0, 0.29, -1.5, 100.5, 1e30, F32_MAX, -F32_MAX])
        elif cmd == mav2.MAV_CMD_DO_CHANGE_SPEED:
            if r.random() < 0.5:
                p[0] = r.choice([2.0, 3.0, NAN, INF, -1.0, 0.5, 1e30])
            else:
                p[0] = r.choice([0.0, 1.0])
                p[1] = r.choice([NAN, INF, -INF, 0.05, 50.5, 1e30, -3.0, -1.5, F32_MAX])
        elif cmd == mav2.MAV_CMD_DO_REPOSITION:
            p[4], p[5], p[6] = self.bad_global_deg()
        elif cmd == mav2.MAV_CMD_DO_SET_MISSION_CURRENT:
            p[0] = r.choice([NAN, INF, -INF, -1.0, -0.5, 3.0, 3.5, 4.0, 65535.0, 1e30])
        elif cmd == mav2.MAV_CMD_SET_MESSAGE_INTERVAL:
            if r.random() < 0.5:
                p[0] = r.choice([*map(float, NOT_STREAMS), NAN, INF, -INF, 1e30])
            else:
                p[0], p[1] = float(r.choice(STREAM_IDS)), r.choice([NAN, INF, -INF])
        elif cmd == mav2.MAV_CMD_DO_SET_STANDARD_MODE:
            p[0] = r.choice([*map(float, NOT_STANDARD), NAN, INF, -INF, 1e30])
        elif cmd == mav2.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:
            p[0] = r.choice([NAN, INF, -INF, 1e30, 7.0])
        return p

    def good_item(self, ts: int, tc: int, seq: int, mission_type: int = 0, v1: bool = True):
        """A waypoint that could be flown (not the legit mission's)."""
        r = self.rng
        return self.pack(mav2.MAVLink_mission_item_int_message(
            ts, tc, seq, 6, 16, r.choice([0, 1]), 1, 0.0, 0.0, 0.0, NAN, HOME_E7[0] + 300,
            HOME_E7[1] + r.randint(-300, 300), 2.0, mission_type), v1=v1)

    def bad_item(self, ts: int, tc: int, seq: int) -> bytes:
        """A mission item that hauv.mission.check_item refuses on its own, whatever the
        mission around it (MISSION_ITEM when a coordinate is NaN)."""
        r = self.rng
        it = [16, 6, 0.0, 0.0, 0.0, NAN, HOME[0] + 2e-5, HOME[1], 2.0]
        k = r.randrange(12)
        if k == 0:
            it[0] = r.choice(UNSUPPORTED_ITEMS)
        elif k == 1:
            it[1] = r.choice(BAD_FRAMES)
        elif k == 2:
            it[6] = r.choice([90.5, -95.0, 214.0])
        elif k == 3:
            it[7] = r.choice([180.5, -185.0, 214.0])
        elif k == 4:
            it[6] = HOME[0] + r.choice([0.1, -0.5])  # beyond 5 km
        elif k == 5:
            it[8] = r.choice([INF, -INF, NAN, -1e6, -F32_MAX])
        elif k == 6:
            it[2] = r.choice([-1.0, INF, -INF])  # hold time
        elif k == 7:
            it[5] = r.choice([INF, -INF])  # yaw
        elif k == 8:
            it[6 + r.randrange(2)] = NAN
        elif k == 9:
            it[0], it[8] = msn.NAV_TAKEOFF, r.choice([0.0, -1.0])
        elif k == 10:
            it = [msn.DO_JUMP, 2, r.choice([float(seq), -1.0, 0.5, 1000.0]), 1.0, 0.0, 0.0,
                  0.0, 0.0, 0.0]
        else:
            it = [msn.DO_CHANGE_SPEED, 2, 1.0, r.choice([51.0, INF, -5.0, NAN]), 0.0, 0.0,
                  0.0, 0.0, 0.0]
        cmd, frame, p1, p2, p3, p4, lat, lon, alt = it
        current = r.choice([0, 1])
        if math.isfinite(lat) and math.isfinite(lon) and r.random() < 0.7:
            return self.pack(mav2.MAVLink_mission_item_int_message(
                ts, tc, seq, frame, cmd, current, 1, p1, p2, p3, p4, round(lat * 1e7),
                round(lon * 1e7), alt, 0))
        return self.pack(mav2.MAVLink_mission_item_message(
            ts, tc, seq, frame, cmd, current, 1, p1, p2, p3, p4, lat, lon, alt, 0))

    def danger(self, ts: int = 1, tc: int = 1):
        """A valid message that would change the vehicle's state (for ts, tc)."""
        r = self.rng
        x0, y0 = HOME_E7

        def long(cmd, *p):
            return mav2.MAVLink_command_long_message(ts, tc, cmd, 0, *p, *[0.0] * (7 - len(p)))

        makers = [
            lambda: long(ARM, 0.0, 21196.0),  # disarm, forced: in flight
            lambda: long(mav2.MAV_CMD_NAV_LAND),
            lambda: long(mav2.MAV_CMD_NAV_RETURN_TO_LAUNCH),
            lambda: long(mav2.MAV_CMD_MISSION_START),
            lambda: long(mav2.MAV_CMD_DO_SET_MODE, 1.0, 9.0),
            lambda: long(mav2.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 3.0),
            lambda: long(mav2.MAV_CMD_DO_CHANGE_SPEED, 1.0, 0.5),
            lambda: long(mav2.MAV_CMD_DO_SET_MISSION_CURRENT, 2.0),
            lambda: long(mav2.MAV_CMD_SET_MESSAGE_INTERVAL, 33.0, -1.0),
            lambda: long(mav2.MAV_CMD_DO_SET_STANDARD_MODE, 7.0),
            lambda: mav2.MAVLink_command_int_message(ts, tc, 6, mav2.MAV_CMD_DO_REPOSITION, 0,
                                                     0, -1.0, 1.0, 0, NAN, x0, y0, 3.0),
            lambda: mav2.MAVLink_set_mode_message(ts, 1, r.choice([0, 6, 9, 16])),
            lambda: mav2.MAVLink_mission_clear_all_message(ts, tc, 0),
            lambda: mav2.MAVLink_mission_count_message(ts, tc, 0, 0),
            lambda: mav2.MAVLink_mission_set_current_message(ts, tc, 2),
            lambda: mav2.MAVLink_param_set_message(ts, tc, b"HGT_KP", 2.5, 9),
            lambda: mav2.MAVLink_request_data_stream_message(ts, tc, 0, 0, 0),
            lambda: mav2.MAVLink_set_position_target_local_ned_message(
                0, ts, tc, 1, POS_ONLY, 2.0, 1.0, -3.0, 0, 0, 0, 0, 0, 0, 0, 0),
            lambda: mav2.MAVLink_set_position_target_global_int_message(
                0, ts, tc, 6, POS_ONLY, x0 + 200, y0, 3.0, 0, 0, 0, 0, 0, 0, 0, 0),
            lambda: mav2.MAVLink_mission_item_int_message(ts, tc, 0, 6, 16, 2, 1, 0, 0, 0, NAN,
                                                          x0 + 200, y0, 3.0, 0),
        ]
        return r.choice(makers)()

    def danger_frame(self) -> bytes:
        return self.pack(self.danger())

    # kinds
    def truncated(self) -> bytes:
        return self.cut(self.danger_frame() if self.rng.random() < 0.7 else self.mavlink2())

    def bad_crc(self) -> bytes:
        data = bytearray(self.danger_frame())
        i = self.rng.choice([[-1], [-2], [-1, -2]])
        for k in i:
            data[k] ^= self.rng.randint(1, 255)
        return bytes(data)

    def flipped(self) -> bytes:
        return self.flip(self.danger_frame())

    def sanitized(self, msg):
        """A message of a type the link handles goes to another system (those for this one
        come from the kinds below, which keep them invalid)."""
        if msg.get_type() in HANDLED:
            for f in ("target_system", "target"):
                if f in msg.fieldnames:
                    setattr(msg, f, self.rng.randint(2, 255))
        return msg

    def mavlink1(self) -> bytes:
        r = self.rng
        self.m1.srcSystem, self.m1.srcComponent = r.randint(0, 255), r.choice([190, 1, 0])
        return packed(r, lambda: self.sanitized(random_message(r, mav1)), self.m1)

    def mavlink2(self) -> bytes:
        r = self.rng
        self.m2.srcSystem, self.m2.srcComponent = r.randint(0, 255), r.choice([190, 1, 0])
        return packed(r, lambda: self.sanitized(random_message(r, mav2)), self.m2)

    def unknown_id(self) -> bytes:
        r = self.rng
        if r.random() < 0.3:
            data = bytearray(self.mavlink1())
            if data[:1] == b"\xfe" and len(data) > 5:
                data[5] = r.choice(sorted(set(range(256)) - set(mav1.mavlink_map)))
            return bytes(data)
        data = bytearray(self.mavlink2())
        if data[:1] == b"\xfd" and len(data) > 9:
            while (mid := r.getrandbits(24)) in mav2.mavlink_map:
                pass
            data[7:10] = mid.to_bytes(3, "little")
        return bytes(data)

    def command_random(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        cmd = self.random_cmd_id()
        p = [self.any_float() for _ in range(7)]
        if r.random() < 0.5:
            msg = mav2.MAVLink_command_long_message(ts, tc, cmd, r.getrandbits(8), *p)
        else:
            msg = mav2.MAVLink_command_int_message(
                ts, tc, r.choice([0, 1, 3, 5, 6, 10, 11, r.getrandbits(8)]), cmd,
                r.getrandbits(8), r.getrandbits(8), *p[:4], self.any_i32(), self.any_i32(), p[6])
        return self.pack(msg)

    def command_invalid(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        cmd = r.choice(INVALID_ONLY)
        p = self.bad_params(cmd)
        if r.random() < 0.6:
            msg = mav2.MAVLink_command_long_message(ts, tc, cmd, r.getrandbits(8), *p)
        else:  # COMMAND_INT: x, y are p[4], p[5] (degE7 in global frames), z is p[6]
            if cmd == mav2.MAV_CMD_DO_REPOSITION:
                frame, x, y, z = self.bad_global_int()
            else:
                frame, x, y, z = r.choice([0, 1, 3, 5, 6]), self.any_i32(), self.any_i32(), p[6]
            msg = mav2.MAVLink_command_int_message(ts, tc, frame, cmd, 0, 0, *p[:4], x, y, z)
        return self.pack(msg)

    def set_mode_invalid(self) -> bytes:
        r = self.rng
        if r.random() < 0.5:  # no MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            msg = mav2.MAVLink_set_mode_message(self.us()[0], r.getrandbits(8) & ~1,
                                                r.choice([0, 6, 9, r.getrandbits(32)]))
        else:
            msg = mav2.MAVLink_set_mode_message(self.us()[0], r.getrandbits(8) | 1,
                                                r.choice(NOT_MODES))
        return self.pack(msg)

    def manual_control(self) -> bytes:
        """Any sticks: GUIDED flies none of them."""
        r = self.rng
        msg = random_message(r, mav2, mav2.MAVLink_manual_control_message)
        msg.target = r.choice([1, 0])
        return packed(r, lambda: msg, self.m2)

    def position_invalid(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        if r.random() < 0.55:
            msg = random_message(r, mav2, mav2.MAVLink_set_position_target_local_ned_message)
            msg.target_system, msg.target_component = ts, tc
            k = r.randrange(5)
            if k == 0:  # a position ignored: only positions are flown
                msg.type_mask |= r.choice([1, 2, 4, 3, 7])
                return self.pack(msg)
            msg.type_mask &= ~7
            msg.coordinate_frame = r.choice(LOCAL_FRAMES)
            if k == 1:
                msg.coordinate_frame = r.choice([0, 2, 3, 4, 5, 6, 10, 11, 12, 13, 20, 21, 255])
            elif k == 2:
                msg.z = r.choice([NAN, INF, -INF])
            elif k == 3:  # not in the body frames, where a rotation could make both NaN
                msg.coordinate_frame = r.choice([1, 7])
                msg.x, msg.y = r.choice([(INF, 0.0), (-INF, 1.0), (NAN, 1.0), (2.0, NAN),
                                         (0.0, INF)])
            else:  # below the pool floor
                msg.z = r.choice([1e6, 1e30, F32_MAX])
            return self.pack(msg)
        msg = random_message(r, mav2, mav2.MAVLink_set_position_target_global_int_message)
        msg.target_system, msg.target_component = ts, tc
        if r.random() < 0.25:
            msg.type_mask |= r.choice([1, 2, 4, 7])
        else:
            msg.type_mask &= ~7
            frame, x, y, z = self.bad_global_int()
            if x == INT32_MAX or y == INT32_MAX:  # no "not given" here: out of range instead
                x, y, z = HOME_E7[0], -(2**31), HEIGHT_M
            msg.coordinate_frame, msg.lat_int, msg.lon_int, msg.alt = frame, x, y, z
        return self.pack(msg)

    def guided_item_invalid(self) -> bytes:
        """MISSION_ITEM(_INT) current = 2 (a GUIDED target) that must be refused."""
        r = self.rng
        ts, tc = self.us()
        p = [self.any_float() for _ in range(4)]
        cmd = r.choice([16, 0, r.getrandbits(16)])
        if r.random() < 0.5:
            frame, x, y, z = self.bad_global_int()
            if x == INT32_MAX or y == INT32_MAX:
                x = INT32_MAX  # 214.7 deg here
            msg = mav2.MAVLink_mission_item_int_message(ts, tc, r.getrandbits(16), frame, cmd,
                                                        2, r.getrandbits(8), *p, x, y, z, 0)
        else:
            lat, lon, alt = self.bad_global_deg()
            frame = r.choice(GOOD_FRAMES + BAD_FRAMES[:3])
            msg = mav2.MAVLink_mission_item_message(ts, tc, r.getrandbits(16), frame, cmd, 2,
                                                    r.getrandbits(8), *p, lat, lon, alt, 0)
        return self.pack(msg)

    def param_invalid(self) -> bytes:
        r = self.rng
        name = r.choice(sorted(DECLS))
        d = DECLS[name]
        span = d.max - d.min
        values = [NAN, INF, -INF, d.max + span + 1.0, d.min - span - 1.0, 1e30, -1e30,
                  F32_MAX, -F32_MAX]
        if d.is_int:
            values += [d.min + 0.5, d.max - 0.5]
        raw = name.encode()
        if len(raw) < 15 and r.random() < 0.2:
            raw += b"\0" + r.randbytes(15 - len(raw))  # garbage after the NUL
        ts, tc = self.us()
        return self.pack(mav2.MAVLink_param_set_message(ts, tc, raw, r.choice(values),
                                                        r.randint(0, 10)))

    def garbage_name(self) -> bytes:
        """A param_id that names no parameter (in any case)."""
        r = self.rng
        letters = b"ABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789"
        while True:
            real = r.choice(sorted(DECLS)).encode()
            raw = r.choice([r.randbytes(r.randint(0, 16)),
                            bytes(r.choice(letters) for _ in range(r.randint(1, 16))),
                            real[:-1], b"X" + real, real + b"_", b"\0" + real,
                            bytes([0xFF]) * 16, b" " * 16])[:16]
            head = raw.split(b"\0", 1)[0]
            if not (head.isascii() and head.decode().strip().upper() in UPPER_NAMES):
                return raw

    def param_garbage(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        return self.pack(mav2.MAVLink_param_set_message(
            ts, tc, self.garbage_name(), r.choice([1.0, 0.5, 0.0, self.any_float()]),
            r.randint(0, 10)))

    def param_reads(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        if r.random() < 0.2:
            return self.pack(mav2.MAVLink_param_request_list_message(ts, tc))
        name = r.choice([self.garbage_name(), r.choice(sorted(DECLS)).encode(), b""])
        index = r.choice([-1, -2, 0, 5, N_PARAMS - 1, N_PARAMS, 32767, -32768,
                          r.randint(-32768, 32767)])
        return self.pack(mav2.MAVLink_param_request_read_message(ts, tc, name, index))

    def count_huge(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        count = r.choice([65535, msn.MAX_ITEMS + 1, r.randint(msn.MAX_ITEMS + 1, 65535)])
        return self.pack(mav2.MAVLink_mission_count_message(ts, tc, count, 0))

    def count_other_types(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        return self.pack(mav2.MAVLink_mission_count_message(
            ts, tc, r.choice([0, 1, 5, 65535, r.getrandbits(16)]),
            r.choice([1, 2, 255, r.randint(3, 254)])), v1=False)  # v1 would make it type 0

    def out_of_sequence(self) -> bytes | list[bytes]:
        """An upload begun (MISSION_COUNT 2..10), then valid items that are never the one it
        waits on (seq 0); left hanging, to time out."""
        r = self.rng
        ts, tc = self.us()
        n = r.randint(2, 10)
        frames = [self.pack(mav2.MAVLink_mission_count_message(ts, tc, n, 0))]
        for _ in range(r.randint(1, 5)):
            seq = r.choice([r.randint(1, n - 1), n, r.randint(n, 65535), 65535])
            frames.append(self.good_item(ts, tc, seq))
        return b"".join(frames) if r.random() < 0.5 else frames

    def upload_invalid(self) -> bytes | list[bytes]:
        """A whole upload in order, one of its items invalid: refused, the mission kept."""
        r = self.rng
        ts, tc = self.us()
        n = r.randint(1, 4)
        bad = r.randrange(n)
        frames = [self.pack(mav2.MAVLink_mission_count_message(ts, tc, n, 0))]
        frames += [self.bad_item(ts, tc, s) if s == bad else self.good_item(ts, tc, s)
                   for s in range(n)]
        return b"".join(frames) if r.random() < 0.5 else frames

    def mission_misc(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        k = r.randrange(6)
        if k == 0:  # not the mission: nothing to clear (v1 would make it the mission)
            return self.pack(mav2.MAVLink_mission_clear_all_message(
                ts, tc, r.choice([1, 2, r.randint(3, 254)])), v1=False)
        if k == 1:  # the mission has items 0..2
            return self.pack(mav2.MAVLink_mission_set_current_message(
                ts, tc, r.choice([3, 4, 1000, 65535, r.randint(3, 65535)])))
        if k == 2:
            return self.pack(mav2.MAVLink_mission_request_list_message(
                ts, tc, r.choice([0, 1, 2, 255, r.getrandbits(8)])))
        if k == 3:
            cls = r.choice([mav2.MAVLink_mission_request_int_message,
                            mav2.MAVLink_mission_request_message])
            return self.pack(cls(ts, tc, r.choice([0, 2, 3, 65535, r.getrandbits(16)]),
                                 r.choice([0, 1, 2, 255, r.getrandbits(8)])))
        if k == 4:  # a stray item that is invalid by itself
            return self.bad_item(ts, tc, r.choice([0, 1, 2, 3, r.getrandbits(16)]))
        return self.good_item(ts, tc, r.choice([0, 1, 2]), mission_type=r.choice([1, 2]),
                              v1=False)  # a fence or rally item: no upload of those

    def streams_ftp(self) -> bytes:
        r = self.rng
        ts, tc = self.us()
        k = r.randrange(3)
        if k == 0:  # not MAV_DATA_STREAM_ALL: not taken
            return self.pack(mav2.MAVLink_request_data_stream_message(
                ts, tc, r.choice([1, 2, 3, 6, 10, 12, 255, r.randint(1, 255)]),
                r.getrandbits(16), r.getrandbits(8)))
        if k == 1:
            return self.pack(mav2.MAVLink_file_transfer_protocol_message(
                r.getrandbits(8), ts, tc, list(r.randbytes(251))))
        return self.pack(random_message(r, mav2, mav2.MAVLink_heartbeat_message))

    def others(self) -> bytes:
        """Valid messages that change state, for another system or another component; a
        whole valid mission upload for another system."""
        r = self.rng
        ts = r.randint(2, 255)
        if r.random() < 0.15:
            frames = [self.pack(mav2.MAVLink_mission_count_message(ts, 1, 3, 0), others=True)]
            for s in range(3):
                frames.append(self.pack(mav2.MAVLink_mission_item_int_message(
                    ts, 1, s, 6, 16, 0, 1, 0, 0, 0, NAN, HOME_E7[0] + 500, HOME_E7[1],
                    2.0, 0), others=True))
            return b"".join(frames)
        msg = self.danger(ts, r.randint(0, 255))
        if "target_component" in msg.fieldnames and r.random() < 0.4:
            msg.target_system, msg.target_component = r.choice([1, 0]), r.randint(2, 255)
        return self.pack(msg, others=True)

    def oversize(self) -> bytes:
        r = self.rng
        size = r.randint(1500, 65000)
        k = r.randrange(3)
        if k == 0:
            return r.randbytes(size)
        if k == 1:  # a valid read, then padding of start bytes
            read = self.pack(mav2.MAVLink_param_request_read_message(1, 1, b"HGT_KP", -1))
            return read + bytes([r.choice([0xFD, 0xFE])]) * (size - len(read))
        parts, n = [], 0  # many hostile messages in one datagram
        makers = [self.command_random, self.command_invalid, self.position_invalid,
                  self.param_invalid, self.param_garbage, self.set_mode_invalid, self.others,
                  self.bad_crc, self.flipped, self.random_bytes, self.mavlink2]
        while n < size:
            part = r.choice(makers)()
            parts.append(part)
            n += len(part)
        return b"".join(parts)[:65000]

    # what came back
    def drain(self) -> list[str]:
        """Read every reply that came to this socket; the ones that must not have come."""
        out = []
        while True:
            try:
                data = self.sock.recv(65535)
            except BlockingIOError:
                break
            p = self.parser
            msgs = p.parse_buffer(data) or []
            p.buf, p.buf_index, p.expected_length = bytearray(), 0, mav2.HEADER_LEN_V1 + 2
            for m in msgs:
                t = m.get_type()
                self.replies[t] += 1
                if getattr(m, "target_component", None) == OTHERS_COMP and t in (
                        "COMMAND_ACK", "MISSION_ACK", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                        "MISSION_COUNT", "MISSION_ITEM_INT", "FILE_TRANSFER_PROTOCOL"):
                    out.append(f"a message for another system was answered: {m}")
                if t == "COMMAND_ACK":
                    self.results[mav2.enums["MAV_RESULT"][m.result].name[11:]
                                 if m.result in mav2.enums["MAV_RESULT"] else str(m.result)] += 1
                    if m.result == ACCEPTED and m.command not in READ_ONLY_CMDS:
                        out.append(f"a command that changes state was accepted: {m}")
                if (t == "MISSION_ACK" and m.type == mav2.MAV_MISSION_ACCEPTED
                        and m.mission_type == 0):
                    out.append(f"a mission write (or GUIDED item) was accepted: {m}")
        return out


# ---------------------------------------------------------------- the test

def kernel_drops(port: int) -> int | None:
    """The receive drops of the UDP socket on this local port (/proc/net/udp), if listed."""
    try:
        lines = Path("/proc/net/udp").read_text().splitlines()[1:]
    except OSError:
        return None
    for line in lines:
        f = line.split()
        if f[1].endswith(f":{port:04X}"):
            return int(f[-1])
    return None


def metres(a, b) -> float:
    """The horizontal distance between two GLOBAL_POSITION_INTs (flat Earth)."""
    dn = math.radians((b.lat - a.lat) * 1e-7) * EARTH_RADIUS_M
    de = math.radians((b.lon - a.lon) * 1e-7) * EARTH_RADIUS_M * math.cos(
        math.radians(a.lat * 1e-7))
    return math.hypot(dn, de)


@dataclass
class Baseline:
    """What the legit ground station recorded before the fuzz."""

    hb: object  # HEARTBEAT: armed, mode
    gpi: object  # GLOBAL_POSITION_INT: where it hovers
    mission: list[tuple]  # every field of every item, as downloaded
    params: dict[str, float]  # every parameter
    recorded: dict[str, float]  # the few read between bursts
    progress: set[tuple]  # MISSION_CURRENT


def record(legit: Legit) -> Baseline:
    """Upload a mission of 3 waypoints and read it back; read every parameter; the state."""
    items = mission_of(2, HOME)
    assert legit.gcs.upload(items), "the mission upload was refused"
    mission = legit.mission()
    assert [(k[2], k[1], k[9], k[10], k[11]) for k in mission] == [
        (c, f, x, y, f32(z)) for c, f, x, y, z in items], mission
    params_ = legit.all_params()
    recorded = {n: legit.param(n) for n in RECORDED}
    assert recorded == {n: params_[n] for n in RECORDED}, recorded
    got = legit.questions(RECORDED[0], version=True)
    assert got is not None and not got["refused"], f"no answers before the fuzz: {got}"
    hb, gpi = got["hb"], got["gpi"]
    assert hb.base_mode & ARMED and hb.custom_mode == BY_NAME["GUIDED"].number, hb
    assert abs(gpi.relative_alt / 1000.0 - HEIGHT_M) <= ALT_TOL_M, gpi
    legit.progress.clear()
    legit.pump(1.1)  # MISSION_CURRENT comes with EXTENDED_SYS_STATE at 1 Hz
    progress = set(legit.progress)  # the mission uploaded, not started, not in AUTO
    assert progress == {(0, 3, mav2.MISSION_STATE_NOT_STARTED, 2)}, progress
    legit.texts.clear()
    legit.param_values.clear()
    return Baseline(hb, gpi, mission, params_, recorded, progress)


def answered(base: Baseline, name: str, got: dict) -> list[str]:
    """What is wrong in one round of answers."""
    out = list(got["refused"])
    hb, gpi = got["hb"], got["gpi"]
    if got["param"] != base.recorded[name]:
        out.append(f"{name} reads {got['param']}, was {base.recorded[name]}")
    if hb is not None and (not hb.base_mode & ARMED or hb.custom_mode != base.hb.custom_mode):
        out.append(f"armed or mode changed: {base.hb} -> {hb}")
    if gpi is not None and abs(gpi.relative_alt / 1000.0 - HEIGHT_M) > ALT_TOL_M:
        out.append(f"height {gpi.relative_alt / 1000.0:.2f} m, not {HEIGHT_M} +- {ALT_TOL_M}")
    if gpi is not None and (d := metres(base.gpi, gpi)) > DRIFT_M:
        out.append(f"moved {d:.2f} m from where it hovered (a GUIDED target taken?)")
    return out


def full_check(legit: Legit, base: Baseline) -> list[str]:
    """The mission downloads identical and every recorded parameter reads the same
    (AssertionError from MissionGcs._wait if something is not answered in 6 s)."""
    out = []
    if (items := legit.mission()) != base.mission:
        out.append(f"the mission changed: {base.mission} -> {items}")
    for n, v in base.recorded.items():
        if (now := legit.param(n)) != v:
            out.append(f"{n} reads {now}, was {v}")
    return out


def unsolicited(legit: Legit, base: Baseline) -> list[str]:
    """What the legit ground station was sent unasked that says the state changed: a set
    taken is echoed to every ground station, a new mission or current item shows at once."""
    out = [f"PARAM_VALUE {n} = {v} (was {base.params.get(n)}): a set was taken"
           for n, v in legit.param_values if base.params.get(n) != v]
    out += [f"MISSION_CURRENT {p} (was {base.progress})" for p in legit.progress - base.progress]
    out += [f"STATUSTEXT {t!r}" for t in legit.texts
            if re.match(r"(Mission: \d+ items(, after|$)|Armed|Disarmed|Mode )", t)]
    legit.param_values.clear()
    legit.texts.clear()
    return out


EVENT = re.compile(r"hauv-autopilot: t=([\d.]+) (.*)")  # the commander's messages (cli.StartUp)
REPLIES = ("COMMAND_ACK", "MISSION_ACK", "MISSION_REQUEST_INT", "MISSION_COUNT",
           "MISSION_ITEM_INT", "PARAM_VALUE", "STATUSTEXT", "FILE_TRANSFER_PROTOCOL",
           "AUTOPILOT_VERSION", "AVAILABLE_MODES")


def test_the_gcs_socket_survives_a_seeded_fuzz_in_flight(tmp_path):
    """Thousands of hostile datagrams to hauv-autopilot's GCS port while it flies: the legit
    ground station is answered after every burst, nothing it recorded changes, no handler
    raises, and the process exits cleanly."""
    t0 = time.monotonic()
    rng = random.Random(5150)
    counts: Counter[str] = Counter()
    problems: list[str] = []
    hangs: list[str] = []
    size = bursts = fulls = 0
    alts: list[float] = []
    drifts: list[float] = []
    stopped_early, climb_s, drops, events0 = False, NAN, None, 0
    legit = hostile = None
    flight = Flight(tmp_path)
    try:
        legit = Legit(flight.gcs_port)
        legit.climbed()
        climb_s = time.monotonic() - t0
        base = record(legit)
        events0 = len(EVENT.findall(flight.stderr()))
        hostile = Hostile(rng, flight.gcs_port)
        history: deque[tuple[int, list[tuple[str, bytes]]]] = deque(maxlen=HISTORY)
        clean = 0  # the last burst after which every check passed

        def keep(what: str) -> Path:
            """The last bursts, hex, in a file: the reproducer (a GUIDED target taken shows
            only once the vehicle has moved: it may be some bursts back)."""
            path = tmp_path / f"{what}{len(problems) + len(hangs)}.txt"
            path.write_text(f"# the last {len(history)} bursts; all was well after burst "
                            f"{clean}\n" + "".join(f"burst {i}: {k}: {d.hex()}\n"
                                                   for i, b in history for k, d in b))
            return path

        deadline = time.monotonic() + FUZZ_WALL_S
        while sum(counts.values()) < GCS_HOSTILE and len(hangs) < MAX_HANGS and not problems:
            if time.monotonic() > deadline:
                stopped_early = True
                break
            burst = draw_burst(rng, hostile.pick)
            for kind, data in burst:
                hostile.send(data)
                counts[kind] += 1
                size += len(data)
            bursts += 1
            history.append((bursts, burst))
            name = RECORDED[bursts % len(RECORDED)]
            got = legit.questions(name, version=bursts % 3 == 0)
            if flight.ap.poll() is not None:
                problems.append(f"hauv-autopilot died (exit {flight.ap.returncode}) after "
                                f"burst {bursts}; datagrams in {keep('crash')}")
                break
            found = hostile.drain()
            if got is None:
                kinds = Counter(k for k, _ in burst)
                hangs.append(f"no answer within 3 s after burst {bursts} "
                             f"({', '.join(f'{k} {n}' for k, n in sorted(kinds.items()))}); "
                             f"datagrams in {keep('hang')}")
                continue
            if got["gpi"] is not None:
                alts.append(got["gpi"].relative_alt / 1000.0)
                drifts.append(metres(base.gpi, got["gpi"]))
            found += answered(base, name, got)
            if bursts % FULL_EVERY == 0:
                fulls += 1
                try:
                    found += full_check(legit, base)
                except AssertionError as exc:
                    hangs.append(f"full check after burst {bursts}: {exc}; datagrams in "
                                 f"{keep('hang')}")
                    continue
            found += unsolicited(legit, base)
            if found:
                problems.append(f"after burst {bursts}: " + "; ".join(found[:6])
                                + f"; datagrams in {keep('state')}")
            else:
                clean = bursts
        if flight.ap.poll() is None and not problems:  # at the end: all of it once more
            try:
                problems += full_check(legit, base)
                params1 = legit.all_params()
                problems += [f"at the end {n} = {params1.get(n)}, was {v}"
                             for n, v in base.params.items() if params1.get(n) != v]
            except AssertionError as exc:
                hangs.append(f"the final check: {exc}")
            a0 = legit.attitudes
            legit.heartbeat()
            legit.pump(1.0)
            if legit.attitudes - a0 < 5:
                problems.append(f"ATTITUDE stream: {legit.attitudes - a0} in 1 s (10 Hz)")
            problems += hostile.drain() + unsolicited(legit, base)
        alive = flight.ap.poll() is None
        drops = kernel_drops(flight.gcs_port)
    finally:
        if legit is not None:
            legit.close()
        if hostile is not None:
            hostile.sock.close()
        code = flight.close()
    err, sim_err = flight.stderr(), flight.sim_err_path.read_text()
    failed = re.findall(r"a datagram's handler failed \((.*?)\); dropped", err)
    events = EVENT.findall(err)[events0:]
    final = re.search(r"frames=\d+ gps=\d+ bad_datagrams=\d+ height=\S+ m mode=(\S+) "
                      r"armed=(\d) mission=(\S+)", err)
    sim = re.search(r"hauv-sim: t=([\d.]+) s .* frames=(\d+) resends=(\d+)", sim_err)
    statuses = ", ".join(f"{mav2.enums['MAV_STATE'][s].name[10:]} {n}"
                         for s, n in sorted(legit.statuses.items())) if legit else "?"
    print(f"\ngcs-link fuzz (socket): {sum(counts.values())} datagrams ({size / 1e6:.1f} MB) "
          f"in {bursts} bursts{' (stopped at the wall-time bound)' if stopped_early else ''}, "
          f"each followed by the legit GCS's questions (answered in at most "
          f"{(legit.worst_s if legit else NAN) * 1000:.0f} ms), {fulls} full checks; flying at "
          f"{min(alts, default=NAN):.2f} to {max(alts, default=NAN):.2f} m, within "
          f"{max(drifts, default=NAN):.2f} m of where it hovered; heartbeats {statuses}; "
          f"kernel drops {drops}; hangs {len(hangs)}, state changes {len(problems)}, "
          f"handler errors {len(failed)}, crashes {int(code != 0 or not alive)}, "
          f"{time.monotonic() - t0:.1f} s (climb {climb_s:.1f} s)")
    print("  by kind: " + ", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
    if hostile is not None:
        print("  replies to the hostile socket: " + ", ".join(
            f"{k} {hostile.replies[k]}" for k in REPLIES if hostile.replies[k])
            + "; COMMAND_ACK results: " + ", ".join(
                f"{k} {n}" for k, n in sorted(hostile.results.items())))
    print(f"  hauv-autopilot at exit: {final.group(0) if final else '?'}; hauv-sim "
          f"t={sim.group(1) if sim else '?'} s, frames {sim.group(2) if sim else '?'}, "
          f"resends {sim.group(3) if sim else '?'}")
    problems += [f"handler failed: {f}" for f in failed]
    problems += [f"the commander said during the fuzz: t={t} {text}" for t, text in events]
    if final is None or final.groups() != ("GUIDED", "1", "0/3"):
        problems.append(f"hauv-autopilot's last line: {final.group(0) if final else err[-500:]}")
    for line in hangs + problems:
        print(f"  FAILED: {line}")
    assert code == 0, err[-2000:]
    assert "Traceback" not in err, err[-2000:]
    assert not hangs and not problems, "\n".join(hangs + problems)
