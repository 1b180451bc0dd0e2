"""A ground station's connection to one vehicle (the first autopilot heard, or system `sysid`;
component 1), over pymavlink: receiving and bounded waits, commands with their acks and
refusal reasons, message requests, the rotor count; modes by name are gcs.flightmodes, the
parameter and mission protocols gcs.parameters and gcs.missions, the link gcs.link. The CLI
(gcs/cli.py) is a thin shell over it.
"""

from __future__ import annotations

import contextlib
import math
import os
import struct
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import development as mav

from gcs.errors import GcsError
from gcs.flightmodes import Modes
from gcs.link import open_link
from gcs.missions import Missions
from gcs.parameters import Param, Parameters
from hauv import mission as msn
from hauv import modes, navsource, signing

COMPID = 1  # the autopilot's component
RESEND_S = 0.5  # a command or request unanswered this long is sent again (MAVSDK's default)
RESEND_MIN_S = 0.1  # ... or, once round trips are measured, after 4 of them, but no sooner
INT32_MAX = 2 ** 31 - 1
SIM_WALL_FACTOR, SIM_WALL_MIN_S = 20.0, 30.0  # a sim-time wait's wall-time bound
ROTOR_COUNT = "CA_ROTOR_COUNT"  # the vehicle's rotors, a read-only parameter (PX4's name)
MAX_ROTORS = 16  # SERVO_OUTPUT_RAW's channels
SERVO_BASE_CHANNELS = 8  # SERVO_OUTPUT_RAW without its extension: a vehicle that says nothing
ROTOR_COUNT_WAIT_S = 1.5  # CA_ROTOR_COUNT unanswered this long: a vehicle without it
NAV_WAIT_S = 1.5  # NAVSRC asked for and not heard this long: a vehicle that sends none
FRESH_S = 2.0  # a position or floor range older than this on the vehicle's clock is stale
UINT16_MAX = 65535


def result_name(result: int) -> str:
    return mav.enums["MAV_RESULT"][result].name if result in mav.enums["MAV_RESULT"] \
        else str(result)


def servo_channels(m) -> int:
    """The highest channel (1 to MAX_ROTORS) of a SERVO_OUTPUT_RAW carrying a non-zero value
    (an unused output is 0: ours past the rotor count); 0 if none does."""
    return max((i for i in range(1, MAX_ROTORS + 1) if getattr(m, f"servo{i}_raw", 0)),
               default=0)


def rotor_count_value(m) -> int | None:
    """A PARAM_VALUE's CA_ROTOR_COUNT as a whole number of rotors (1 to MAX_ROTORS): ours is
    a float; an integer type sent bytewise (PX4's) is read as its bytes. None if neither."""
    n = m.param_value
    if not (math.isfinite(n) and n == int(n) and 1 <= n <= MAX_ROTORS) and m.param_type in (
            mav.MAV_PARAM_TYPE_INT32, mav.MAV_PARAM_TYPE_UINT32, mav.MAV_PARAM_TYPE_INT16,
            mav.MAV_PARAM_TYPE_UINT16, mav.MAV_PARAM_TYPE_INT8, mav.MAV_PARAM_TYPE_UINT8):
        n = struct.unpack("<i", struct.pack("<f", n))[0]
    return int(n) if math.isfinite(n) and n == int(n) and 1 <= n <= MAX_ROTORS else None


def fresh(v, m, within_s: float = FRESH_S) -> bool:
    """Whether message m (with time_boot_ms) is no older than within_s on the vehicle's clock
    (Vehicle.time_s: the newest time_boot_ms heard); True where either is unknown."""
    now, ms = getattr(v, "time_s", None), getattr(m, "time_boot_ms", None)
    return now is None or ms is None or now - ms * 1e-3 <= within_s


def floor_m(v) -> float | None:
    """The height above the floor (m) from the autopilot's fresh DISTANCE_SENSOR pointing
    down (the DVL's, relayed), or None."""
    d = v.last.get("DISTANCE_SENSOR")
    if d is None or d.orientation != mav.MAV_SENSOR_ROTATION_PITCH_270 or not fresh(v, d) \
            or d.current_distance == UINT16_MAX \
            or not d.min_distance <= d.current_distance <= d.max_distance:
        return None
    return d.current_distance * 0.01


