"""hauv-gcs counts the vehicle's rotors instead of assuming eight: live from its CA_ROTOR_COUNT
(read once per connection; a vehicle without it by the SERVO_OUTPUT_RAW channels it drives,
then 8), and in a tlog from a logged CA_ROTOR_COUNT, else the highest SERVO_OUTPUT_RAW channel
ever driven, else the highest WET flag. Motors are numbered from 1 throughout. Made-up tlogs
and a made-up vehicle on a loopback socket of the test's own: nothing flies."""

from __future__ import annotations

import select
import socket
import struct
import threading
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import development as mav

from gcs import actions as act
from gcs import cli as gcs_cli
from gcs import client, tlogview
from gcs.client import Vehicle

G = mav.MAVLink(None, 1, 1)  # the vehicle's side of a made-up tlog


def servo(n: int, t_us: int = 0, level: int = 1500) -> mav.MAVLink_servo_output_raw_message:
    """SERVO_OUTPUT_RAW as ours sends it for n rotors: servo1..n driven, 0 past them."""
    return G.servo_output_raw_encode(t_us, 0, *([level] * n + [0] * (16 - n)))


def write_tlog(path, msgs) -> None:
    """A tlog (a big-endian microsecond stamp before each packed message): an autopilot's
    heartbeat first, then `msgs` with an ATTITUDE and a position before each."""
    out = [G.heartbeat_encode(mav.MAV_TYPE_OCTOROTOR, mav.MAV_AUTOPILOT_GENERIC, 0, 4, 0)]
    for k, m in enumerate(msgs):
        out += [G.attitude_encode(100 * k, 0, 0, 0, 0, 0, 0),
                G.local_position_ned_encode(100 * k, 0, 0, -1, 0, 0, 0), m]
    path.write_bytes(b"".join(struct.pack(">Q", 1_000_000 + 10_000 * k) + m.pack(G)
                              for k, m in enumerate(out)))


def wet(mask: int, t_ms: int = 0) -> mav.MAVLink_named_value_int_message:
    return G.named_value_int_encode(t_ms, b"WET", mask)


def param(n: float, kind: int = mav.MAV_PARAM_TYPE_REAL32) -> mav.MAVLink_param_value_message:
    return G.param_value_encode(b"CA_ROTOR_COUNT", n, kind, 140, 139)


def bytewise(n: int) -> float:
    """An INT32 parameter's value as PX4 sends it: its bytes in the float field."""
    return struct.unpack("<f", struct.pack("<i", n))[0]


@pytest.fixture
def drawn(monkeypatch):
    """log plot's figure, kept when the plot closes it: the rotors' labels in the command
    panel and the wet panel's ticks."""
    pytest.importorskip("matplotlib")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figs = []
    close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: figs.append(fig) or close(fig))

    def draw(f: tlogview.Flight, png) -> tuple[list[str], list[str]]:
        tlogview.plot(f, png)
        axes = figs[-1].axes
        return ([line.get_label() for line in axes[3].get_lines()],
                [t.get_text() for t in axes[4].get_yticklabels()])
    return draw


@pytest.mark.parametrize("n", [4, 12])
def test_a_tlog_counts_its_rotors_from_the_servo_channels_driven(tmp_path, drawn, n):
    """A flat quad and a twelve-rotor vehicle (servo9..12: MAVLink 2's extension) are plotted
    and summarised with their own rotors, not eight."""
    path = tmp_path / f"{n}.tlog"
    write_tlog(path, [servo(n, 0, 1000), wet(0), servo(n, 1), wet(1 << (n - 1))])
    f = tlogview.read(path)
    assert (f.rotors, f.rotors_from) == (n, "the highest SERVO_OUTPUT_RAW channel driven")
    assert f.rotor[n - 1] == [0.0, 0.5] and f.rotor[n] == [0.0, 0.0]
    assert f"rotors: {n} (from the highest SERVO_OUTPUT_RAW channel driven)" in \
        tlogview.summary(f).splitlines(), tlogview.summary(f)
    labels, ticks = drawn(f, tmp_path / f"{n}.png")
    assert labels == [f"rotor {i}" for i in range(1, n + 1)]
    assert ticks == [str(i) for i in range(1, n + 1)]
    assert (tmp_path / f"{n}.png").stat().st_size > 10_000


