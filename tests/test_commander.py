"""Regression tests from the review of the commander and the links (pure or loopback only)."""

import math
import socket
import threading
import time

from pymavlink.dialects.v20 import common as mav

from autopilot.commander import Commander
from autopilot.link import commands
from autopilot.link.gcs_link import GcsLink
from autopilot.link.sim_link import SimLink, serve
from autopilot.loop import Autopilot, load_values
from autopilot.modes.nav import VehicleState

V = load_values()


def st(t=10.0, n=5.0, e=5.0, h=1.5, climb=0.0) -> VehicleState:
    return VehicleState(t, (n, e), (0.0, 0.0), h, climb, 0.0, 0.0, True, 5.0)


def flying(c: Commander) -> None:
    c.update(st(h=0.23), ready=True)
    assert c.arm(st(h=0.23)).ok and c.takeoff(1.5, st(h=0.23)).ok
    c.update(st(h=0.23), ready=True)
    assert not c.landed


def test_rearming_does_not_fly_to_an_old_target():
    c = Commander(V)
    flying(c)
    assert c.disarm(st(h=0.23), force=True).ok
    assert c.arm(st(h=0.23)).ok
    assert c.update(st(h=0.23), ready=True).height_m is None  # idle: waits for a takeoff


def test_guided_entered_in_flight_holds_where_it_began():
    c = Commander(V)
    flying(c)
    assert c.set_mode("POSHOLD", st()).ok and c.set_mode("GUIDED", st()).ok
    targets = {c.update(st(t=10 + k, h=1.5 - 0.1 * k), ready=True).height_m for k in range(5)}
    assert targets == {1.5}


def test_refused_requests_change_nothing():
    c = Commander(V)
    c.update(st(h=0.23), ready=True)
    assert c.set_mode("POSHOLD", st(h=0.23)).ok
    result, _ = commands.command(c, st(h=0.23), mav.MAV_CMD_NAV_TAKEOFF, [0] * 6 + [1.5])
    assert result == mav.MAV_RESULT_DENIED and c.mode.name == "POSHOLD"  # not armed
    for p0 in (math.nan, math.inf, -1.0, 1e20):
        result, _ = commands.command(c, st(), mav.MAV_CMD_DO_SET_MODE, [p0, 4] + [0] * 5)
        assert result == mav.MAV_RESULT_DENIED and c.mode.name == "POSHOLD"
    assert not c.goto(0.0, 0.0, -1.0, st(n=0.2, e=0.1)).ok  # a dive onto the pad
    assert c.set_mode("LAND", st()).ok
    assert not c.arm(st(h=0.23)).ok and not c.armed  # LAND is not armable


