"""hauv-gcs's input, with no vehicle: every number of every command checked (finite, in its
range) before anything is sent; links named as --connect takes them (sockets, a serial
device) and the rest refused in one line; mission items numbered one way in `status` and
`log summary`. Nothing here flies: a UDP socket of the test's own stands where a vehicle would
be, and shows that nothing was sent to it."""

from __future__ import annotations

import os
import select
import socket
import struct
import sys
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import development as mav

from gcs import cli as gcs_cli
from gcs import tlogview
from tests.helpers.gcsmain import fails, gcs_main

NON_FINITE = ("nan", "inf", "-inf")

# every numeric argument of every command, X where the number goes; what the refusal says
NUMBERS = [
    (["takeoff", "X"], "takeoff ALT must be"),
    (["takeoff", "1", "--wait", "X"], "--wait must be"),
    (["goto", "X", "0", "1"], "goto N must be"),
    (["goto", "0", "X", "1"], "goto E must be"),
    (["goto", "0", "0", "X"], "goto U must be"),
    (["goto", "--lat", "X", "--lon", "-74.46", "--alt", "1"], "--lat must be"),
    (["goto", "--lat", "40.52", "--lon", "X", "--alt", "1"], "--lon must be"),
    (["goto", "--lat", "40.52", "--lon", "-74.46", "--alt", "X"], "--alt must be"),
    (["goto", "1", "0", "1", "--wait", "X"], "--wait must be"),
    (["dive", "X"], "dive DEPTH must be"),
    (["dive", "1", "--wait", "X"], "--wait must be"),
    (["surface", "--wait", "X"], "--wait must be"),
    (["land", "--wait", "X"], "--wait must be"),
    (["rtl", "--wait", "X"], "--wait must be"),
    (["reboot", "--wait", "X"], "--wait must be"),
    (["mission", "start", "--wait", "X"], "--wait must be"),
    (["mission", "set", "X"], "is not an item number"),
    (["home", "X", "0"], "home N must be"),
    (["home", "0", "X"], "home E must be"),
    (["home", "--lat", "X", "--lon", "-74.46"], "--lat must be"),
    (["home", "--lat", "40.52", "--lon", "X"], "--lon must be"),
    (["watch", "--every", "X"], "--every must be"),
    (["watch", "--seconds", "X"], "--seconds must be"),
    (["--timeout", "X", "status"], "--timeout must be"),
    (["param", "set", "HGT_KP", "X"], "param set VALUE must be"),
    (["mode", "X"], "is not a mode number"),
]

# finite, and out of range
OUT_OF_RANGE = [
    (["watch", "--seconds", "-1"], "--seconds must be a number of seconds, at least 0.05"),
    (["watch", "--seconds", "0.01"], "--seconds must be a number of seconds, at least 0.05"),
    (["watch", "--every", "0"], "--every must be a number of seconds, at least 0.05"),
    (["takeoff", "0"], "takeoff ALT must be metres above the surface, more than 0, not 0"),
    (["takeoff", "-2"], "takeoff ALT must be"),
    (["dive", "-1"], "dive DEPTH must be metres below the surface, more than 0, not -1"),
    (["goto", "--lat", "95", "--lon", "0", "--alt", "1"], "--lat must be degrees of latitude, "
                                                          "-90 to 90, not 95"),
    (["goto", "--lat", "40", "--lon", "-190", "--alt", "1"], "--lon must be"),
    (["home", "--lat", "40", "--lon", "200"], "--lon must be degrees of longitude"),
    (["home", "--lat", "-91", "--lon", "0"], "--lat must be"),
    (["mission", "set", "-1"], "mission set SEQ must be an item's wire seq (0: item 1), 0 to"),
    (["mission", "set", "65536"], "mission set SEQ must be"),
    (["takeoff", "1", "--wait", "0"], "--wait must be a number of seconds, at least 0.05"),
    (["--timeout", "0", "status"], "--timeout must be a number of seconds, at least 0.001"),
    (["--sysid", "0", "status"], "--sysid must be a system id, 1 to 255, not 0"),
    (["--instance", "-1", "status"], "--instance must be an instance number, 0 to 99"),
    (["mode", "4.5"], "mode: 4.5 is not a mode number"),
    (["mode", "-4"], "mode: -4 is not a mode number"),
]