def test_a_logged_rotor_count_is_taken_over_the_channels(tmp_path, drawn):
    """CA_ROTOR_COUNT (ours: a float; PX4's INT32 sent bytewise) says how many there are,
    whatever else the mixer drives; a value that is no rotor count is passed over."""
    path = tmp_path / "six.tlog"
    write_tlog(path, [servo(8), param(6.0), param(40.0), servo(8)])
    f = tlogview.read(path)
    assert (f.rotors, f.rotors_from) == (6, "the vehicle's CA_ROTOR_COUNT")
    assert "rotors: 6 (from the vehicle's CA_ROTOR_COUNT)" in tlogview.summary(f)
    labels, ticks = drawn(f, tmp_path / "six.png")
    assert labels == [f"rotor {i}" for i in range(1, 7)] and ticks[-1] == "6"
    write_tlog(path, [servo(4), param(bytewise(6), mav.MAV_PARAM_TYPE_INT32)])
    assert tlogview.read(path).rotors == 6


def test_a_tlog_without_rotor_commands_counts_by_its_wet_flags_or_says_none(tmp_path, drawn):
    path = tmp_path / "wet.tlog"
    write_tlog(path, [wet(0b1), wet(0b1000000001)])  # motors 1 and 10
    f = tlogview.read(path)
    assert f.rotors == 10
    assert "rotors: 10 (from the highest WET flag seen; no rotor count or commands in the " \
           "log)" in tlogview.summary(f)
    assert drawn(f, tmp_path / "wet.png")[1][-1] == "10"
    write_tlog(path, [G.statustext_encode(6, b"nothing of the rotors")])
    f = tlogview.read(path)
    assert f.rotors == 0
    assert "rotors: none shown (no CA_ROTOR_COUNT, SERVO_OUTPUT_RAW or WET)" in \
        tlogview.summary(f)
    assert drawn(f, tmp_path / "none.png") == ([], [])


def test_status_lists_the_wet_rotors_of_the_vehicles_count():
    """A flat quad's status: its four motors, from 1; a stray bit past them is not a rotor."""
    hb = SimpleNamespace(custom_mode=4, base_mode=0)
    v = SimpleNamespace(last={"HEARTBEAT": hb}, named={"WET": 0b110001001}, texts=[],
                        armed=False, mode_name=lambda n: {4: "GUIDED"}[n], identity="generic")
    assert "wet rotors: 1, 4 (of 4)" in gcs_cli.status_text(v, 4).splitlines()
    assert "wet rotors: 1, 4, 8, 9 (of 12)" in gcs_cli.status_text(v, 12).splitlines()
    v.named["WET"] = 0
    assert "wet rotors: none (of 4)" in gcs_cli.status_text(v, 4).splitlines()


def test_the_status_a_test_reads_has_one_wet_flag_per_rotor():
    """hauv_sitl.vehicle.status().wet: motor order, as many as the vehicle has."""
    pos = SimpleNamespace(x=1.0, y=2.0, z=0.5)
    v = SimpleNamespace(last={"HEARTBEAT": SimpleNamespace(custom_mode=4),
                              "LOCAL_POSITION_NED": pos},
                        named={"MEDIUM": 1, "WET": 0b0011}, armed=True,
                        mode_name=lambda n: "GUIDED", rotor_count=lambda: 4,
                        wait=lambda cond, what, timeout_s: None)
    s = act.status(v)
    assert s.wet == (True, True, False, False) and s.medium == "crossing" and s.up_m == -0.5


