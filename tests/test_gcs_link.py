"""The ground-station link in process, over real loopback sockets: acks, refusals, garbage,
messages for other systems, long STATUSTEXTs in chunks."""

import math
import socket

import pytest
from pymavlink.dialects.v20 import common as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.simulator import Simulator
from tests.test_closed_loop import run


@pytest.fixture
def link():
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    gcs.settimeout(0.5)
    ap = Autopilot(load_values())
    lk = GcsLink(ap, [gcs.getsockname()])
    yield ap, lk, gcs
    lk.close()
    gcs.close()


def exchange(lk: GcsLink, gcs: socket.socket, data: bytes) -> list:
    """Send data to the link as the GCS would, let it handle it, return what came back."""
    gcs.sendto(data, lk.address)
    got, addr = lk.sock.recvfrom(65535)
    lk.handle(got, addr)
    out, parser = [], mav.MAVLink(None, 255, 190)
    gcs.settimeout(0.05)
    while True:
        try:
            out += parser.parse_buffer(gcs.recv(65535)) or []
        except TimeoutError:
            return out


def acks(msgs) -> list:
    return [m for m in msgs if m.get_type() == "COMMAND_ACK"]


def test_commands_are_acked_refused_with_reasons_and_garbage_is_dropped(link):
    ap, lk, gcs = link
    g = mav.MAVLink(None, 255, 190)
    arm = g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert acks(exchange(lk, gcs, arm.pack(g)))[0].result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    sim = Simulator(load_config(), seed=2)
    run(sim, ap, 1.2)  # boot: the estimator is ready
    for junk in (b"", b"\xfd" * 40, bytes(range(256)), arm.pack(g)[:-3]):
        exchange(lk, gcs, junk)
    assert not ap.commander.armed and lk.bad_datagrams >= 3  # counted, nothing done
    other = g.command_long_encode(2, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert not acks(exchange(lk, gcs, other.pack(g)))  # another system's: not ours to answer
    nan_mode = g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, math.nan, 0, 0, 0,
                                     0, 0)
    reply = acks(exchange(lk, gcs, nan_mode.pack(g)))
    assert reply[0].result == mav.MAV_RESULT_DENIED and ap.commander.mode.name == "GUIDED"
    unknown = g.command_long_encode(1, 1, 31999, 0, *([math.nan] * 7))
    assert acks(exchange(lk, gcs, unknown.pack(g)))[0].result == mav.MAV_RESULT_UNSUPPORTED
    got = exchange(lk, gcs, arm.pack(g))
    assert acks(got)[0].result == mav.MAV_RESULT_ACCEPTED and ap.commander.armed
    beat = [m for m in got if m.get_type() == "HEARTBEAT"]
    assert beat and beat[-1].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED  # shown at once
    cruise = g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0,
                                   mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 31, 0, 0, 0, 0, 0)
    got = exchange(lk, gcs, cruise.pack(g))
    assert acks(got)[0].result == mav.MAV_RESULT_DENIED
    assert any(m.get_type() == "STATUSTEXT" and b"not available in the air"
               in m.text.encode() for m in got)


def test_long_statustext_goes_in_chunks(link):
    _, lk, gcs = link
    lk._statustext("x" * 120)
    parser, got = mav.MAVLink(None, 255, 190), []
    while len(got) < 3:
        got += [m for m in parser.parse_buffer(gcs.recv(65535)) or []
                if m.get_type() == "STATUSTEXT"]
    assert [m.chunk_seq for m in got] == [0, 1, 2] and len({m.id for m in got}) == 1
    assert "".join(m.text for m in got) == "x" * 120
