"""The ground-station link in process, over real loopback sockets: acks, refusals, garbage,
messages for other systems, long STATUSTEXTs in chunks. Then both links as a benchmark runs
them: on transports that are not sockets, each stage's wall time told to a callable."""

import math
import socket
import types

import pytest
from pymavlink.dialects.v20 import common as mav

from autopilot.link import gcs_link, sim_link
from autopilot.link.gcs_link import GcsLink
from autopilot.link.sim_link import SimLink
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run
from tests.helpers.gcsclient import exchange
from tests.helpers.transport import Recorder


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
    lk.statustext("x" * 120)
    parser, got = mav.MAVLink(None, 255, 190), []
    while len(got) < 3:
        got += [m for m in parser.parse_buffer(gcs.recv(65535)) or []
                if m.get_type() == "STATUSTEXT"]
    assert [m.chunk_seq for m in got] == [0, 1, 2] and len({m.id for m in got}) == 1
    assert "".join(m.text for m in got) == "x" * 120


def test_identity_modes_by_name_intervals_and_ftp_nak(link):
    from pymavlink.dialects.v20 import development as dev
    ap, lk, gcs = link
    sim = Simulator(load_config(), seed=3)
    run(sim, ap, 1.2)
    g = dev.MAVLink(None, 255, 190)

    def send(msg):
        return exchange(lk, gcs, msg.pack(g))

    got = send(g.command_long_encode(1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0,
                                     dev.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0))
    ver = next(m for m in got if m.get_type() == "AUTOPILOT_VERSION")
    assert ver.capabilities & dev.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert ver.capabilities & dev.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    got = send(g.command_long_encode(1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0,
                                     dev.MAVLINK_MSG_ID_AVAILABLE_MODES, 0, 0, 0, 0, 0, 0))
    modes = {m.mode_name: m.custom_mode for m in got if m.get_type() == "AVAILABLE_MODES"}
    assert modes["DIVE"] == 33 and modes["CRUISE"] == 31 and len(modes) == 12
    got = send(g.command_long_encode(1, 1, dev.MAV_CMD_REQUEST_MESSAGE, 0, 31998, 0, 0, 0, 0,
                                     0, 0))
    assert acks(got)[0].result == dev.MAV_RESULT_UNSUPPORTED
    # ATTITUDE at 100 Hz instead of 10: count them over one simulated second
    got = send(g.command_long_encode(1, 1, dev.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                     dev.MAVLINK_MSG_ID_ATTITUDE, 10000, 0, 0, 0, 0, 0))
    assert acks(got)[0].result == dev.MAV_RESULT_ACCEPTED
    counted = []
    for _ in range(400):
        run(sim, ap, 1 / 400)
        lk.after_tick(ap.last_output)
    parser = dev.MAVLink(None, 255, 190)
    try:
        while True:
            counted += [m for m in parser.parse_buffer(gcs.recv(65535)) or []
                        if m.get_type() == "ATTITUDE"]
    except TimeoutError:
        pass
    assert 95 <= len(counted) <= 105
    # standard modes, and the mode shown in CURRENT_MODE
    assert send(g.command_long_encode(1, 1, dev.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                      0, 0))
    got = send(g.command_long_encode(1, 1, dev.MAV_CMD_DO_SET_STANDARD_MODE, 0,
                                     dev.MAV_STANDARD_MODE_POSITION_HOLD, 0, 0, 0, 0, 0, 0))
    assert acks(got)[0].result == dev.MAV_RESULT_ACCEPTED and ap.commander.mode.name == "POSHOLD"
    # FTP: a NAK at once, for the request's opcode
    got = send(g.file_transfer_protocol_encode(0, 1, 1, [7, 0, 0, 4] + [0] * 247))
    nak = next(m for m in got if m.get_type() == "FILE_TRANSFER_PROTOCOL")
    assert nak.payload[3] == 129 and nak.payload[5] == 4 and nak.payload[12] == 10


def test_both_links_run_on_transports_and_time_their_stages(monkeypatch):
    sim_out, gcs_out = Recorder(), Recorder()
    ap = Autopilot(load_values())
    sl = SimLink(ap, sock=sim_out)
    lk = GcsLink(ap, [("127.0.0.1", 9)], sock=gcs_out)
    sl.after_tick.append(lk.after_tick)
    g, sim = mav.MAVLink(None, 1, 51), ("127.0.0.1", 4560)

    def frame(k: int) -> bytes:
        return g.hil_sensor_encode(k * 2500, 0.0, 0.0, -9.81, 0.0, 0.0, 0.0, 0.2, 0.0, 0.4,
                                   1013.25, 0.0, 0.0, 20.0, 0x1FFF).pack(g)

    class Timed(BaseException):
        """Not an Exception: no handler in the links catches it."""

    def no_clock():
        raise Timed("the clock read without a stage timer")
    for module in (sim_link, gcs_link):  # untimed: not one clock read
        monkeypatch.setattr(module, "time", types.SimpleNamespace(
            monotonic=module.time.monotonic, perf_counter=no_clock))
    sl.handle(frame(1), sim)
    sl.handle(frame(2), sim)  # the telemetry's frame: the second, an even one
    monkeypatch.undo()
    assert len(sim_out.sent) == 2 and gcs_out.sent
    spent: dict[str, list[float]] = {}
    sl.stage_timer = lk.stage_timer = lambda stage, s: spent.setdefault(stage, []).append(s)
    for k in range(3, 13):
        sl.handle(frame(k), sim)
    assert sorted(spent) == ["autopilot decode", "autopilot encode", "telemetry"]
    assert all(len(v) == (5 if stage == "telemetry" else 10) and all(0.0 <= s < 1.0 for s in v)
               for stage, v in spent.items())  # telemetry on every other frame
    assert [to for _, to in sim_out.sent] == [sim] * 12
    reply = mav.MAVLink(None, 255, 1).parse_buffer(sim_out.sent[-1][0])[0]
    assert reply.get_type() == "HIL_ACTUATOR_CONTROLS" and reply.time_usec == 12 * 2500
    assert {to for _, to in gcs_out.sent} == {("127.0.0.1", 9)}