class FakeVehicle:
    """A vehicle on a loopback UDP socket, answered from a thread: a heartbeat (and, if
    `servo`, a SERVO_OUTPUT_RAW of that many rotors) for every datagram, acks for commands,
    and for a PARAM_REQUEST_READ of CA_ROTOR_COUNT its `count` (None: silence, as another
    autopilot without the name; "refuse": PARAM_ERROR, as ours for a name it has not)."""

    def __init__(self, count: float | str | None, servo: int = 0,
                 kind: int = mav.MAV_PARAM_TYPE_REAL32) -> None:
        self.count, self.servo, self.kind = count, servo, kind
        self.asked = 0  # PARAM_REQUEST_READs of CA_ROTOR_COUNT heard
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.url = f"udpout:127.0.0.1:{self.sock.getsockname()[1]}"
        self.mav = mav.MAVLink(None, 1, 1)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        parser = mav.MAVLink(None)
        while not self.stop.is_set():
            if not select.select([self.sock], [], [], 0.02)[0]:
                continue
            data, addr = self.sock.recvfrom(65535)
            for m in parser.parse_buffer(data) or []:
                self._answer(m, lambda out, to=addr: self.sock.sendto(out.pack(self.mav), to))

    def _answer(self, m, send) -> None:
        send(self.mav.heartbeat_encode(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_GENERIC,
                                       mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 0))
        if self.servo:
            send(self.mav.servo_output_raw_encode(
                0, 0, *([1000] * self.servo + [0] * (16 - self.servo))))
        kind = m.get_type()
        if kind == "COMMAND_LONG":
            send(self.mav.command_ack_encode(m.command, mav.MAV_RESULT_ACCEPTED))
        elif kind == "PARAM_REQUEST_READ" and m.param_id == "CA_ROTOR_COUNT":
            self.asked += 1
            if self.count == "refuse":
                send(self.mav.param_error_encode(255, 190, b"CA_ROTOR_COUNT", -1,
                                                 mav.MAV_PARAM_ERROR_DOES_NOT_EXIST))
            elif self.count is not None:
                send(self.mav.param_value_encode(b"CA_ROTOR_COUNT", self.count, self.kind,
                                                 1, 0))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5.0)
        self.sock.close()


@pytest.fixture
def vehicle(monkeypatch):
    """connect(count, servo, kind): a connected Vehicle on a FakeVehicle; both closed after.
    A name unanswered counts as none after 0.3 s (ROTOR_COUNT_WAIT_S's 1.5 s, shortened)."""
    monkeypatch.setattr(client, "ROTOR_COUNT_WAIT_S", 0.3)
    opened = []

    def connect(count, servo=0, kind=mav.MAV_PARAM_TYPE_REAL32):
        fake = FakeVehicle(count, servo, kind)
        opened.append(fake)
        v = Vehicle(fake.url, timeout_s=5.0)
        opened.append(v)
        v.connect()
        return fake, v
    yield connect
    for x in reversed(opened):
        x.close()


def test_a_live_vehicle_is_asked_its_rotor_count_once(vehicle):
    fake, v = vehicle(4.0, servo=8)  # its count, not the channels its mixer drives
    assert v.rotor_count() == 4 and v.rotor_count() == 4
    assert fake.asked == 1
    fake, v = vehicle(bytewise(12), kind=mav.MAV_PARAM_TYPE_INT32)  # PX4's encoding
    assert v.rotor_count() == 12


@pytest.mark.parametrize(("count", "servo", "want"), [(None, 6, 6), ("refuse", 3, 3),
                                                      (None, 0, 8), (99.0, 0, 8)])
def test_a_vehicle_without_the_count_is_counted_by_its_servo_channels_then_8(
        vehicle, count, servo, want):
    """Another autopilot's (silent about the name), one refusing it, one sending nothing that
    counts: never an error."""
    fake, v = vehicle(count, servo)
    assert v.rotor_count() == want
    assert fake.asked >= 1


@pytest.mark.sitl
def test_a_flat_quad_sitl_shows_four_rotors_in_status_and_in_its_tlog(tmp_path):
    """hauv-sitl --vehicle flatquad on the pad: its CA_ROTOR_COUNT in status, the channels
    its autopilot drives in the tlog."""
    from tests.helpers.gcsmain import gcs_main
    from tests.helpers.sitlproc import Sitl
    s = Sitl(tmp_path / "logs", "--vehicle", "flatquad", speedup=0)
    try:
        r = gcs_main("--connect", f"udpin:127.0.0.1:{s.ports.gcs}", "--timeout", "10", "status")
    finally:
        s.close()
    assert r.returncode == 0, r.stdout + r.stderr
    assert "wet rotors: none (of 4)" in r.stdout.splitlines(), r.stdout
    f = tlogview.read(next((tmp_path / "logs").glob("*.tlog")))
    assert f.rotors == 4 and all(not any(f.rotor[i]) for i in range(4, 16)), f.rotors_from
