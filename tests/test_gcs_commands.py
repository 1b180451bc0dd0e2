"""Commands with positions and speeds over the GCS link, in process: DO_REPOSITION (COMMAND_LONG
and COMMAND_INT), SET_POSITION_TARGET_GLOBAL_INT, MAVProxy's GUIDED mission item,
DO_CHANGE_SPEED and RUN_PREARM_CHECKS; each with its refusal."""

import math
import socket

import pytest
from pymavlink.dialects.v20 import development as mav

from autopilot.link.gcs_link import GcsLink
from autopilot.loop import Autopilot, load_values
from hauv import mission as msn
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run
from tests.helpers.gcsclient import exchange, replies


@pytest.fixture
def flying():
    """An autopilot armed in GUIDED after a takeoff to 1.5 m, and a ground station."""
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    ap = Autopilot(load_values())
    lk = GcsLink(ap, [gcs.getsockname()])
    g = mav.MAVLink(None, 255, 190)
    sim = Simulator(load_config(), seed=4)

    def send(msg) -> list:
        return exchange(lk, gcs, msg.pack(g))

    run(sim, ap, 0.05)
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_RUN_PREARM_CHECKS, 0, 0, 0, 0, 0, 0, 0,
                                     0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED
    assert "PreArm: estimator not ready" in texts(got)[0]
    run(sim, ap, 1.2)
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_RUN_PREARM_CHECKS, 0, 0, 0, 0, 0, 0, 0,
                                     0))
    assert texts(got) == ["PreArm: checks passed"]
    send(g.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 1.5))
    assert result(got) == mav.MAV_RESULT_ACCEPTED
    run(sim, ap, 3.0)
    send.sim, send.link, send.gcs = sim, lk, gcs  # type: ignore[attr-defined]
    yield ap, g, send
    lk.close()
    gcs.close()


def result(got) -> int:
    return [m.result for m in got if m.get_type() == "COMMAND_ACK"][-1]


def texts(got) -> list[str]:
    return [m.text for m in got if m.get_type() == "STATUSTEXT"]


def latlon(site, n_m: float, e_m: float) -> tuple[float, float]:
    return msn.from_local(n_m, e_m, site)


def near(target, n, e, h, tol=0.02) -> bool:
    return all(abs(a - b) <= tol for a, b in zip(target, (n, e, h)))


