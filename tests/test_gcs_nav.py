"""hauv-gcs names what the estimate uses: `status` says `nav gps`, `nav dvl`, `nav acoustic`,
`nav dvl+acoustic` or `nav dead reckoning` from NAMED_VALUE_INT NAVSRC, the height above the
floor from the autopilot's DISTANCE_SENSOR while it is fresh, and `position not valid` (the
depth from VFR_HUD) when the vehicle sends no position; against an older autopilot, which
sends no NAVSRC and refuses ESTIMATOR_STATUS, `nav ?` at once. A vehicle faked on a loopback
UDP socket; the tlog viewer's summary lists the sources as they changed."""

from __future__ import annotations

import math
import select
import socket
import struct
import threading
import time
from types import SimpleNamespace

import pytest
from pymavlink.dialects.v20 import development as mav

from gcs import actions as act
from gcs import cli as gcs_cli
from gcs import tlogview
from hauv import navsource as ns
from tests.helpers.gcsmain import gcs_main

GPS_OK = mav.MAV_SYS_STATUS_SENSOR_GPS | mav.MAV_SYS_STATUS_PREARM_CHECK


class FakeVehicle:
    """A vehicle answering every datagram with its status block (HEARTBEAT, ATTITUDE, VFR_HUD,
    SYS_STATUS, LOCAL_POSITION_NED while `valid`, DISTANCE_SENSOR down if `floor_cm`, the
    NAMED_VALUE_INTs MEDIUM and WET) on its own clock; REQUEST_MESSAGE ESTIMATOR_STATUS is
    refused as UNSUPPORTED (an older autopilot) while navsrc is None, else answered with
    ESTIMATOR_STATUS and NAVSRC."""

    def __init__(self, navsrc: int | None, valid: bool = True, floor_cm: int | None = None,
                 up_m: float = -1.0) -> None:
        self.navsrc, self.valid, self.floor_cm, self.up_m = navsrc, valid, floor_cm, up_m
        self.asked = 0
        self.t0 = time.monotonic()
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
        ms = round((time.monotonic() - self.t0) * 1000) + 10_000
        send(self.mav.heartbeat_encode(mav.MAV_TYPE_OCTOROTOR, mav.MAV_AUTOPILOT_GENERIC,
                                       mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 0))
        send(self.mav.attitude_encode(ms, 0, 0, 0, 0, 0, 0))
        send(self.mav.vfr_hud_encode(0.0, 0.0, 0, 0, self.up_m, 0.0))
        health = GPS_OK if self.valid else mav.MAV_SYS_STATUS_PREARM_CHECK
        send(self.mav.sys_status_encode(GPS_OK, GPS_OK, health, 0, 16000, 100, -1, 0, 0, 0,
                                        0, 0, 0))
        send(self.mav.named_value_int_encode(ms, b"MEDIUM", 2))
        send(self.mav.named_value_int_encode(ms, b"WET", 255))
        if self.valid:
            send(self.mav.local_position_ned_encode(ms, 2.0, 0.5, -self.up_m, 0, 0, 0))
        if self.floor_cm is not None:
            send(self.mav.distance_sensor_encode(ms, 0, 65534, self.floor_cm,
                                                 mav.MAV_DISTANCE_SENSOR_UNKNOWN, 0,
                                                 mav.MAV_SENSOR_ROTATION_PITCH_270, 255))
        if m.get_type() == "COMMAND_LONG":
            ok = mav.MAV_RESULT_ACCEPTED
            if m.command == mav.MAV_CMD_REQUEST_MESSAGE and \
                    m.param1 == mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS:
                self.asked += 1
                ok = mav.MAV_RESULT_UNSUPPORTED if self.navsrc is None else ok
            send(self.mav.command_ack_encode(m.command, ok))
            if m.command == mav.MAV_CMD_REQUEST_MESSAGE and \
                    m.param1 == mav.MAVLINK_MSG_ID_AVAILABLE_MODES:
                send(self.mav.available_modes_encode(1, 1, 0, 4, 0, b"GUIDED"))
            if ok == mav.MAV_RESULT_ACCEPTED and self.asked and self.navsrc is not None:
                send(self.mav.estimator_status_encode(ms * 1000, 0, 0, 0, 0, 0, 0, 0, 0, 0))
                send(self.mav.named_value_int_encode(ms, ns.NAME.encode(), self.navsrc))
        elif m.get_type() == "PARAM_REQUEST_READ":
            send(self.mav.param_value_encode(b"CA_ROTOR_COUNT", 8.0,
                                             mav.MAV_PARAM_TYPE_REAL32, 1, 0))

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=5.0)
        self.sock.close()


@pytest.fixture
def fake():
    made = []

    def make(*args, **kw) -> FakeVehicle:
        made.append(FakeVehicle(*args, **kw))
        return made[-1]
    yield make
    for f in made:
        f.close()


