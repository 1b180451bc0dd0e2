"""When the ground-station link's telemetry goes, and how: only on even frames (the odd ones
are the autopilot's slow groups), told to the schedule's trace hook; each stream at its own
phase, at its declared rate, so that no frame carries them all; a frame's messages for one
destination in one datagram (split past BUNDLE_B, never mid-message); the answers to
requests still at once, each on its own."""

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot.link import gcs_link, telemetry
from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from hauv.datagram import DatagramParser
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import frame
from tests.helpers.transport import Recorder

OUTS = [("127.0.0.1", 9), ("127.0.0.1", 10)]
STREAM_KINDS = {  # the message each stream is counted by (its first)
    mid: kind for mid, kind in (
        (mav.MAVLINK_MSG_ID_ATTITUDE, "ATTITUDE"),
        (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, "GLOBAL_POSITION_INT"),
        (mav.MAVLINK_MSG_ID_VFR_HUD, "VFR_HUD"),
        (mav.MAVLINK_MSG_ID_GPS_RAW_INT, "GPS_RAW_INT"),
        (mav.MAVLINK_MSG_ID_SYS_STATUS, "SYS_STATUS"),
        (mav.MAVLINK_MSG_ID_BATTERY_STATUS, "BATTERY_STATUS"),
        (mav.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, "SERVO_OUTPUT_RAW"),
        (mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, "EXTENDED_SYS_STATE"),
        (mav.MAVLINK_MSG_ID_SYSTEM_TIME, "SYSTEM_TIME"),
        (mav.MAVLINK_MSG_ID_HOME_POSITION, "HOME_POSITION"),
        (mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, "GPS_GLOBAL_ORIGIN"),
        (mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, "ESTIMATOR_STATUS"))}


class Bench:
    """An autopilot flown in process on the sim, its GCS link on a recording transport:
    what went out in each frame, datagram by datagram, parsed."""

    def __init__(self) -> None:
        self.ap = Autopilot(load_values())
        self.sim = Simulator(load_config(), seed=5)
        self.sock = Recorder()
        self.link = GcsLink(self.ap, list(OUTS), sock=self.sock)
        self.traced: list[tuple[int, str]] = []
        self.ap.trace = lambda f, group: self.traced.append((f, group))
        self.frames: list[tuple[int, float, list[tuple[bytes, tuple]]]] = []

    def run(self, seconds: float) -> None:
        for _ in range(round(seconds * 400)):
            out = frame(self.sim, self.ap)
            before = len(self.sock.sent)
            self.link.after_tick(out)
            self.frames.append((self.ap.frame, self.ap.state.time_s if self.ap.state else 0.0,
                                self.sock.sent[before:]))

    @staticmethod
    def parsed(data: bytes) -> list:
        parser = DatagramParser(mav.MAVLink(None))
        msgs = parser.messages(data)
        assert msgs is not None and not parser.leftover
        assert all(m.get_type() != "BAD_DATA" for m in msgs)
        return msgs


@pytest.fixture(scope="module")
def flown() -> Bench:
    b = Bench()
    b.run(12.0)
    return b


def test_telemetry_runs_on_even_frames_only_and_is_traced(flown):
    sent_in = {f for f, _, sent in flown.frames if sent}
    assert sent_in and all(f % 2 == 0 for f in sent_in)
    traced = [f for f, group in flown.traced if group == "telemetry"]
    assert traced == [f for f, t, _ in flown.frames if f % 2 == 0 and t > 0.0]  # with a state


def test_each_frame_sends_one_datagram_per_destination_of_whole_messages(flown):
    for f, _, sent in flown.frames:
        if not sent:
            continue
        by_addr: dict[tuple, list[bytes]] = {}
        for data, addr in sent:
            by_addr.setdefault(addr, []).append(data)
        assert set(by_addr) == set(OUTS), f
        assert len({tuple(v) for v in by_addr.values()}) == 1  # the same to each
        (datagrams,) = {tuple(v) for v in by_addr.values()}
        assert len(datagrams) == 1 and len(datagrams[0]) <= gcs_link.BUNDLE_B, f
        flown.parsed(datagrams[0])
    several = [sent for _, _, sent in flown.frames
               if sent and len(flown.parsed(sent[0][0])) > 1]
    assert len(several) > 50  # several messages to a datagram is common, not a corner