def test_reposition_long_and_int_and_its_refusals(flying):
    ap, g, send = flying
    c, site = ap.commander, ap.commander.site
    lat, lon = latlon(site, 3.0, -2.0)
    # COMMAND_LONG: no frame, altitude AMSL (PX4's reading); float32 degrees are good to
    # about 0.4 m here, which is why COMMAND_INT exists
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_DO_REPOSITION, 0, -1, 0, 0, math.nan,
                                     lat, lon, site.surface_alt_amsl_m + 2.0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED
    assert near(c.guided_target, 3.0, -2.0, 2.0, tol=0.5)
    # COMMAND_INT above home, with a speed; a depth is a negative relative altitude
    lat, lon = latlon(site, 6.0, 1.0)
    got = send(g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                    mav.MAV_CMD_DO_REPOSITION, 0, 0, 0.8, 0, 0, math.nan,
                                    round(lat * 1e7), round(lon * 1e7), -1.0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED and near(c.guided_target, 6.0, 1.0, -1.0)
    assert c.speed_max_m_s == pytest.approx(0.8)
    # out of GUIDED without the change-mode flag: refused, target unchanged
    send(g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0,
                               mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 16, 0, 0, 0, 0, 0))
    assert c.mode.name == "POSHOLD"
    got = send(g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                    mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, math.nan,
                                    round(lat * 1e7), round(lon * 1e7), 1.0))
    assert result(got) == mav.MAV_RESULT_DENIED and "GUIDED" in texts(got)[0]
    # with it: back to GUIDED and off to the target
    got = send(g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                    mav.MAV_CMD_DO_REPOSITION, 0, 0, -1,
                                    mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
                                    round(lat * 1e7), round(lon * 1e7), 1.0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED and c.mode.name == "GUIDED"
    assert near(c.guided_target, 6.0, 1.0, 1.0)
    # refusals: no such frame, below the floor, too far, latitude out of range
    before = c.guided_target
    for frame, x, y, z in ((mav.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, lat, lon, 1.0),
                           (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, lat, lon, -50.0),
                           (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, lat + 1.0, lon, 1.0),
                           (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 95.0, lon, 1.0)):
        got = send(g.command_int_encode(1, 1, frame, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0,
                                        math.nan, round(x * 1e7), round(y * 1e7), z))
        assert result(got) == mav.MAV_RESULT_DENIED and texts(got), (frame, x, z)
    assert c.guided_target == before


def test_global_targets_guided_items_and_speed(flying):
    ap, g, send = flying
    c, site = ap.commander, ap.commander.site
    lat, lon = latlon(site, -4.0, 5.0)
    send(g.set_position_target_global_int_encode(0, 1, 1, mav.MAV_FRAME_GLOBAL_INT, 0b110111111000,
                                                 round(lat * 1e7), round(lon * 1e7),
                                                 site.surface_alt_amsl_m + 1.0,
                                                 0, 0, 0, 0, 0, 0, 0, 0))
    assert near(c.guided_target, -4.0, 5.0, 1.0)
    # MAVProxy's `guided LAT LON ALT`: a MISSION_ITEM_INT with current = 2
    lat, lon = latlon(site, 2.0, 2.0)
    got = send(g.mission_item_int_encode(1, 1, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                         mav.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0,
                                         round(lat * 1e7), round(lon * 1e7), 1.2, 0))
    ack = [m for m in got if m.get_type() == "MISSION_ACK"]
    assert ack[0].type == mav.MAV_MISSION_ACCEPTED and near(c.guided_target, 2.0, 2.0, 1.2)
    assert len(c.mission) == 0  # a target, not an upload
    # DO_CHANGE_SPEED: ground speed taken, -2 back to the default, climb speed refused
    for args, want, speed in (((1, 0.5), mav.MAV_RESULT_ACCEPTED, 0.5),
                              ((1, -1), mav.MAV_RESULT_ACCEPTED, 0.5),
                              ((2, 0.3), mav.MAV_RESULT_DENIED, 0.5),
                              ((1, 99.0), mav.MAV_RESULT_DENIED, 0.5),
                              ((0, -2), mav.MAV_RESULT_ACCEPTED, None)):
        got = send(g.command_long_encode(1, 1, mav.MAV_CMD_DO_CHANGE_SPEED, 0, *args, 0, 0, 0,
                                         0, 0))
        assert result(got) == want and c.speed_max_m_s == speed, args
    # the GUIDED item outside GUIDED: a MISSION_ERROR with the reason
    send(g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0,
                               mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 16, 0, 0, 0, 0, 0))
    got = send(g.mission_item_int_encode(1, 1, 0, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                         mav.MAV_CMD_NAV_WAYPOINT, 2, 0, 0, 0, 0, 0,
                                         round(lat * 1e7), round(lon * 1e7), 1.2, 0))
    ack = [m for m in got if m.get_type() == "MISSION_ACK"]
    assert ack[0].type == mav.MAV_MISSION_ERROR and "GUIDED" in texts(got)[0]


def test_sys_status_prearm_bit_says_whether_it_would_arm():
    from autopilot.link import telemetry
    ap = Autopilot(load_values())
    sim = Simulator(load_config(), seed=5)
    run(sim, ap, 0.05)
    bit = mav.MAV_SYS_STATUS_PREARM_CHECK
    status = telemetry.sys_status(ap)[0]
    assert status.onboard_control_sensors_present & bit
    assert not status.onboard_control_sensors_health & bit  # estimator not ready yet
    run(sim, ap, 1.2)
    assert telemetry.sys_status(ap)[0].onboard_control_sensors_health & bit


def test_requests_before_the_first_sensor_frame():
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", 0))
    lk = GcsLink(Autopilot(load_values()), [])
    g = mav.MAVLink(None, 255, 190)
    try:
        got = exchange(lk, gcs, g.command_long_encode(
            1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_HOME_POSITION, 0, 0, 0, 0,
            0, 0).pack(g))
        assert result(got) == mav.MAV_RESULT_ACCEPTED  # home is known from the start
        assert any(m.get_type() == "HOME_POSITION" for m in got)
        got = exchange(lk, gcs, g.command_long_encode(
            1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_ATTITUDE, 0, 0, 0, 0, 0,
            0).pack(g))
        assert result(got) == mav.MAV_RESULT_TEMPORARILY_REJECTED
        assert texts(got) == ["No sensor data yet"]
    finally:
        lk.close()
        gcs.close()