def status(f: FakeVehicle) -> list[str]:
    r = gcs_main("--connect", f.url, "--timeout", "5", "status")
    assert r.returncode == 0 and r.stderr == "", r.stdout + r.stderr
    return r.stdout.splitlines()


@pytest.mark.parametrize(("bits", "line"), [
    (ns.GPS, "nav gps"), (ns.VELOCITY_AID, "nav dvl"), (ns.POSITION_AID, "nav acoustic"),
    (ns.VELOCITY_AID | ns.POSITION_AID, "nav dvl+acoustic"),
    (ns.DEAD_RECKONING, "nav dead reckoning")])
def test_status_names_the_source_it_is_told(fake, bits, line):
    f = fake(bits)
    lines = status(f)
    assert line in lines, lines
    assert "medium water, depth 1.00 m, N 2.00 E 0.50 m" in lines


def test_status_shows_the_floor_while_the_dvl_sees_it(fake):
    lines = status(fake(ns.VELOCITY_AID, floor_cm=164))
    assert "nav dvl, 1.64 m above the floor" in lines, lines


def test_an_older_autopilot_shows_nav_unknown_at_once(fake):
    f = fake(None)
    t0 = time.monotonic()
    lines = status(f)
    assert "nav ?" in lines and f.asked >= 1, lines
    assert time.monotonic() - t0 < 3.0  # refused at once: not NAV_WAIT_S's waiting


def test_no_position_sent_says_so_with_the_depth(fake):
    lines = status(fake(0, valid=False, up_m=-1.25))
    assert "medium water, depth 1.25 m, position not valid" in lines, lines
    assert "nav none" in lines


def test_a_stale_position_and_floor_are_not_shown_as_now():
    """The vehicle's clock (time_s) 3 s past the last LOCAL_POSITION_NED and DISTANCE_SENSOR:
    the position is not valid any more, the floor not in sight."""
    last = {"HEARTBEAT": SimpleNamespace(custom_mode=4, base_mode=0),
            "LOCAL_POSITION_NED": SimpleNamespace(time_boot_ms=10_000, x=1.0, y=2.0, z=0.8),
            "VFR_HUD": SimpleNamespace(alt=-0.9, groundspeed=0.0, climb=0.0),
            "DISTANCE_SENSOR": SimpleNamespace(time_boot_ms=10_000, min_distance=0,
                                               max_distance=65534, current_distance=120,
                                               orientation=mav.MAV_SENSOR_ROTATION_PITCH_270)}
    v = SimpleNamespace(last=last, named={"MEDIUM": 2, ns.NAME: ns.DEAD_RECKONING}, texts=[],
                        armed=False, mode_name=lambda n: "GUIDED", identity="generic",
                        time_s=10.3, rotor_count=lambda: 8,
                        wait=lambda cond, what, timeout_s: None)
    lines = gcs_cli.status_text(v, 8).splitlines()
    assert "medium water, depth 0.80 m, N 1.00 E 2.00 m" in lines
    assert "nav dead reckoning, 1.20 m above the floor" in lines
    s = act.status(v)
    assert (s.nav, s.floor_m, s.north_m, s.up_m) == ("dead reckoning", 1.2, 1.0, -0.8)
    v.time_s = 13.0
    lines = gcs_cli.status_text(v, 8).splitlines()
    assert "medium water, depth 0.90 m, position not valid" in lines, lines
    assert "nav dead reckoning" in lines
    s = act.status(v)
    assert math.isnan(s.north_m) and s.up_m == -0.9 and s.floor_m is None
    assert act.up_m(v) == -0.9


def test_the_tlog_summary_lists_the_sources_as_they_changed(tmp_path):
    g = mav.MAVLink(None, 1, 1)
    msgs = [g.heartbeat_encode(mav.MAV_TYPE_OCTOROTOR, mav.MAV_AUTOPILOT_GENERIC, 0, 4, 0)]
    for k, bits in enumerate([ns.GPS, ns.GPS, ns.DEAD_RECKONING, ns.VELOCITY_AID,
                              ns.VELOCITY_AID, ns.DEAD_RECKONING]):
        msgs.append(g.named_value_int_encode(1000 * (k + 1), ns.NAME.encode(), bits))
    tlog = tmp_path / "nav.tlog"
    tlog.write_bytes(b"".join(struct.pack(">Q", 1_000_000 * k) + m.pack(g)
                              for k, m in enumerate(msgs)))
    summary = tlogview.summary(tlogview.read(tlog)).splitlines()
    assert "nav: gps (1.0 s) > dead reckoning (3.0 s) > dvl (4.0 s) > dead reckoning (6.0 s)" \
        in summary, summary