def test_streams_keep_their_rates_at_their_own_phases(flown):
    """Over 10 s (after 2 s of boot) each stream sends at its declared rate, every message
    its phase plus whole intervals after the first telemetry frame, and no frame has more
    than a few of the streams."""
    first_s = next(t for f, t, sent in flown.frames if sent)
    times: dict[str, list[float]] = {k: [] for k in STREAM_KINDS.values()}
    per_frame = []
    for _, t, sent in flown.frames:
        if not sent:
            continue
        kinds = {m.get_type() for m in flown.parsed(sent[0][0])} & set(times)
        per_frame.append(len(kinds))
        for kind in kinds:
            times[kind].append(t)
    for mid, kind in STREAM_KINDS.items():
        period = 1.0 / telemetry.STREAMS[mid][0]
        phase = telemetry.Streams().phase_s[mid] % period
        late = [t for t in times[kind] if t >= 2.0]
        assert abs(len(late) - 10.0 / period) <= 1, (kind, len(late))
        for t in times[kind]:
            if kind == "HOME_POSITION" and t == first_s:
                continue  # home as it is, at once (and whenever it moves), besides the stream
            k = (t - first_s - phase) / period
            assert abs(k - round(k)) * period < 0.0051, (kind, t)  # within a telemetry frame
    assert max(per_frame) <= 4 < len(STREAM_KINDS), max(per_frame)


def test_a_bundle_past_bundle_b_is_split_between_messages(monkeypatch):
    """All streams at once (an interval set on each) in datagrams of at most 300 bytes: the
    same messages, in order, as one datagram of them (two flights, alike but for the wall
    clock)."""
    got, full = {}, gcs_link.BUNDLE_B
    for limit in (full, 300):
        monkeypatch.setattr(gcs_link, "BUNDLE_B", limit)
        b = Bench()
        b.run(1.5)
        for mid in telemetry.STREAMS:
            assert b.link.streams.set_interval(mid, 0)
        b.run(2 / 400)  # the even frame among the next two
        (sent,) = [sent for _, _, sent in b.frames[-2:] if sent]
        datagrams = [data for data, addr in sent if addr == OUTS[0]]
        assert all(len(d) <= limit for d in datagrams)
        got[limit] = (len(datagrams), [  # SYSTEM_TIME has the wall clock at the start
            m.get_type() if m.get_type() == "SYSTEM_TIME" else m.get_msgbuf()
            for d in datagrams for m in b.parsed(d)])
    (one, whole), (many, split) = got[full], got[300]
    assert one == 1 and many >= 3 and split == whole
    assert len(whole) >= len(telemetry.STREAMS)


def test_a_request_is_answered_at_once_in_its_own_datagram():
    b = Bench()
    b.run(1.5)
    g = mav.MAVLink(None, 255, 190)
    before = len(b.sock.sent)
    b.link.handle(g.param_request_read_encode(1, 1, b"HGT_KP", -1).pack(g), ("127.0.0.1", 77))
    (data, addr), = b.sock.sent[before:]
    assert addr == ("127.0.0.1", 77)
    (m,) = b.parsed(data)
    assert m.get_type() == "PARAM_VALUE" and m.param_id == "HGT_KP"


def test_a_mode_change_shows_within_a_telemetry_frame():
    b = Bench()
    b.run(1.5)
    st = b.ap.state
    assert b.ap.commander.arm(st).ok
    before = len(b.frames)
    b.run(2 / 400)
    beats = [m for _, _, sent in b.frames[before:] for data, addr in sent if addr == OUTS[0]
             for m in b.parsed(data) if m.get_type() == "HEARTBEAT"]
    assert beats and beats[-1].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED


def test_streams_start_again_on_a_clock_gone_back():
    """A new simulation's clock starts near 0: the streams start again at their phases (they
    do not wait for the new clock to reach the old one's times)."""
    b = Bench()
    b.run(1.5)
    s = b.link.streams
    assert s.due(b.ap, 50.0) and s.due(b.ap, 50.1)
    assert s.due(b.ap, 0.005)  # ATTITUDE's phase is 0: at once on the new clock
    assert s.due(b.ap, 0.105)