def test_set_home_moves_only_where_rtl_lands(flying):
    """DO_SET_HOME moves HOME_POSITION (sent at once) and RTL's landing point; the local
    origin (GPS_GLOBAL_ORIGIN, LOCAL_POSITION_NED's frame) stays at the pad; a refusal keeps
    home as it was."""
    ap, g, send = flying
    sim, lk = send.sim, send.link
    c, site = ap.commander, ap.commander.site
    assert c.home_ne_m == (0.0, 0.0)
    assert ap.frame % 2 == 0  # a telemetry frame: the link's after_tick runs in it
    lk.after_tick(None)  # the streams start: HOME_POSITION's time is later (its phase)
    replies(send.gcs)
    lat, lon = latlon(site, 3.0, 0.0)
    got = send(g.command_int_encode(1, 1, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_DO_SET_HOME,
                                    0, 0, 0, 0, 0, math.nan, round(lat * 1e7),
                                    round(lon * 1e7), 123.0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED
    assert c.events[-1].startswith("Home set: N 3.0 E 0.0 m (off the pad"), c.events[-1]
    n, e = c.home_ne_m
    assert abs(n - 3.0) < 0.02 and abs(e) < 0.02
    lk.after_tick(None)  # the tick after: HOME_POSITION goes out unasked
    (h,) = [m for m in replies(send.gcs) if m.get_type() == "HOME_POSITION"]
    assert (h.latitude, h.longitude) == (round(lat * 1e7), round(lon * 1e7))
    assert (h.x, h.y, h.z) == (pytest.approx(n), pytest.approx(e), 0.0)
    assert h.altitude == round(site.surface_alt_amsl_m * 1000)  # the surface's, not 123 m
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                     mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, 0, 0, 0, 0, 0, 0))
    (o,) = [m for m in got if m.get_type() == "GPS_GLOBAL_ORIGIN"]
    assert (o.latitude, o.longitude) == (round(site.home_lat_deg * 1e7),
                                         round(site.home_lon_deg * 1e7))
    # refused, with the reason: param1 neither 0 nor 1, latitude out of range, 11 km away,
    # a local frame
    for frame, p1, x, y in ((mav.MAV_FRAME_GLOBAL_INT, 2, lat, lon),
                            (mav.MAV_FRAME_GLOBAL_INT, 0, 95.0, lon),
                            (mav.MAV_FRAME_GLOBAL_INT, 0, lat + 0.1, lon),
                            (mav.MAV_FRAME_LOCAL_NED, 0, lat, lon)):
        got = send(g.command_int_encode(1, 1, frame, mav.MAV_CMD_DO_SET_HOME, 0, 0, p1, 0, 0,
                                        math.nan, round(x * 1e7), round(y * 1e7), 0.0))
        assert result(got) == mav.MAV_RESULT_DENIED, (frame, p1, x)
        assert texts(got)[0].startswith("Home: "), texts(got)
    assert c.home_ne_m == (n, e)
    # RTL flies to the new home, not the pad; its landing there meets the water and climbs
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0, 0, 0, 0, 0, 0,
                                     0, 0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED and c.mode.name == "RTL"
    said: list[str] = []
    c.listeners.append(lambda text, _sev: said.append(text))
    for _ in range(60):
        run(sim, ap, 0.5)
        if any("missed the pad" in t for t in said):
            break
    assert any("missed the pad" in t for t in said), said
    tn, te = sim.state[0], sim.state[1]
    assert math.hypot(tn - 3.0, te) < 0.6, (tn, te)  # truth: over the new home, GPS-guided
    # DO_SET_HOME param1 1: where the vehicle is now, by its estimate
    got = send(g.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_HOME, 0, 1, 0, 0, 0, 0, 0, 0))
    assert result(got) == mav.MAV_RESULT_ACCEPTED
    assert c.home_ne_m == pytest.approx(ap.state.pos_ne_m)
