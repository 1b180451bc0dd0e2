"""Property-based hostile input (hypothesis, derandomized so that CI is repeatable), on both
links in process: any bytes, and valid messages with any field values, never raise; invalid
ones change nothing; a valid request is still answered afterwards."""

import math
import socket

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as hs
from pymavlink.dialects.v20 import common
from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.link.sim_link import PLAUSIBLE, SimLink
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run
from tests.helpers.gcsclient import exchange

SETTINGS = settings(max_examples=150, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
ANY_FLOAT = hs.floats(allow_nan=True, allow_infinity=True, width=32)


class Sink:
    """A socket stand-in that keeps what was sent."""

    def __init__(self) -> None:
        self.sent: list[bytes] = []

    def sendto(self, data: bytes, _addr) -> int:
        self.sent.append(data)
        return len(data)

    def close(self) -> None:
        pass


def booted() -> tuple[Autopilot, Simulator]:
    ap = Autopilot(load_values())
    sim = Simulator(load_config(), seed=11)
    run(sim, ap, 1.2)
    return ap, sim


AP, _SIM = booted()
LINK = GcsLink(AP, [])
GCS = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
GCS.bind(("127.0.0.1", 0))
G = mav.MAVLink(None, 255, 190)


def still_answers() -> None:
    got = exchange(LINK, GCS, G.param_request_read_encode(1, 1, b"HGT_KP", -1).pack(G))
    assert any(m.get_type() == "PARAM_VALUE" and m.param_id == "HGT_KP" for m in got)


def params_within_bounds() -> None:
    for name, d in LINK.table.decls.items():
        v = LINK.table.value(name)
        assert math.isfinite(v), name
        assert (d.min is None or v >= d.min - 1e-6) and (d.max is None or v <= d.max + 1e-6)


@SETTINGS
@given(hs.binary(max_size=400))
def test_gcs_link_any_bytes(data):
    before = (AP.commander.armed, AP.commander.mode.name, AP.commander.mission)
    LINK.handle(data, ("127.0.0.1", 9))
    assert (AP.commander.armed, AP.commander.mode.name, AP.commander.mission) == before
    still_answers()


@SETTINGS
@given(hs.integers(0, 65535), hs.lists(ANY_FLOAT, min_size=7, max_size=7),
       hs.sampled_from([0, 1, 2]))
def test_gcs_link_any_command_is_acked_once(cmd, p, target_comp):
    c = AP.commander
    if c.armed:  # keep the vehicle on the ground between examples
        c.disarm(AP.state, force=True)
    msg = G.command_long_encode(1, target_comp, cmd, 0, *p)
    got = exchange(LINK, GCS, msg.pack(G))
    acks = [m for m in got if m.get_type() == "COMMAND_ACK"]
    if target_comp == 2:
        assert not acks  # another component's: not ours to answer
    else:
        assert len(acks) == 1 and acks[0].command == cmd
        assert acks[0].result in mav.enums["MAV_RESULT"]
    params_within_bounds()
    still_answers()


@SETTINGS
@given(hs.text(min_size=1, max_size=16).map(lambda s: s.encode("utf-8", "replace")[:16]),
       ANY_FLOAT)
def test_gcs_link_any_param_set_keeps_every_value_valid(name, value):
    LINK.handle(G.param_set_encode(1, 1, name, value, 9).pack(G), ("127.0.0.1", 9))
    params_within_bounds()


def sim_link() -> tuple[SimLink, Sink]:
    sink = Sink()
    return SimLink(Autopilot(load_values()), sock=sink), sink


SIM_LINK, SINK = sim_link()
S = common.MAVLink(None, 1, 51)


def sensor(t_us: int, fields: list[float]):
    return common.MAVLink_hil_sensor_message(t_us, *fields, 1013.25, 0.0, 0.0, 20.0, 0x1FFF)


def a_good_frame_still_ticks() -> None:
    frames = SIM_LINK.stats.frames
    t = int(((SIM_LINK.ap.last_time_s or 0.0) + 0.0025) * 1e6)
    SIM_LINK.handle(sensor(t, [0.0, 0.0, -9.81, 0, 0, 0, 0.2, 0.0, 0.4]).pack(S),
                    ("127.0.0.1", 9))
    assert SIM_LINK.stats.frames == frames + 1 and SINK.sent


@SETTINGS
@given(hs.binary(max_size=400))
def test_sim_link_any_bytes(data):
    SIM_LINK.handle(data, ("127.0.0.1", 9))
    a_good_frame_still_ticks()


@SETTINGS
@given(hs.lists(ANY_FLOAT, min_size=9, max_size=9))
def test_sim_link_sensor_frames_not_finite_or_beyond_full_scale_are_dropped(fields):
    frames = SIM_LINK.stats.frames
    t = int(((SIM_LINK.ap.last_time_s or 0.0) + 0.0025) * 1e6)
    SIM_LINK.handle(sensor(t, fields).pack(S), ("127.0.0.1", 9))
    reading = all(math.isfinite(x) and abs(x) <= bound
                  for x, bound in zip(fields, PLAUSIBLE, strict=True))
    assert SIM_LINK.stats.frames == frames + (1 if reading else 0)
    for data in SINK.sent[-1:]:
        reply = common.MAVLink(None, 255, 1).parse_buffer(data)[0]
        assert all(math.isfinite(x) and 0.0 <= x <= 1.0 for x in reply.controls)
    a_good_frame_still_ticks()