@pytest.fixture
def nowhere():
    """A UDP socket standing where a vehicle would listen (--connect udpout: to it), and a
    function that says whether anything reached it."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)

    def received() -> bytes:
        try:
            return s.recv(65535)
        except BlockingIOError:
            return b""
    yield f"udpout:127.0.0.1:{s.getsockname()[1]}", received
    s.close()


def refused_unsent(nowhere, args: list[str], text: str) -> str:
    """The refusal's line, after checking it is one and nothing was sent."""
    url, received = nowhere
    r = gcs_main("--connect", url, "--timeout", "0.3", *args)
    fails(r, 2, text)
    assert r.stdout == ""
    assert received() == b"", "something was sent before the check"
    return r.stderr


@pytest.mark.parametrize("x", NON_FINITE)
@pytest.mark.parametrize(("args", "text"), NUMBERS, ids=[" ".join(a) for a, _ in NUMBERS])
def test_a_non_finite_number_is_refused_before_anything_is_sent(nowhere, args, text, x):
    """`takeoff nan` armed and flew to the vehicle's default height, saying 'taking off to
    nan m'; -inf was taken for an option by argparse (a usage message, no reason)."""
    said = refused_unsent(nowhere, [x if a == "X" else a for a in args], text)
    assert x in said  # the value itself, named


@pytest.mark.parametrize(("args", "text"), OUT_OF_RANGE, ids=[" ".join(a) for a, _ in OUT_OF_RANGE])
def test_a_number_out_of_its_range_is_refused_before_anything_is_sent(nowhere, args, text):
    """`watch --seconds -1` printed one block and exit 0; docs/gcs.md: S at least 0.05."""
    refused_unsent(nowhere, args, text)


@pytest.mark.parametrize("args", [["goto", "4", "0", "-1e0"], ["goto", "-2.5", ".5", "1"],
                                  ["home", "-5", "2"], ["watch", "--seconds", "0.05"],
                                  ["mission", "set", "0"], ["param", "set", "X", "-1e3"],
                                  ["mode", "4"], ["mode", "guided"], ["takeoff", "1.5", "--wait"],
                                  ["surface", "--wait", "30"]])
def test_numbers_in_range_pass_the_check(args):
    """Negative numbers in any float form are numbers, not options; in range, each goes on
    to connect (and, with nothing there, times out: exit 3)."""
    fails(gcs_main("--connect", "udpin:127.0.0.1:0", "--timeout", "0.05", *args), 3,
          "timed out waiting for a heartbeat")


@pytest.mark.parametrize("url", ["garbage", "", "foo:bar", "udp", "14550", "udpin:14550",
                                 "tcp:127.0.0.1", "udpin:127.0.0.1:x",
                                 "udpin:127.0.0.1:99999", "udpout:127.0.0.1:0",
                                 "/dev/ttyUSB0,fast"])
def test_a_link_that_is_none_is_one_line_naming_the_links(url):
    """'garbage' went to pymavlink's serial link: without pyserial a ModuleNotFoundError
    traceback, with it 'could not open port garbage'."""
    r = gcs_main("--connect", url, "--timeout", "0.3", "status")
    fails(r, 2, f"--connect {url!r}: ")
    if url in ("garbage", "", "foo:bar", "14550"):  # not a link at all: the links named
        assert "udpin:HOST:PORT, udpout:HOST:PORT" in r.stderr and "tcp:HOST:PORT" in \
            r.stderr and "a serial device: /dev/ttyUSB0" in r.stderr, r.stderr


def test_a_serial_device_that_is_not_there_is_one_line():
    fails(gcs_main("--connect", "/dev/hauv-no-such-tty", "status"), 2,
          "cannot open /dev/hauv-no-such-tty: no such device")


@pytest.fixture
def pty():
    """A pseudo-terminal: its controller's fd and the device a serial link opens."""
    controller, device = os.openpty()
    yield controller, os.ttyname(device)
    os.close(device)
    os.close(controller)