def test_a_handler_that_raises_does_not_end_the_loop():
    a, b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM), socket.socket(socket.AF_INET,
                                                                        socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    seen, stop = [], threading.Event()

    def handler(data, _addr):
        seen.append(data)
        if data == b"boom":
            raise RuntimeError("boom")
        if data == b"stop":
            stop.set()

    th = threading.Thread(target=serve, args=([(a, handler)], stop.is_set))
    th.start()
    for d in (b"boom", b"after", b"stop"):
        b.sendto(d, a.getsockname())
    th.join(timeout=5.0)
    a.close()
    b.close()
    assert not th.is_alive() and seen == [b"boom", b"after", b"stop"]


def test_sensor_frames_with_nan_or_a_time_leap_are_not_flown():
    ap = Autopilot(V)
    link = SimLink(ap, ("127.0.0.1", 0))
    g = mav.MAVLink(None, 1, 1)
    ok = mav.MAVLink_hil_sensor_message(2500, 0, 0, -9.81, 0, 0, 0, 0.2, 0, 0.4, 1010.0, 0, 20,
                                        20, 0x1BFF)
    bad = mav.MAVLink_hil_sensor_message(5000, math.nan, 0, -9.81, 0, 0, 0, 0.2, 0, 0.4,
                                         1010.0, 0, 20, 20, 0x1BFF)
    leap = mav.MAVLink_hil_sensor_message(9_000_000, 0, 0, -9.81, 0, 0, 0, 0.2, 0, 0.4, 1010.0,
                                          0, 20, 20, 0x1BFF)
    for msg in (ok, bad, leap):
        link.handle(msg.pack(g), ("127.0.0.1", 9))
    link.close()
    assert link.stats.frames == 1 and link.stats.bad_datagrams == 2
    assert ap.last_time_s == 0.0025


def test_position_targets_in_offset_and_body_frames():
    c = Commander(V)
    flying(c)
    here = VehicleState(10.0, (5.0, 5.0), (0.0, 0.0), 1.5, 0.0, math.pi / 2, 0.0, True, 5.0)
    g = mav.MAVLink(None, 255, 190)
    msg = g.set_position_target_local_ned_encode(0, 1, 1, mav.MAV_FRAME_BODY_NED, 3576,
                                                 5.0, 0.0, 0.5, 0, 0, 0, 0, 0, 0, 0, 0)
    assert commands.position_target_local(c, here, msg)[0] == mav.MAV_RESULT_ACCEPTED
    n, e, h = c.guided_target  # MAVProxy's `position 5 0 0.5`, heading east: 5 m east, 0.5 down
    assert abs(n - 5.0) < 1e-9 and abs(e - 10.0) < 1e-9 and abs(h - 1.0) < 1e-9
    msg.coordinate_frame = mav.MAV_FRAME_GLOBAL  # not a local frame: refused, target kept
    assert commands.position_target_local(c, here, msg)[0] == mav.MAV_RESULT_DENIED
    assert c.guided_target == (n, e, h)


def test_px4_style_mode_changes_from_mavsdk():
    c = Commander(V)
    flying(c)
    from hauv import mission as m
    c.set_mission(m.validate([m.MissionItem(m.NAV_LOITER_TIME, m.FRAME_MISSION, 1.0)], c.site))
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mav.MAV_MODE_FLAG_SAFETY_ARMED
    for sub, name in ((4, "AUTO"), (3, "GUIDED"), (5, "RTL")):
        result, _ = commands.command(c, st(), mav.MAV_CMD_DO_SET_MODE,
                                     [base, 4, sub, math.nan, math.nan, math.nan, math.nan])
        assert result == mav.MAV_RESULT_ACCEPTED and c.mode.name == name
    # without a sub mode, 4 is ArduCopter's GUIDED (MAVProxy)
    commands.command(c, st(), mav.MAV_CMD_DO_SET_MODE, [base, 4, 0, 0, 0, 0, 0])
    assert c.mode.name == "GUIDED"


def test_a_new_simulation_restarts_the_autopilot_disarmed():
    ap = Autopilot(load_values())
    link = SimLink(ap, ("127.0.0.1", 0))
    gcs = GcsLink(ap, [])
    g = mav.MAVLink(None, 1, 1)

    def frame(t_us):
        return mav.MAVLink_hil_sensor_message(t_us, 0, 0, -9.81, 0, 0, 0, 0.2, 0, 0.4, 1010.0,
                                              0, 20, 20, 0x1BFF).pack(g)
    for k in range(1, 2000):  # 5 s of a first simulation
        link.handle(frame(2500 * k), ("127.0.0.1", 9))
    from hauv import mission as m
    before = ap.commander
    mission = m.validate([m.MissionItem(m.NAV_LOITER_TIME, m.FRAME_MISSION, 1.0)], before.site)
    assert before.set_mission(mission).ok and before.set_mode("POSHOLD", ap.state).ok
    before.armed = True
    said = []
    before.listeners.append(lambda text, _severity: said.append(text))
    link.handle(frame(2500), ("127.0.0.1", 9))  # from zero, with no gap before it
    link.handle(frame(2500), ("127.0.0.1", 9))
    assert ap.commander.armed and ap.last_time_s == 4.9975  # in flight: a spoof, refused
    link.watch(time.monotonic() + 1.0)  # a real restart: the old sim fell silent first
    link.handle(frame(2500), ("127.0.0.1", 9))  # its resend: a new clock
    link.close()
    assert ap.last_time_s == 0.0025 and not ap.commander.armed
    assert "Sim restarted" in said[-1]
    c = ap.commander  # a new one, as at boot, with the mission, listeners and parameters kept
    assert c is not before and c.mission is mission and c.listeners is before.listeners
    assert c.mode.name == "GUIDED" and c.landed and c.runner is None and c.fs_mode is None
    assert c.params is ap.params and c.checks is not None and c.prearm_failures()
    assert ap.params.set("CUT_BAND_M", 0.11)[0] and ap.cut.p.band_m == 0.11  # the new cut
    assert gcs.missions.c is c  # the ground stations' requests reach the new one
    gcs.close()
