"""External navigation: the messages a DVL, an acoustic fix or a companion sends, decoded
(autopilot.link.extnav), gated and fused (autopilot.estimation.extnav) by an Autopilot at
rest on synthetic sensor frames without GPS, as under water. Real pymavlink bytes; sim time."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot import paramtable
from autopilot.link import extnav
from autopilot.loop import Autopilot
from autopilot.messages import GpsFix, ImuFrame
from hauv.frames import EARTH_RADIUS_M

DT = 1.0 / 400
NAN = math.nan
COMPANION = (1, 197)  # MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY
COV_NAN = [NAN] * 21


class Bench:
    """An autopilot at rest, level, ticked on the sim clock; messages to it as bytes."""

    def __init__(self, **overrides) -> None:
        self.ap = Autopilot(paramtable.load(overrides))
        self.t = 0.0
        self.enc = mavlink.MAVLink(None, srcSystem=COMPANION[0], srcComponent=COMPANION[1])
        self.dec = mavlink.MAVLink(None)
        self.run(1.5)  # calibrated and levelled

    def run(self, seconds: float, each=None) -> None:
        """Tick for seconds; each(t) before every tick (to send something)."""
        for _ in range(round(seconds / DT)):
            self.t += DT
            if each is not None:
                each(self.t)
            self.ap.tick(ImuFrame(self.t, (0.0, 0.0, -9.81), (0.0, 0.0, 0.0),
                                  (0.2, 0.0, 0.4), 1013.0))

    def send(self, msg) -> list:
        """One message through the wire and the decoder: the verdicts."""
        (m,) = [x for x in [self.dec.parse_char(bytes([b])) for b in msg.pack(self.enc)] if x]
        return extnav.on_message(self.ap, m)

    def odometry(self, t_s: float, vel_frd=(0.0, 0.0, 0.0), pos_ne=(NAN, NAN), sigma=0.03,
                 quality=80, child=mavlink.MAV_FRAME_BODY_FRD, frame=mavlink.MAV_FRAME_LOCAL_NED):
        vc = [sigma * sigma if i in (0, 6, 11) else NAN for i in range(21)]
        pc = [0.05 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
        return self.send(mavlink.MAVLink_odometry_message(
            round(t_s * 1e6), frame, child, pos_ne[0], pos_ne[1], NAN, [NAN] * 4, *vel_frd,
            NAN, NAN, NAN, pc, vc, 0, mavlink.MAV_ESTIMATOR_TYPE_VIO, quality))

    @property
    def vel(self) -> tuple[float, float]:
        return tuple(self.ap.hor_est.vel_ne_m_s)

    @property
    def pos(self) -> tuple[float, float]:
        return tuple(self.ap.hor_est.pos_ne_m)

    def off(self, vel=(0.0, 0.0), pos=(0.0, 0.0)) -> None:
        """Put the estimate off the truth (the vehicle is at rest at home), as of this tick."""
        self.ap.hor_est.vel_ne_m_s = list(vel)
        self.ap.hor_est.pos_ne_m = list(pos)
        self.ap.extnav.record(self.t, self.ap.hor_est, (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
                                                        1.0))

    def texts(self) -> list[str]:
        return [e for e in self.ap.commander.events if e.startswith("External nav")]


@pytest.fixture
def bench() -> Bench:
    return Bench()


def test_a_companion_odometry_from_the_truth_moves_the_estimate_and_is_dropped_when_it_stops():
    rng = np.random.default_rng(1)
    alone, aided = Bench(), Bench()
    for b in (alone, aided):
        b.off(vel=(0.3, -0.2))  # dead reckoning's error: the vehicle is still
    sent = []

    def companion(t: float) -> None:  # body velocity of a still vehicle, plus noise, 30 Hz
        if round(t / DT) % 13 == 0:
            sent.append(aided.odometry(t, tuple(rng.normal(0.0, 0.02, 3))))
    alone.run(2.0)
    aided.run(2.0, companion)
    assert math.hypot(*alone.vel) > 0.35  # nothing else corrects it
    assert math.hypot(*aided.vel) < 0.04
    assert all(v.accepted for (v,) in sent[1:])
    (state,) = aided.ap.nav_sources
    assert state.in_use and state.source == "ODOMETRY 1/197" and state.kinds == ("velocity",)
    assert aided.texts() == ["External nav: ODOMETRY 1/197 in use (velocity)"]
    last = aided.t
    aided.run(1.0)  # the companion stops
    dropped = [e for e in aided.texts() if "dropped" in e]
    assert dropped == ["External nav: ODOMETRY 1/197 dropped: nothing accepted for 0.4 s"]
    assert not aided.ap.nav_sources[0].in_use
    # within the gate's time (twice EV_MAX_AGE_S) and a tick of it
    aided2 = Bench()
    aided2.run(0.3, lambda t: aided2.odometry(t) if round(t / DT) % 13 == 0 else None)
    last = aided2.t
    while not any("dropped" in e for e in aided2.texts()):
        aided2.run(DT)
    assert 0.4 - 0.04 <= aided2.t - last <= 0.4 + 2 * DT


def test_a_companion_position_moves_the_estimate(bench):
    bench.off(pos=(1.5, -1.0))
    bench.run(3.0, lambda t: bench.odometry(t, pos_ne=(0.0, 0.0)) if round(t / DT) % 8 == 0
              else None)
    assert math.hypot(*bench.pos) < 0.05
    assert bench.ap.nav_sources[0].kinds == ("position", "velocity")


def refused_moves_nothing(bench: Bench, verdicts: list, words: str) -> None:
    before = (bench.pos, bench.vel)
    (v,) = verdicts
    assert not v.accepted and words in v.reason, v.reason
    assert (bench.pos, bench.vel) == before
    assert bench.ap.nav_sources[0].refused == 1


def test_nan_fields_are_refused_and_move_nothing(bench):
    bench.off(vel=(0.3, 0.0))
    refused_moves_nothing(bench, bench.odometry(bench.t, (NAN, 0.0, 0.0)), "not a number")
    (v,) = bench.send(mavlink.MAVLink_vision_speed_estimate_message(
        round(bench.t * 1e6), 0.0, NAN, 0.0, [NAN] * 9))
    assert not v.accepted and "not a number" in v.reason


def test_a_wrong_frame_is_refused_and_moves_nothing(bench):
    bench.off(vel=(0.3, 0.0))
    refused_moves_nothing(bench, bench.odometry(bench.t, child=mavlink.MAV_FRAME_LOCAL_FRD),
                          "velocity frame 20")
    # a position in a frame not taken: the whole message is refused, its velocity too
    (v,) = bench.odometry(bench.t, pos_ne=(1.0, 0.0), frame=mavlink.MAV_FRAME_BODY_FRD)
    assert not v.accepted and "position frame 12" in v.reason
    assert bench.pos == (0.0, 0.0) and bench.vel == (0.3, 0.0)


def test_a_time_in_the_future_is_refused_and_moves_nothing(bench):
    bench.off(vel=(0.3, 0.0))
    refused_moves_nothing(bench, bench.odometry(bench.t + 0.5), "from the future")
    (v,) = bench.odometry(bench.t + 0.01)  # within EV_FUTURE_S: a sim's aid of its own frame
    assert v.accepted


def test_quality_0_is_refused_and_moves_nothing(bench):
    bench.off(vel=(0.3, 0.0))
    refused_moves_nothing(bench, bench.odometry(bench.t, quality=0), "quality 0")


def test_a_stale_aid_and_a_large_sigma_are_refused(bench):
    bench.off(vel=(0.3, 0.0))
    refused_moves_nothing(bench, bench.odometry(bench.t - 0.3), "stale")
    (v,) = bench.odometry(bench.t, sigma=1.2)
    assert not v.accepted and "sigma 1.2" in v.reason and bench.vel == (0.3, 0.0)


def test_a_50_m_jump_is_refused_and_moves_nothing(bench):
    bench.run(1.0, lambda t: bench.odometry(t, pos_ne=(0.0, 0.0)) if round(t / DT) % 8 == 0
              else None)
    bench.run(0.05)
    before = (bench.pos, bench.vel)
    (_, v) = bench.odometry(bench.t, pos_ne=(50.0, 0.0))
    assert not v.accepted and "50.00 off" in v.reason and "gate 5" in v.reason
    assert bench.pos == before[0]


def test_a_1_khz_flood_does_the_work_of_50_hz_and_no_more():
    flood, steady = Bench(), Bench()
    for b in (flood, steady):
        b.off(pos=(1.0, 0.0))
    got = []

    def every_ms(t: float) -> None:  # 2.5 messages a frame, each 1 ms apart
        for k in range(3):
            ts = t - DT + k * 0.001
            if ts > t - DT + 1e-9 or k == 0:
                got.extend(flood.odometry(ts, pos_ne=(0.0, 0.0))[1:])
    flood.run(1.0, every_ms)
    steady.run(1.0, lambda t: steady.odometry(t, pos_ne=(0.0, 0.0)) if round(t / DT) % 8 == 0
               else None)
    accepted = sum(v.accepted for v in got)
    assert len(got) > 900 and 45 <= accepted <= 51
    assert math.isclose(flood.pos[0], steady.pos[0], rel_tol=0.15, abs_tol=0.02)


def test_a_delayed_aid_corrects_the_estimate_of_when_it_was_measured():
    b = Bench(EV_POS_MAX_AGE_S=1.0)
    b.ap.hor_est.vel_ne_m_s = [0.5, 0.0]  # truly moving north at 0.5 m/s (the IMU says 0)
    seen = []

    def acoustic(t: float) -> None:  # the true position 0.3 s before, every 0.5 s
        if round(t / DT) % 200 == 0:
            true_then = 0.5 * (t - 0.3 - t0)
            seen.append(b.odometry(t - 0.3, pos_ne=(true_then, 0.0))[1])
    t0 = b.t
    b.run(2.0, acoustic)
    assert all(v.accepted for v in seen)
    assert abs(b.pos[0] - 0.5 * (b.t - t0)) < 0.02  # aligned: no pull back by 0.15 m


def test_gps_keeps_priority_while_fresh(bench):
    lat, lon = bench.ap.hor_est.home
    for _ in range(5):
        bench.ap.gps(GpsFix(bench.t, True, (0.0, 0.0, 0.0), lat, lon))
        bench.run(0.1)
    bench.off(vel=(0.1, 0.0))
    before = bench.vel
    (v,) = bench.odometry(bench.t)
    assert not v.accepted and v.standby and bench.vel == before
    assert bench.ap.nav_sources[0].standby and not bench.ap.nav_sources[0].in_use


def test_an_acoustic_fix_and_a_floor_range(bench):
    bench.off(pos=(2.0, 0.0))
    lat, lon = bench.ap.hor_est.home
    flags = (mavlink.GPS_INPUT_IGNORE_FLAG_VEL_HORIZ | mavlink.GPS_INPUT_IGNORE_FLAG_ALT)

    def fix(t: float, n_m: float, std_m: float) -> list:
        lat_e7 = round((lat + math.degrees(n_m / EARTH_RADIUS_M)) * 1e7)
        return bench.send(mavlink.MAVLink_gps_input_message(
            round(t * 1e6), 1, flags, 0, 0, 3, lat_e7, round(lon * 1e7), 0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, 0.0, std_m, 0.0, 12))
    (v,) = fix(bench.t, 300.0, 300.0)  # the Underwater GPS without a fix
    assert not v.accepted and "sigma 300" in v.reason
    for _ in range(20):
        bench.run(0.5)
        (v,) = fix(bench.t - 0.3, 0.0, 0.3)
        assert v.accepted
    assert abs(bench.pos[0]) < 0.15
    (v,) = bench.send(mavlink.MAVLink_distance_sensor_message(
        round(bench.t * 1e3), 5, 5000, 164, mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
        mavlink.MAV_SENSOR_ROTATION_PITCH_270, 4))
    assert v.accepted and bench.ap.extnav.floor(bench.t) == pytest.approx(1.64)
    (v,) = bench.send(mavlink.MAVLink_distance_sensor_message(
        round(bench.t * 1e3), 5, 5000, 164, mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
        mavlink.MAV_SENSOR_ROTATION_NONE, 4))
    assert not v.accepted and "not pointing down" in v.reason


def test_an_aid_kind_not_enabled_is_refused():
    b = Bench(EV_CTRL=1)  # horizontal position only
    b.off(vel=(0.3, 0.0))
    refused_moves_nothing(b, b.odometry(b.t), "velocity not enabled")


def test_the_ground_station_link_takes_aids_from_this_vehicle_s_components_only():
    """A companion is a component of the vehicle (its system id); an ODOMETRY from another
    system (a second vehicle's companion on a shared ground-station port) moves nothing."""
    from autopilot.link.gcs_link import GcsLink

    for sender, taken in ((COMPANION[0], True), (COMPANION[0] + 41, False)):
        b = Bench()
        b.off(vel=(0.3, -0.2))
        link = GcsLink(b.ap, [])
        enc = mavlink.MAVLink(None, srcSystem=sender, srcComponent=COMPANION[1])
        try:
            def companion(t: float, link=link, enc=enc) -> None:
                if round(t / DT) % 13 == 0:
                    vc = [0.03 ** 2 if i in (0, 6, 11) else NAN for i in range(21)]
                    msg = mavlink.MAVLink_odometry_message(
                        round(t * 1e6), mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_FRD,
                        NAN, NAN, NAN, [NAN] * 4, 0.0, 0.0, 0.0, NAN, NAN, NAN, COV_NAN, vc, 0,
                        mavlink.MAV_ESTIMATOR_TYPE_VIO, 80)
                    link.handle(msg.pack(enc), ("127.0.0.1", 5))
            b.run(2.0, companion)
        finally:
            link.sock.close()
        assert (math.hypot(*b.vel) < 0.04) is taken, (sender, b.vel)
        assert bool(b.ap.nav_sources) is taken


def test_a_body_velocity_is_the_sensor_point_s_less_omega_cross_r():
    """A DVL 0.13 m below the CG of a vehicle pitching at 0.5 rad/s, still otherwise, sees
    omega x r = 0.065 m/s forward: with its mount as the lever arm that is no motion at all;
    taken as the CG's it would move the estimate."""
    from autopilot.estimation.extnav import ExtNav, ExtNavParams
    from autopilot.estimation.horizontal import HorizontalFilter, HorizontalParams
    from autopilot.messages import VelocityAid

    level = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    moved = {}
    for lever in ((0.0, 0.0, 0.13), (0.0, 0.0, 0.0)):
        ext = ExtNav(ExtNavParams(lever_frd_m=lever))
        hor = HorizontalFilter(HorizontalParams(1.0), (47.0, 8.0))
        for k in range(5):
            ext.record(0.1 * k, hor, level, (0.0, 0.5, 0.0))
        v = ext.take(VelocityAid(0.4, (0.5 * 0.13, 0.0, 0.0), True, 0.02, "DVL"), 0.4, hor,
                     False)
        assert v.accepted, v
        moved[lever[2]] = hor.vel_ne_m_s[0]
    assert abs(moved[0.13]) < 1e-12
    assert moved[0.0] > 0.03


def test_a_tilted_range_is_made_vertical_by_its_own_axis():
    """A DVL pitched 30 deg on a level vehicle reports its range along its axis (DISTANCE_SENSOR
    CUSTOM, the quaternion turning body x onto that axis): the floor is range x cos 30 below;
    a quaternion that is not a unit one, or an axis near the horizontal, is refused."""
    b = Bench()
    s30, c30 = math.sin(math.radians(30)), math.cos(math.radians(30))
    axis = (s30, 0.0, c30)  # nose-down mount: the axis tilted forward
    w, x, y, z = 1.0 + axis[0], 0.0, -axis[2], axis[1]
    n = math.sqrt(w * w + y * y + z * z)
    quat = [w / n, x / n, y / n, z / n]

    def rng(q, orientation=mavlink.MAV_SENSOR_ROTATION_CUSTOM, cm=200):
        return b.send(mavlink.MAVLink_distance_sensor_message(
            round(b.t * 1e3), 5, 5000, cm, mavlink.MAV_DISTANCE_SENSOR_ULTRASOUND, 0,
            orientation, 4, quaternion=q, signal_quality=90))

    (v,) = rng(quat)
    assert v.accepted, v
    assert abs(b.ap.extnav.floor(b.t) - 2.0 * c30) < 1e-6
    b.run(0.05)
    (v,) = rng([0.5, 0.5, 0.5, 0.2])
    assert not v.accepted and "unit" in v.reason
    b.run(0.05)
    (v,) = rng([1.0, 0.0, 0.0, 0.0])  # body x: forward, horizontal
    assert not v.accepted and "deg from body down" in v.reason