def test_a_serial_device_without_pyserial_is_one_line(pty, monkeypatch):
    monkeypatch.setitem(sys.modules, "serial", None)  # as if pyserial were not installed
    _, device = pty
    fails(gcs_main("--connect", device, "status"), 2,
          f"cannot open {device}: a serial link needs pyserial (pip install pyserial)")


@pytest.mark.parametrize("baud", ["", ",115200"])
def test_a_serial_device_is_a_link(pty, baud):
    """A serial device (here a pseudo-terminal) is opened as MAVProxy opens one: the
    ground station's heartbeat goes out on it; nothing answers, so it times out."""
    pytest.importorskip("serial")
    controller, device = pty
    fails(gcs_main("--connect", device + baud, "--timeout", "0.3", "status"), 3,
          f"timed out waiting for a heartbeat from a vehicle on {device}{baud}")
    got = b""
    while select.select([controller], [], [], 0.0)[0]:
        got += os.read(controller, 4096)
    parser = mav.MAVLink(None)
    heard = [m for m in parser.parse_buffer(got) or [] if m.get_type() == "HEARTBEAT"]
    assert heard and heard[0].type == mav.MAV_TYPE_GCS, got[:40]


def test_a_refused_tcp_link_is_one_line_and_nothing_else():
    """pymavlink printed '[Errno 111] Connection refused sleeping' for each try first."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.bind(("127.0.0.1", 0))  # bound, not listening: a connection to it is refused
    try:
        url = f"tcp:127.0.0.1:{s.getsockname()[1]}"
        r = gcs_main("--connect", url, "--timeout", "0.3", "status")
    finally:
        s.close()
    fails(r, 2, f"cannot open {url}: Connection refused")
    assert r.stdout == ""


def test_status_numbers_mission_items_from_1_and_says_when_no_message_was_heard():
    """It said 'mission item 6 of 7' of a mission complete (seq 6 of 7 items), and a
    one-shot status, which hears few STATUSTEXTs, left the last message out unsaid."""
    last = {"HEARTBEAT": SimpleNamespace(custom_mode=4, base_mode=0),
            "MISSION_CURRENT": SimpleNamespace(seq=6, total=7,
                                               mission_state=mav.MISSION_STATE_COMPLETE)}
    v = SimpleNamespace(last=last, named={"WET": 0b10000001}, texts=[], armed=False,
                        mode_name=lambda n: {4: "GUIDED"}[n], identity="generic")
    text = gcs_cli.status_text(v, 8)
    assert "mission: item 7 of 7 (seq 6), complete" in text.splitlines(), text
    assert "wet rotors: 1, 8 (of 8)" in text.splitlines()  # motor numbers from 1, as ArduPilot's
    assert text.splitlines()[-1] == "last message: none heard since connecting"
    v.texts.append("Mission: complete")
    last["MISSION_CURRENT"] = SimpleNamespace(seq=0, total=0,
                                              mission_state=mav.MISSION_STATE_NO_MISSION)
    text = gcs_cli.status_text(v, 8)
    assert text.splitlines()[-2:] == ["mission: none loaded", "last message: Mission: complete"]


def test_log_summary_numbers_mission_items_from_1(tmp_path):
    """`log summary` said 'mission: item 6 of 7, complete' of the last of 7 items."""
    g = mav.MAVLink(None, 1, 1)
    msgs = [g.heartbeat_encode(mav.MAV_TYPE_OCTOROTOR, mav.MAV_AUTOPILOT_GENERIC, 0, 4, 0),
            g.attitude_encode(1000, 0, 0, 0, 0, 0, 0),
            g.local_position_ned_encode(1000, 0, 0, -1, 0, 0, 0),
            g.mission_current_encode(6, 7, mav.MISSION_STATE_COMPLETE)]
    tlog = tmp_path / "made-up.tlog"
    tlog.write_bytes(b"".join(struct.pack(">Q", 1_000_000 * k) + m.pack(g)
                              for k, m in enumerate(msgs)))
    summary = tlogview.summary(tlogview.read(tlog))
    assert "mission: item 7 of 7 (seq 6), complete" in summary.splitlines(), summary
