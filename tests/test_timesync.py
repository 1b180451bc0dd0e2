"""TIMESYNC and SYSTEM_TIME. In process: a request (tc1 0) answered with tc1 the vehicle's time
in ns (never 0, before the first frame too) and ts1 echoed, addressed to the requester where
the dialect has the target fields, a reply to someone else's request (tc1 set) ignored; and
SYSTEM_TIME at 1 Hz on the sim clock, its date the start's wall clock plus the sim clock, with
SET_MESSAGE_INTERVAL and REQUEST_MESSAGE as for the other streams. Then against the running
SITL at real time: the wall-clock round trip of 20 requests from a pymavlink ground station."""

from __future__ import annotations

import statistics
import time

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot.link import gcs_link
from tests.helpers.flight import Flight
from tests.helpers.sitlproc import Sitl
from tests.helpers.udpgcs import Gcs

TS1 = 1_234_567_890_123  # what a ground station puts in ts1: its own clock, ns
ROUND_TRIP_MEDIAN_S = 0.010  # MAVROS drops a sync whose round trip is over 10 ms
SAMPLES = 20


def timesyncs(f: Flight) -> list:
    got = f.of("TIMESYNC")
    f.sent.clear()
    return got


def test_a_request_is_answered_with_our_time_and_its_ts1_a_reply_is_not():
    f = Flight()
    assert f.ap.state is None  # no frame yet: the boot clock, never 0
    f.send(f.g.timesync_encode(0, TS1))
    (before,) = timesyncs(f)
    assert before.tc1 > 0 and before.ts1 == TS1
    f.run(1.5)
    f.send(f.g.timesync_encode(0, -7))  # any int64 is echoed as it came
    (r,) = timesyncs(f)
    assert r.tc1 == round(f.ap.state.time_s * 1e9) > 1_000_000_000 and r.ts1 == -7
    f.send(f.g.timesync_encode(r.tc1, TS1))  # someone's answer (ours echoed back): no reply
    f.send(f.g.timesync_encode(5, 0))
    assert timesyncs(f) == []


def test_the_answer_is_addressed_to_the_requester_where_the_dialect_has_targets(monkeypatch):
    """MAVLink 2's TIMESYNC has target_system and target_component as extensions; this
    pymavlink's may not: the answer fills them when the message class has them."""
    base = mav.MAVLink_timesync_message

    class WithTargets(base):
        fieldnames = [*base.fieldnames, "target_system", "target_component"]

        def __init__(self, tc1, ts1, target_system=0, target_component=0):
            super().__init__(tc1, ts1)
            self.target_system, self.target_component = target_system, target_component

    f = Flight()
    f.run(0.5)
    monkeypatch.setattr(gcs_link.mavlink, "MAVLink_timesync_message", WithTargets)
    f.send(f.g.timesync_encode(0, TS1))
    (r,) = timesyncs(f)
    assert (r.target_system, r.target_component) == (255, 190)
    assert r.ts1 == TS1 and r.tc1 == round(f.ap.state.time_s * 1e9)


def test_system_time_at_1_hz_on_the_sim_clock_dated_from_the_start():
    t0_us = time.time_ns() // 1000
    f = Flight()
    start = f.link.streams.start_unix_us
    assert t0_us <= start <= time.time_ns() // 1000
    f.run(10.0)
    got = f.of("SYSTEM_TIME")
    assert 9 <= len(got) <= 11, len(got)
    ms = [m.time_boot_ms for m in got]
    assert all(990 <= b - a <= 1010 for a, b in zip(ms, ms[1:], strict=False)), ms
    assert all(0 <= m.time_unix_usec - start - m.time_boot_ms * 1000 < 1000 for m in got)
    assert got[0].time_unix_usec > 1_600_000_000_000_000  # a real date (MAVROS checks)

    f.sent.clear()
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                   mav.MAVLINK_MSG_ID_SYSTEM_TIME, 200_000, 0, 0, 0, 0, 0))
    assert f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    f.run(2.0)
    assert 9 <= len(f.of("SYSTEM_TIME")) <= 11  # 5 Hz

    f.sent.clear()
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                   mav.MAVLINK_MSG_ID_SYSTEM_TIME, -1, 0, 0, 0, 0, 0))
    f.run(0.1)  # a set interval sends the next one at once, as for every stream
    f.sent.clear()
    f.run(2.0)
    assert f.of("SYSTEM_TIME") == []  # off
    f.send(f.g.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                   mav.MAVLINK_MSG_ID_SYSTEM_TIME, 0, 0, 0, 0, 0, 0))
    assert f.of("COMMAND_ACK")[-1].result == mav.MAV_RESULT_ACCEPTED
    (asked,) = f.of("SYSTEM_TIME")  # at once, dated as the stream's
    assert asked.time_boot_ms == int(f.ap.state.time_s * 1000)
    assert abs(asked.time_unix_usec - start - round(f.ap.state.time_s * 1e6)) <= 1


@pytest.mark.sitl
def test_timesync_round_trip_against_the_running_sitl(tmp_path):
    s = Sitl(tmp_path / "logs", speedup=1, idle_speedup=0)
    try:
        gcs = Gcs(s.ports.gcs)
        gcs.wait(lambda: "ATTITUDE" in gcs.last, 20, "the streams (frames coming)")
        gcs.wait(lambda: "SYSTEM_TIME" in gcs.last, 3, "SYSTEM_TIME")
        st = gcs.last["SYSTEM_TIME"]
        assert abs(st.time_unix_usec / 1e6 - time.time()) < 5.0  # real time: near the wall's
        rtt_s, tc1 = [], []
        for i in range(SAMPLES):
            ts1 = time.monotonic_ns() + i  # distinct per request
            t0 = time.perf_counter()
            gcs.conn.mav.timesync_send(0, ts1)
            end = t0 + 1.0
            while (left := end - time.perf_counter()) > 0:
                m = gcs.conn.recv_match(type="TIMESYNC", blocking=True, timeout=left)
                if m is not None and m.ts1 == ts1:
                    rtt_s.append(time.perf_counter() - t0)
                    tc1.append(m.tc1)
                    break
                assert m is None or m.tc1 != 0, m  # never a request of its own
            else:
                raise AssertionError(f"no TIMESYNC answer echoing ts1 {ts1} within 1 s")
            time.sleep(0.05)
        ms = sorted(x * 1e3 for x in rtt_s)
        med = statistics.median(ms)
        print(f"TIMESYNC round trip over {SAMPLES} requests (ms): min {ms[0]:.3f} "
              f"median {med:.3f} p90 {ms[int(0.9 * len(ms)) - 1]:.3f} max {ms[-1]:.3f}; "
              f"all: {' '.join(f'{x:.2f}' for x in ms)}")
        assert len(rtt_s) == SAMPLES and med < ROUND_TRIP_MEDIAN_S * 1e3, ms
        assert all(t > 0 for t in tc1) and tc1 == sorted(tc1)  # the sim clock, going on
    finally:
        s.close()