class Vehicle:
    """The vehicle at `url` (one of LINKS: udpin:HOST:PORT, a serial device, ...); with a
    signing key (hauv.signing) every message is signed and only signed ones taken."""

    def __init__(self, url: str, timeout_s: float = 10.0, key: bytes | None = None,
                 sysid: int | None = None) -> None:
        self.url, self.timeout_s = url, timeout_s
        # (system, component) of the vehicle: given, or the first autopilot's heartbeat
        self.target: tuple[int, int] | None = None if sysid is None else (sysid, COMPID)
        if key is not None:  # MAVLink 2 from the start: mavutil would otherwise start with 1
            os.environ["MAVLINK20"] = "1"  # and swap in a new, unsigned parser on hearing 2
        self.conn = open_link(url, timeout_s)
        self.conn.mav.robust_parsing = True
        if key is not None:  # the vehicle's unsigned or badly signed messages are counted
            signing.setup(self.conn.mav, key, lambda _mav, _msg_id: False,
                          signing.client_link_id())
        self.last: dict[str, object] = {}
        self.texts: list[str] = []  # every STATUSTEXT, in order
        self.listeners: list[Callable[[object], None]] = []
        self._chunks: dict[int, dict[int, str]] = {}
        self._hb_due = 0.0
        self.named: dict[str, int] = {}  # the latest NAMED_VALUE_INT by name (MEDIUM, ...)
        self.time_s: float | None = None  # the vehicle's clock (time_boot_ms), s
        self._heard: tuple[int, int] | None = None  # an autopilot heard before its heartbeat
        self.heard_at = time.monotonic()  # when the vehicle last sent anything (monotonic s)
        self._rtt_s: float | None = None  # smoothed round trip of requests answered at once
        self.sim_time = False  # True: wait() timeouts count the vehicle's clock (a SITL's)
        self._rotors: int | None = None  # rotor_count(), once known
        self.parameters = Parameters(self, RESEND_MIN_S)
        self.missions = Missions(self)
        self.flight_modes = Modes(self, RESEND_S)

    def close(self) -> None:
        self.conn.close()

    # receiving
    def pump(self, seconds: float, first: bool = False) -> None:
        """Take in what arrives within `seconds` (at least one read); first: return after
        the first message from the vehicle."""
        end = time.monotonic() + seconds
        while True:
            if time.monotonic() >= self._hb_due:  # a ground station's 1 Hz heartbeat: the
                self._hb_due = time.monotonic() + 1.0  # vehicle's GCS failsafe counts on it
                self.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID,
                                             0, 0, 0)
            m = self.conn.recv_match(blocking=True, timeout=max(0.0, min(
                end, self._hb_due) - time.monotonic()))
            if m is not None and self.target is None and m.get_type() == "HEARTBEAT" and \
                    m.autopilot != mav.MAV_AUTOPILOT_INVALID and m.type != mav.MAV_TYPE_GCS:
                self.target = (m.get_srcSystem(), m.get_srcComponent())
            elif m is not None and self._heard is None and m.get_srcComponent() == COMPID \
                    and m.get_type() not in ("HEARTBEAT", "BAD_DATA"):
                self._heard = (m.get_srcSystem(), m.get_srcComponent())
            if m is not None and m.get_type() != "BAD_DATA" and (
                    m.get_srcSystem(), m.get_srcComponent()) == self.target:
                kind = m.get_type()
                self.last[kind] = m
                self.heard_at = time.monotonic()
                boot_ms = getattr(m, "time_boot_ms", None)
                if boot_ms is not None:
                    self.time_s = boot_ms * 1e-3
                if kind == "STATUSTEXT":
                    self._statustext(m)
                elif kind == "NAMED_VALUE_INT":
                    self.named[m.name] = m.value
                for fn in self.listeners:
                    fn(m)
                if first:
                    return
            if time.monotonic() >= end:
                return

    def _statustext(self, m) -> None:
        """A STATUSTEXT, its chunks (MAVLink 2: one id, up to 50 bytes each) joined."""
        if not m.id:
            self.texts.append(m.text)
            return
        parts = self._chunks.setdefault(m.id, {})
        parts[m.chunk_seq] = m.text
        if len(m.text.encode()) < 50:  # the last chunk is short (or empty)
            self.texts.append("".join(parts[k] for k in sorted(parts)))
            del self._chunks[m.id]

    def wait(self, cond: Callable[[], bool], what: str, timeout_s: float | None = None,
             each: Callable[[], None] | None = None, every_s: float | None = None) -> None:
        """Pump until cond() holds; `each` is called at once and every `every_s` (a resend;
        None: resend_s, from the round trips of earlier requests answered without a resend).
        GcsError (exit 3) naming `what` on a timeout: of wall time, or with `sim_time` of the
        vehicle's clock once it is known (then wall time bounds it at SIM_WALL_FACTOR times
        that, at least SIM_WALL_MIN_S, in case the vehicle's clock stops)."""
        limit = self.timeout_s if timeout_s is None else timeout_s
        start = time.monotonic()
        end = start + limit
        sim_end = None
        if self.sim_time and self.time_s is not None:
            sim_end = self.time_s + limit
            end = start + max(SIM_WALL_MIN_S, SIM_WALL_FACTOR * limit)
        next_each = 0.0
        sends, first_sent = 0, start
        while True:
            now = time.monotonic()
            if each is not None and now >= next_each:
                each()
                sends += 1
                first_sent = now if sends == 1 else first_sent
                next_each = now + (self.resend_s if every_s is None else every_s)
            try:
                if cond():
                    if every_s is None and sends == 1:  # Karn: only unambiguous samples
                        self.round_trip(time.monotonic() - first_sent)
                    return
            except (KeyError, AttributeError, IndexError):
                pass
            if now >= end or (sim_end is not None and self.time_s >= sim_end):
                clock = "" if sim_end is None else (
                    f" ({limit:g} s of sim time)" if now < end else
                    f" (the vehicle's clock stopped: {limit:g} s of sim time not reached in "
                    f"{now - start:.0f} s)")
                s = self.conn.mav.signing
                hint = (f" ({s.reject_count} messages refused: unsigned or another key; check "
                        "--signing-key)" if s.secret_key is not None and s.reject_count else "")
                raise GcsError(f"timed out waiting for {what} on {self.url}{clock}{hint}", 3)
            self.pump(0.05, first=True)

    @property
    def resend_s(self) -> float:
        """How long a request waits for its answer before it is sent again (s): RESEND_S
        until round trips are measured, then 4 of them within RESEND_MIN_S..RESEND_S."""
        if self._rtt_s is None:
            return RESEND_S
        return min(RESEND_S, max(RESEND_MIN_S, 4.0 * self._rtt_s))

    def round_trip(self, sample_s: float) -> None:
        """Take one unambiguous round trip (s) into the smoothed one resend_s follows."""
        rtt = self._rtt_s
        self._rtt_s = sample_s if rtt is None else 0.875 * rtt + 0.125 * sample_s

    def connect(self) -> None:
        """Wait for the vehicle's heartbeat; from then on it knows where to answer. Once
        anything has come from it (or, before a system is known, from any autopilot), the
        heartbeat is asked for rather than waited for: up to a second sooner."""
        asked, acked = [0], [0]

        def hello() -> None:
            self.conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            to = self.target if self.last else self._heard if self.target is None else None
            if to is not None:
                self.conn.mav.command_long_send(*to, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                mav.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0)
                asked[0] += 1

        def take(m) -> None:
            if m.get_type() == "COMMAND_ACK" and m.command == mav.MAV_CMD_REQUEST_MESSAGE:
                acked[0] += 1
        who = "a vehicle" if self.target is None else f"system {self.target[0]}"
        self.listeners.append(take)
        try:
            self.wait(lambda: "HEARTBEAT" in self.last, f"a heartbeat from {who}", each=hello,
                      every_s=0.05)
            # their acks follow the heartbeat: taken here, so that none is taken for the ack
            # of a later REQUEST_MESSAGE (an ack names the command, not the message asked for)
            with contextlib.suppress(GcsError):
                self.wait(lambda: acked[0] >= asked[0], "the acks of the heartbeat requests",
                          timeout_s=self.resend_s)
        finally:
            self.listeners.remove(take)
        self.last.pop("COMMAND_ACK", None)

    @property
    def ids(self) -> tuple[int, int]:
        """The vehicle's (system, component); GcsError before any autopilot was heard."""
        if self.target is None:
            raise GcsError(f"no vehicle heard yet on {self.url}", 3)
        return self.target

    @property
    def armed(self) -> bool:
        return bool(self.last["HEARTBEAT"].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)

    @property
    def identity(self) -> str:
        """What the vehicle presents itself as (hauv.modes: generic or px4), by its
        HEARTBEAT's autopilot."""
        return modes.wire_identity(self.last["HEARTBEAT"].autopilot)

    # commands
    def command(self, cmd: int, *params: float, allowed: tuple[int, ...] = ()) -> int:
        """COMMAND_LONG (resent until acked); GcsError with the MAV_RESULT's name and the
        vehicle's STATUSTEXT reason unless ACCEPTED (or in `allowed`)."""
        p = [*params, *([0.0] * (7 - len(params)))]
        return self._acked(cmd, lambda: self.conn.mav.command_long_send(*self.ids, cmd, 0, *p),
                           allowed)

    def command_int(self, cmd: int, frame: int, p1: float, p2: float, p3: float, p4: float,
                    x: int, y: int, z: float) -> int:
        return self._acked(cmd, lambda: self.conn.mav.command_int_send(
            *self.ids, frame, cmd, 0, 0, p1, p2, p3, p4, x, y, z), ())

    def _acked(self, cmd: int, send: Callable[[], None], allowed: tuple[int, ...]) -> int:
        self.last.pop("COMMAND_ACK", None)
        seen = len(self.texts)
        name = mav.enums["MAV_CMD"][cmd].name if cmd in mav.enums["MAV_CMD"] else str(cmd)
        self.wait(lambda: self.last["COMMAND_ACK"].command == cmd, f"the ack of {name}",
                  each=send)
        result = self.last["COMMAND_ACK"].result
        if result != mav.MAV_RESULT_ACCEPTED and result not in allowed:
            self.pump(0.1)  # the reason follows the ack
            why = self.texts[seen:]
            raise GcsError(f"{name}: {result_name(result)}" + (f": {why[-1]}" if why else ""))
        return result

    # modes (gcs.flightmodes)
    def modes(self) -> dict[str, int]:
        """Mode name -> custom_mode, from AVAILABLE_MODES (asked for once)."""
        return self.flight_modes.listed()

    def mode_name(self, number: int) -> str:
        """The mode of a custom_mode: ours under PX4's identity, else the vehicle's name."""
        return self.flight_modes.name(number)

    def listed_name(self, number: int) -> str:
        """The vehicle's AVAILABLE_MODES name of a custom_mode (PX4's, under px4)."""
        return self.flight_modes.listed_name(number)

    def set_mode(self, mode: str | int) -> str:
        """Switch to a mode by name or custom_mode number; returns its name (gcs.flightmodes)."""
        return self.flight_modes.set(mode)

    # the vehicle's rotors
    def rotor_count(self) -> int:
        """How many rotors the vehicle has (motors 1 to n), read once per connection: its
        CA_ROTOR_COUNT; a vehicle without it (another autopilot's: unanswered within
        ROTOR_COUNT_WAIT_S, or refused) counts by the highest SERVO_OUTPUT_RAW channel it
        drives, and one that shows neither as the base SERVO_OUTPUT_RAW's 8 channels. Never an
        error."""
        if self._rotors is None:
            self._rotors = self._read_rotor_count()
        return self._rotors

    def _read_rotor_count(self) -> int:
        got: list[int | None] = []
        seen = len(self.texts)

        def take(m) -> None:
            kind = m.get_type()
            if kind == "PARAM_VALUE" and m.param_id == ROTOR_COUNT:
                got.append(rotor_count_value(m))
            elif kind == "PARAM_ERROR" and m.param_id == ROTOR_COUNT:
                got.append(None)

        wait_s = min(self.timeout_s, ROTOR_COUNT_WAIT_S)
        self.listeners.append(take)
        try:
            self.wait(lambda: bool(got) or f"Param: no {ROTOR_COUNT}" in self.texts[seen:],
                      ROTOR_COUNT, timeout_s=wait_s,
                      each=lambda: self.conn.mav.param_request_read_send(
                          *self.ids, ROTOR_COUNT.encode(), -1))
        except GcsError:
            pass  # not answered: not a parameter of this vehicle's
        finally:
            self.listeners.remove(take)
        if got and got[0] is not None:
            return got[0]
        with contextlib.suppress(GcsError):  # streamed at a few Hz: one is soon heard
            self.wait(lambda: "SERVO_OUTPUT_RAW" in self.last, "SERVO_OUTPUT_RAW",
                      timeout_s=wait_s)
        servo = self.last.get("SERVO_OUTPUT_RAW")
        return (servo_channels(servo) if servo is not None else 0) or SERVO_BASE_CHANNELS

    # parameters (gcs.parameters) and the mission (gcs.missions)
    def params(self, progress: Callable[[int, int], None] | None = None) -> list[Param]:
        """Every parameter (missing indices asked for again, as MAVProxy does)."""
        return self.parameters.all(progress)

    def param_get(self, name: str) -> float:
        """GcsError (exit 2) if the vehicle says it has no such parameter."""
        return self.parameters.get(name)

    def param_set(self, name: str, value: float) -> float:
        """Set and wait for the echo; GcsError with the vehicle's reason if it was refused."""
        return self.parameters.set(name, value)

    def mission_upload(self, items: list[msn.MissionItem] | tuple[msn.MissionItem, ...],
                       progress: Callable[[int, int], None] | None = None,
                       seq0_current: bool = False) -> None:
        """Upload `items` (seq k the items[k]); GcsError with the vehicle's reason if refused."""
        self.missions.upload(items, progress, seq0_current)

    def mission_download(self) -> list[msn.MissionItem]:
        """The mission as the wire numbers it (a home slot included, if it has one)."""
        return self.missions.download()

    def mission_clear(self) -> None:
        self.missions.clear()

    def request(self, msg_id: int, name: str, timeout_s: float = 3.0):
        """A message asked for with REQUEST_MESSAGE (GcsError if refused), asked again until
        it comes: the ack may arrive and the message itself be lost."""
        self.last.pop(name, None)
        self.command(mav.MAV_CMD_REQUEST_MESSAGE, msg_id)
        self.wait(lambda: name in self.last, name, timeout_s=timeout_s,
                  each=self.again(lambda: self.conn.mav.command_long_send(
                      *self.ids, mav.MAV_CMD_REQUEST_MESSAGE, 0, msg_id, 0, 0, 0, 0, 0, 0)),
                  every_s=self.resend_s)
        return self.last[name]

    @staticmethod
    def again(send: Callable[[], None]) -> Callable[[], None]:
        """A wait's `each` for what an acked command asked for: nothing at once (the command
        was the first ask, and its ack may come before what it asked for), send() on every
        later call, once a resend interval has gone by without it."""
        calls = [0]

        def later() -> None:
            calls[0] += 1
            if calls[0] > 1:
                send()
        return later

    def nav_sources(self, timeout_s: float = NAV_WAIT_S) -> int | None:
        """NAVSRC's bits (hauv.navsource): the latest heard, else asked for with
        REQUEST_MESSAGE ESTIMATOR_STATUS, which brings it; None from a vehicle that sends none
        (an older one of ours refuses the request at once, another may ignore it: timeout_s)."""
        if navsource.NAME in self.named:
            return self.named[navsource.NAME]
        refused = [False]

        def take(m) -> None:
            if m.get_type() == "COMMAND_ACK" and m.command == mav.MAV_CMD_REQUEST_MESSAGE \
                    and m.result != mav.MAV_RESULT_ACCEPTED:
                refused[0] = True
        self.listeners.append(take)
        try:
            with contextlib.suppress(GcsError):
                self.wait(lambda: navsource.NAME in self.named or refused[0], navsource.NAME,
                          timeout_s=timeout_s, each=lambda: self.conn.mav.command_long_send(
                              *self.ids, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                              mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 0, 0, 0, 0, 0, 0),
                          every_s=self.resend_s)
        finally:
            self.listeners.remove(take)
        return self.named.get(navsource.NAME)

    def home(self) -> tuple[float, float, float]:
        """Home (where RTL lands): latitude, longitude (deg) and altitude (m AMSL)."""
        h = self.request(mav.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION")
        return h.latitude * 1e-7, h.longitude * 1e-7, h.altitude * 1e-3

    def origin(self) -> tuple[float, float, float]:
        """The local frame's origin (GPS_GLOBAL_ORIGIN: the launch pad): latitude, longitude
        (deg) and altitude (m AMSL)."""
        o = self.request(mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, "GPS_GLOBAL_ORIGIN")
        return o.latitude * 1e-7, o.longitude * 1e-7, o.altitude * 1e-3
