"""hauv-gcs's input, with no vehicle: links named as --connect takes them (sockets, a serial
device) and the rest refused in one line. Nothing here flies."""

from __future__ import annotations

import os
import select
import socket
import sys

import pytest
from pymavlink.dialects.v20 import development as mav

from tests.helpers.gcsmain import fails, gcs_main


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
