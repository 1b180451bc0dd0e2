"""The DVL (sim.dvl): its beams against flat and sloped floors, when it locks, the least
squares, the lever arm, its rates, dropouts and latency; ODOMETRY and DISTANCE_SENSOR as the
sim sends them; and its noise stream apart from the other sensors'."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from hauv.frames import rotation
from hauv.hil import DVL_COMPONENT_ID, SIM_SYSTEM_ID, dvl_quality
from sim.dvl import RATE_MODES, Dvl, DvlParams, beam_axes, rate_hz
from sim.dynamics import initial_state
from sim.floor import Floor
from sim.hil import HilCodec
from sim.model import load_config
from sim.simulator import Simulator
from sim.truthlog import DVL_COLUMNS, TruthLog, read
from tests.helpers.simhelpers import CFG, OFF, RATE

FLAT = Floor.flat(3.0)
DOWN = {"dvl_pitch_deg": 0.0}  # looking straight down (the naviator's is pitched 30 deg)
EXACT = {"dvl_noise_m_s": 0.0, "dvl_scale_error": 0.0, "dvl_range_noise_m": 0.0,
         "dvl_dropout_prob": 0.0, "dvl_latency_s": 0.0}


def dvl(floor: Floor = FLAT, seed: int = 0, **kw) -> Dvl:
    return Dvl(DvlParams.from_values({**CFG.values, **DOWN, **kw}), floor, seed)


def state(pos=(5.0, 5.0, 1.0), vel=(0.0, 0.0, 0.0), rate=(0.0, 0.0, 0.0), roll=0.0, pitch=0.0,
          yaw=0.0) -> list[float]:
    s = initial_state(pos, yaw_rad=math.radians(yaw), pitch_rad=math.radians(pitch),
                      roll_rad=math.radians(roll))
    s[3:6], s[10:13] = list(vel), list(rate)
    return s


def sensor_velocity(s: list[float], r_frd: tuple[float, float, float]) -> np.ndarray:
    """The truth the DVL should see: R^T v + omega x r, body FRD."""
    rot = np.array(rotation(*s[6:10])).reshape(3, 3)
    return rot.T @ np.array(s[3:6]) + np.cross(np.array(s[10:13]), np.array(r_frd))


def test_four_beams_in_a_janus_x_at_22_5_degrees():
    beams = beam_axes(22.5)
    assert len(beams) == 4
    for (x, y, z), az in zip(beams, (45, 135, 225, 315), strict=True):
        assert math.isclose(x * x + y * y + z * z, 1.0)
        assert math.degrees(math.acos(z)) == pytest.approx(22.5)  # off the sensor axis
        assert math.degrees(math.atan2(y, x)) % 360 == pytest.approx(az)
    assert sum(b[0] for b in beams) == pytest.approx(0.0, abs=1e-15)  # opposed pairs


def test_level_over_a_flat_floor_every_beam_sees_the_altitude():
    d = dvl(**EXACT)
    z = CFG.values["dvl_z_m"]
    ping, rep = d.ping(0.0, state((5.0, 5.0, 1.0)))
    alt = 3.0 - 1.0 - z
    assert ping.locked and all(ping.good) and rep is not None and rep.beams == 4
    for r in ping.ranges_m:
        assert r == pytest.approx(alt / math.cos(math.radians(22.5)))
    assert ping.altitude_m == pytest.approx(alt) and rep.altitude_m == pytest.approx(alt)


def test_over_a_slope_the_beams_differ_and_meet_the_floor():
    floor = Floor(3.0, 0.0, 0.0, math.tan(math.radians(15.0)), 0.0)  # deeper to the north
    d = dvl(floor, **EXACT)
    s = state((2.0, 0.0, 1.0), yaw=30.0, pitch=5.0)
    ping, rep = d.ping(0.0, s)
    assert ping.locked and rep is not None
    rot = np.array(rotation(*s[6:10])).reshape(3, 3)
    origin = np.array(s[:3]) + rot @ np.array((0.0, 0.0, CFG.values["dvl_z_m"]))
    for r, b in zip(ping.ranges_m, d.beams_frd, strict=True):
        hit = origin + r * (rot @ np.array(b))
        assert hit[2] == pytest.approx(floor.depth_m(hit[0], hit[1]), abs=1e-9)
    assert max(ping.ranges_m) - min(ping.ranges_m) > 0.1  # the forward beams reach further


@pytest.mark.parametrize("depth, locked", [(2.8, True), (2.83, False), (1.0, True)])
def test_no_lock_closer_than_the_least_range(depth, locked):
    """The sensor 0.13 m under the CG: at a CG depth of 2.83 m it is 0.04 m over the floor."""
    ping, rep = dvl(**EXACT).ping(0.0, state((5.0, 5.0, depth)))
    assert ping.locked is locked and (rep is not None) is locked


def test_no_lock_beyond_the_longest_range():
    deep = Floor.flat(60.0)
    assert not dvl(deep, **EXACT).ping(0.0, state((0.0, 0.0, 5.0)))[0].locked  # 54.9 m
    assert dvl(deep, **EXACT).ping(0.0, state((0.0, 0.0, 12.0)))[0].locked  # 47.9 m


def test_no_ping_in_the_air_and_nothing_drawn():
    d = dvl()
    ping, rep = d.ping(0.0, state((5.0, 5.0, -0.5)))
    assert not ping.in_water and not ping.locked and rep is None
    fresh = dvl()
    assert d._rng.random() == fresh._rng.random()  # the stream untouched
    # the sensor wet while the CG is above the surface (0.13 m below it): it pings
    assert dvl().ping(0.0, state((5.0, 5.0, -0.05)))[0].in_water
    # a wave over it: in the water
    assert dvl().ping(0.0, state((5.0, 5.0, -0.5)), eta_m=0.5)[0].in_water


# the mount turned 45 deg: a beam to each side, one fore and one aft
PLUS = {"dvl_yaw_deg": 45.0, **EXACT}


@pytest.mark.parametrize("roll, good", [(0.0, 4), (30.0, 4), (45.0, 3), (60.0, 1)])
def test_tilt_loses_beams_past_the_incidence_limit(roll, good):
    """Rolled, the beams meet the floor further from its normal: past 60 deg they return
    nothing (the right beam at 45 deg of roll, 67.5 deg off vertical; the fore and aft ones
    too at 60, 62.5 deg), and with fewer than three there is no lock."""
    ping, rep = dvl(**PLUS).ping(0.0, state((5.0, 5.0, 1.0), roll=roll))
    assert sum(ping.good) == good
    assert ping.locked is (good >= 3) and (rep is not None) is (good >= 3)
    if rep is not None:
        assert rep.beams == good


@pytest.mark.parametrize("seed", range(6))
def test_least_squares_recovers_the_sensor_velocity_without_noise(seed):
    rng = np.random.default_rng(seed)
    r_frd = (0.05, -0.03, 0.13)
    d = dvl(dvl_x_m=r_frd[0], dvl_y_m=r_frd[1], **EXACT)
    for _ in range(40):
        s = state((rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.5, 2.0)),
                  tuple(rng.uniform(-1.5, 1.5, 3)), tuple(rng.uniform(-1.0, 1.0, 3)),
                  *rng.uniform(-25.0, 25.0, 3))
        ping, rep = d.ping(0.0, s)
        if rep is None:
            continue
        want = sensor_velocity(s, r_frd)
        assert np.allclose(rep.vel_frd_m_s, want, atol=1e-9, rtol=0.0)
        assert np.allclose(rep.true_vel_frd_m_s, want, atol=1e-12, rtol=0.0)


def test_three_beams_solve_exactly_too():
    d = dvl(**PLUS)
    s = state((5.0, 5.0, 1.0), (0.3, -0.2, 0.1), (0.2, -0.1, 0.3), roll=45.0)
    ping, rep = d.ping(0.0, s)
    assert rep is not None and rep.beams == 3
    assert np.allclose(rep.vel_frd_m_s, sensor_velocity(s, (0.0, 0.0, 0.13)), atol=1e-9)


def test_the_lever_arm_adds_omega_cross_r():
    """Turning on the spot at 0.5 rad/s with the DVL 0.2 m forward: it moves 0.1 m/s right."""
    d = dvl(dvl_x_m=0.2, dvl_z_m=0.0, **EXACT)
    _, rep = d.ping(0.0, state((5.0, 5.0, 1.0), rate=(0.0, 0.0, 0.5)))
    assert np.allclose(rep.vel_frd_m_s, (0.0, 0.1, 0.0), atol=1e-12)
    # pitching up at 1 rad/s, 0.13 m below the CG: it swings backwards at 0.13 m/s
    _, rep = dvl(**EXACT).ping(0.0, state((5.0, 5.0, 1.0), rate=(0.0, 1.0, 0.0)))
    assert np.allclose(rep.vel_frd_m_s, (0.13, 0.0, 0.0), atol=1e-12)


def test_a_turned_mount_still_reports_body_axes():
    for mount in ({"dvl_yaw_deg": 45.0}, {"dvl_yaw_deg": 180.0, "dvl_roll_deg": 10.0},
                  {"dvl_pitch_deg": 20.0}):
        d = dvl(**EXACT, **mount)
        s = state((5.0, 5.0, 1.0), (0.4, 0.1, -0.05))
        _, rep = d.ping(0.0, s)
        assert rep is not None, mount
        assert np.allclose(rep.vel_frd_m_s, (0.4, 0.1, -0.05), atol=1e-9), mount


def test_a_mount_pitched_70_degrees_looks_down_in_the_cruise():
    s = state((5.0, 5.0, 1.35), pitch=-70.0)
    assert not dvl(**EXACT).ping(0.0, s)[0].locked  # looking down in the body: no lock
    ping, _ = dvl(dvl_pitch_deg=70.0, **EXACT).ping(0.0, s)
    assert ping.locked and all(ping.good)


def test_scale_error_scales_the_velocity():
    d = dvl(**{**EXACT, "dvl_scale_error": 0.01})
    _, rep = d.ping(0.0, state(vel=(0.3, -0.1, 0.05)))
    assert np.allclose(rep.vel_frd_m_s, (0.303, -0.101, 0.0505), atol=1e-12)


def test_noise_matches_the_stated_covariance_and_figure_of_merit():
    d = dvl(seed=4, dvl_dropout_prob=0.0, dvl_scale_error=0.0)
    s = state(vel=(0.25, 0.0, 0.0))
    err = []
    for _ in range(4000):
        _, rep = d.ping(0.0, s)
        err.append(np.array(rep.vel_frd_m_s) - sensor_velocity(s, (0.0, 0.0, 0.13)))
    err = np.array(err)
    cov = np.array(rep.cov_frd_m2_s2).reshape(3, 3)
    sigma = 0.01  # dvl_noise_m_s
    a = math.radians(22.5)
    horiz, vert = sigma / (math.sqrt(2.0) * math.sin(a)), sigma / (2.0 * math.cos(a))
    assert np.sqrt(np.diag(cov)) == pytest.approx((horiz, horiz, vert), rel=1e-9)
    assert err.std(axis=0) == pytest.approx(np.sqrt(np.diag(cov)), rel=0.05)
    assert abs(err.mean(axis=0)).max() < 5e-4
    assert rep.fom_m_s == pytest.approx(horiz)
    print(f"per-beam 0.01 m/s: velocity std {err.std(axis=0)}, fom {rep.fom_m_s:.4f}, "
          f"quality {dvl_quality(rep.fom_m_s)}")


def test_rate_follows_the_a50s_range_modes():
    assert [rate_hz(a) for a in (0.1, 0.59, 0.6, 2.9, 3.0, 13.9, 14.0, 35.9, 36.0, 49.0)] == [
        15.0, 15.0, 10.0, 10.0, 5.5, 5.5, 7.5, 7.5, 3.0, 3.0]
    assert RATE_MODES[-1][0] == math.inf


@pytest.mark.parametrize("floor_m, cg_m, hz", [(3.0, 2.5, 15.0), (3.0, 1.0, 10.0),
                                                (12.0, 1.0, 5.5), (30.0, 1.0, 7.5),
                                                (45.0, 1.0, 3.0)])
def test_reports_come_at_the_rate_of_the_altitude(floor_m, cg_m, hz):
    d = dvl(Floor.flat(floor_m), **EXACT)
    s = state((5.0, 5.0, cg_m))
    times = [k / RATE for k in range(int(3 * RATE)) if d.step(k / RATE, s) is not None]
    gaps = np.diff(times)
    # pings fall on frames: each gap is the period rounded up to a frame
    assert gaps.max() - gaps.min() < 1.5 / RATE
    assert gaps.mean() == pytest.approx(1.0 / hz, abs=1.0 / RATE)


def test_without_lock_it_searches_and_sends_nothing():
    d = dvl(**EXACT)
    s = state((5.0, 5.0, 1.0), roll=70.0)
    assert all(d.step(k / RATE, s) is None for k in range(400))
    assert d.last_ping is not None and not d.last_ping.locked


def test_dropouts_happen_at_their_declared_rate():
    d = dvl(seed=11, dvl_dropout_prob=0.2)
    n, dropped = 3000, 0
    for _ in range(n):
        ping, rep = d.ping(0.0, state())
        assert ping.locked
        dropped += rep is None
    sigma = math.sqrt(n * 0.2 * 0.8)
    assert abs(dropped - 0.2 * n) < 4 * sigma, dropped


def test_the_report_is_of_the_pings_moment_and_sent_latency_later():
    d = dvl(**{**EXACT, "dvl_latency_s": 0.03})
    sent = []
    for k in range(1, 200):
        t = k / RATE
        s = state((5.0, 5.0, 1.0), vel=(t, 0.0, 0.0))  # the velocity tells the time
        rep = d.step(t, s)
        if rep is not None:
            sent.append((t, rep))
    assert len(sent) >= 4
    for t, rep in sent:
        assert rep.sent_usec == round(t * 1e6)
        assert rep.sent_usec - rep.time_usec == 12 * 2500  # 0.03 s, 12 frames
        assert rep.vel_frd_m_s[0] == pytest.approx(rep.time_usec * 1e-6, abs=1e-9)


def _parsed(data: bytes) -> list:
    m = mavlink.MAVLink(None)
    m.robust_parsing = True
    return m.parse_buffer(data) or []


def _frames(over: dict, n: int, start=(5.0, 5.0, 1.0), seed: int = 3, held: bool = False):
    sim = Simulator(load_config(overrides={**DOWN, **over}), start_ned_m=start, seed=seed,
                    rate_hz=RATE)
    sim.held = held
    codec = HilCodec()
    return [(o := sim.step(OFF, False), codec.frame(o)) for _ in range(n)]


def test_odometry_and_distance_sensor_on_the_wire():
    frames = _frames({"dvl_enabled": 1}, 400)
    with_dvl = [(o, _parsed(d)) for o, d in frames if o.dvl is not None]
    assert len(with_dvl) >= 8
    for out, msgs in with_dvl:
        names = [m.get_type() for m in msgs]
        assert names[:3] == ["HIL_SENSOR", "ODOMETRY", "DISTANCE_SENSOR"] or names[:4] == [
            "HIL_SENSOR", "HIL_GPS", "ODOMETRY", "DISTANCE_SENSOR"]
        od, ds = msgs[names.index("ODOMETRY")], msgs[names.index("DISTANCE_SENSOR")]
        r = out.dvl
        for m in (od, ds):
            assert (m.get_srcSystem(), m.get_srcComponent()) == (SIM_SYSTEM_ID, DVL_COMPONENT_ID)
        assert DVL_COMPONENT_ID == mavlink.MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
        assert od.time_usec == r.time_usec < msgs[0].time_usec  # measured before it is sent
        assert msgs[0].time_usec == r.sent_usec
        assert (od.frame_id, od.child_frame_id) == (mavlink.MAV_FRAME_LOCAL_FRD,
                                                    mavlink.MAV_FRAME_BODY_FRD)
        assert all(math.isnan(x) for x in (od.x, od.y, od.z, *od.q, od.rollspeed,
                                           od.pitchspeed, od.yawspeed))
        assert math.isnan(od.pose_covariance[0])
        assert (od.vx, od.vy, od.vz) == pytest.approx(r.vel_frd_m_s, abs=1e-6)  # float32
        c, vc = r.cov_frd_m2_s2, od.velocity_covariance
        assert (vc[0], vc[1], vc[2], vc[6], vc[7], vc[11]) == pytest.approx(
            (c[0], c[1], c[2], c[4], c[5], c[8]), rel=1e-6)
        assert all(math.isnan(vc[i]) for i in (3, 4, 5, 8, 9, 10, 12, 15, 18, 20))
        assert od.estimator_type == mavlink.MAV_ESTIMATOR_TYPE_UNKNOWN
        assert od.quality == dvl_quality(r.fom_m_s) == round(100 * (1 - r.fom_m_s / 0.4))
        assert ds.time_boot_ms == r.time_usec // 1000
        assert (ds.min_distance, ds.max_distance) == (5, 5000)
        assert ds.current_distance == round(100 * r.altitude_m)
        assert ds.orientation == mavlink.MAV_SENSOR_ROTATION_PITCH_270
        assert ds.type == mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND
        assert ds.signal_quality == od.quality and ds.covariance < 255


def test_quality_maps_the_figure_of_merit_as_blueos_does():
    assert [dvl_quality(f) for f in (0.0, 0.01, 0.1, 0.2, 0.38, 0.4, 3.0)] == [
        100, 98, 75, 50, 5, 1, 1]  # 0 would mean "unknown": the worst is 1


def test_nothing_is_sent_while_unlocked():
    frames = _frames({"dvl_enabled": 1}, 400, start=(5.0, 5.0, -1.0), held=True)  # in air
    assert all(o.dvl is None for o, _ in frames)
    names = {m.get_type() for _, d in frames for m in _parsed(d)}
    assert not names & {"ODOMETRY", "DISTANCE_SENSOR"}


def test_same_seed_same_bytes():
    a = [d for _, d in _frames({"dvl_enabled": 1}, 300, seed=7)]
    b = [d for _, d in _frames({"dvl_enabled": 1}, 300, seed=7)]
    c = [d for _, d in _frames({"dvl_enabled": 1}, 300, seed=8)]
    assert a == b and a != c


def test_enabling_the_dvl_leaves_the_other_sensors_noise_unchanged():
    off = _frames({}, 600)
    on = _frames({"dvl_enabled": 1}, 600)
    assert sum(o.dvl is not None for o, _ in on) > 10
    for (o1, d1), (o2, d2) in zip(off, on, strict=True):
        assert o1.imu == o2.imu and o1.gps == o2.gps and o1.truth == o2.truth
        assert _parsed(d1) and _parsed(d1)[0].get_msgbuf() == _parsed(d2)[0].get_msgbuf()
        if o2.dvl is None:
            assert d1 == d2  # the same bytes, HIL_SENSOR's sequence numbers too


def test_the_truth_log_holds_the_last_report_beside_the_truth(tmp_path):
    sim = Simulator(load_config(overrides={"dvl_enabled": 1, **DOWN}),
                    start_ned_m=(5.0, 5.0, 1.0), seed=5)
    path = tmp_path / "t.csv"
    log = TruthLog(path, 8)
    for _ in range(400):
        sim.step(OFF, False)
        log.step(sim, False)
    log.close()
    got = read(path)
    assert all(c in got for c in DVL_COLUMNS)
    t = [x for x in got["dvl_t_s"] if not math.isnan(x)]
    assert len(set(t)) >= 8 and got["dvl_lock"][-1] == 1.0
    for k in range(len(got["t_s"])):
        if not math.isnan(got["dvl_t_s"][k]):
            for ax in "xyz":
                err = got[f"dvl_v{ax}_m_s"][k] - got[f"dvl_true_v{ax}_m_s"][k]
                assert abs(err) < 0.1


def test_the_declarations_are_ordinary_ones():
    """hauv-sitl sweep --vary takes them as any declared name; hauv-sim --help names what they
    send."""
    from sim.cli import parser
    from sitl.sweep.cli import parse_vary
    dvl_on, fix_on = parse_vary(["dvl_enabled=1:1", "usbl_enabled=0:1"])
    assert (dvl_on.name, dvl_on.lo, dvl_on.hi, dvl_on.file) == ("dvl_enabled", 1, 1, "vehicle")
    assert fix_on.file == "vehicle"
    assert CFG.values["dvl_enabled"] == 0 and CFG.values["usbl_enabled"] == 0  # off
    text = " ".join(parser().format_help().split())
    for name in ("ODOMETRY", "DISTANCE_SENSOR", "GPS_INPUT", "dvl_enabled", "usbl_enabled"):
        assert name in text


def test_a_tilted_mount_says_its_axis_in_the_distance_sensor():
    """Straight down: PITCH_270 (the bytes of before); tilted: CUSTOM with the quaternion
    that turns body x onto the sensor's axis, which the autopilot's decoder reads back."""
    import math as _m

    from pymavlink.dialects.v20 import common as mav

    from autopilot.link import extnav as ext_link
    from sim.dvl import DvlReport
    from sim.hil import _distance

    def report(axis):
        return DvlReport(1_000_000, 1_000_000, (0.0, 0.0, 0.0), (0.0,) * 9, 0.01, 2.0, 0.01,
                         4, 0.05, 50.0, (0.0, 0.0, 0.0), axis)

    assert _distance(report((0.0, 0.0, 1.0))).orientation == mav.MAV_SENSOR_ROTATION_PITCH_270
    s, c = _m.sin(_m.radians(30)), _m.cos(_m.radians(30))
    for axis in ((s, 0.0, c), (0.0, -s, c)):
        msg = _distance(report(axis))
        assert msg.orientation == mav.MAV_SENSOR_ROTATION_CUSTOM
        enc = mav.MAVLink(None, srcSystem=1, srcComponent=197)
        dec = mav.MAVLink(None)
        (m,) = [x for x in [dec.parse_char(bytes([b])) for b in msg.pack(enc)] if x]
        aid = ext_link._range(m, "DISTANCE_SENSOR 1/197", 1.0)
        assert all(abs(a - b) < 1e-6 for a, b in zip(aid.axis_frd, axis, strict=True))
