"""The acoustic position fix (sim.acoustic): its error against slant range and bearing, its
outliers, latency and rate, none in the air; GPS_INPUT as the sim sends it; its own noise
stream."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from hauv.frames import EARTH_RADIUS_M
from hauv.hil import ACOUSTIC_COMPONENT_ID, ACOUSTIC_GPS_ID, SIM_SYSTEM_ID
from sim.acoustic import AcousticParams, AcousticPositioner, sigma_m
from sim.dynamics import initial_state
from sim.hil import HilCodec
from sim.model import load_config
from sim.simulator import Simulator
from sim.truthlog import FIX_COLUMNS, TruthLog, read
from tests.helpers.simhelpers import CFG, OFF, RATE

QUIET = {"usbl_outlier_prob": 0.0, "usbl_latency_s": 0.0}
TOP_Z = -0.17  # the transponder on the column top


def positioner(seed: int = 0, **kw) -> AcousticPositioner:
    return AcousticPositioner(AcousticParams.from_values({**CFG.values, **kw}), seed)


def at(n: float, e: float, d: float) -> list[float]:
    """A level state with the transponder at (n, e, d)."""
    return initial_state((n, e, d - TOP_Z))


def errors(p: AcousticPositioner, s: list[float], k: int) -> np.ndarray:
    out = []
    for _ in range(k):
        f = p.measure(0.0, s)
        out.append(np.subtract(f.pos_ne_m, f.true_ne_m))
    return np.array(out)


def test_the_noise_is_the_larger_of_a_floor_and_one_percent_of_range():
    p = AcousticParams.from_values(CFG.values)
    assert sigma_m(p, 5.0) == 0.2 and sigma_m(p, 20.0) == 0.2
    assert sigma_m(p, 50.0) == pytest.approx(0.5) and sigma_m(p, 300.0) == pytest.approx(3.0)


@pytest.mark.parametrize("north_m, sigma", [(4.0, 0.2), (80.0, 0.8), (200.0, 2.0)])
def test_the_error_grows_with_slant_range(north_m, sigma):
    """Bearing noise off: each axis' error is Gaussian with the stated sigma."""
    p = positioner(seed=3, usbl_bearing_noise_deg=0.0, **QUIET)
    s = at(north_m, 0.0, 2.0)
    slant = math.hypot(north_m, 2.0 - 0.5)  # the base 0.5 m under the pad
    err = errors(p, s, 3000)
    assert err.std(axis=0) == pytest.approx((max(0.2, 0.01 * slant),) * 2, rel=0.06)
    assert abs(err.mean(axis=0)).max() < 4 * sigma / math.sqrt(3000)
    f = p.measure(0.0, s)
    assert f.slant_range_m == pytest.approx(slant) and f.horiz_accuracy_m == pytest.approx(
        max(0.2, 0.01 * slant))


def test_the_bearing_error_is_across_the_line_of_sight():
    """No range noise, 2 deg of bearing noise, 50 m east of the base: the error is east-west
    tiny and north-south about 50 m x 0.035 rad."""
    p = positioner(seed=5, usbl_noise_min_m=0.0, usbl_noise_range_frac=0.0,
                   usbl_bearing_noise_deg=2.0, **QUIET)
    s = at(0.0, 50.0, 1.0)
    err = errors(p, s, 3000)
    along, across = err[:, 1], err[:, 0]
    assert across.std() == pytest.approx(50.0 * math.radians(2.0), rel=0.06)
    assert along.std() < 0.05 * across.std()  # second order: 50 m (1 - cos a)
    assert p.measure(0.0, s).horiz_accuracy_m == pytest.approx(50.0 * math.radians(2.0))


def test_the_stated_accuracy_adds_the_bearing_term():
    p = positioner(usbl_bearing_noise_deg=1.5, **QUIET)
    f = p.measure(0.0, at(30.0, 40.0, 3.0))
    horiz, slant = 50.0, math.sqrt(2500.0 + 2.5 ** 2)
    sig = max(0.2, 0.01 * slant)
    assert f.horiz_accuracy_m == pytest.approx(math.hypot(sig, horiz * math.radians(1.5)))


def test_outliers_come_at_their_rate_and_size():
    p = positioner(seed=7, usbl_outlier_prob=0.1, usbl_outlier_m=5.0, usbl_latency_s=0.0)
    s = at(4.0, 0.0, 1.0)
    n, flagged, big = 3000, 0, 0
    for _ in range(n):
        f = p.measure(0.0, s)
        miss = math.dist(f.pos_ne_m, f.true_ne_m)
        flagged += f.outlier
        big += miss > 2.5  # 12 sigma of the usual error
        if f.outlier:
            assert 5.0 - 1.5 < miss < 5.0 + 1.5
    assert abs(flagged - 0.1 * n) < 4 * math.sqrt(n * 0.1 * 0.9)
    assert big == flagged  # only outliers miss by that much
    # the system does not know: the usual figure, 0.2 m and 4 m x 1.5 deg of bearing
    assert f.horiz_accuracy_m == pytest.approx(math.hypot(0.2, 4.0 * math.radians(1.5)))


def test_no_fix_with_the_transponder_in_the_air():
    p = positioner(**QUIET)
    s = at(4.0, 0.0, -0.05)  # the column top 5 cm out of the water
    assert p.measure(0.0, s) is None
    assert all(p.step(k / RATE, s) is None for k in range(800))
    assert p.measure(0.0, s, eta_m=0.1) is not None  # a wave over it
    assert p.measure(0.0, at(4.0, 0.0, 0.05)) is not None


def test_fixes_come_at_their_rate():
    p = positioner(usbl_rate_hz=2.0, **QUIET)
    s = at(4.0, 0.0, 1.0)
    times = [f.time_usec for k in range(1, int(5 * RATE)) if (f := p.step(k / RATE, s))]
    assert times[0] == 2500  # the first frame, then every 0.5 s
    assert times[1:] == [500000 * k for k in range(1, 10)]


def test_the_fix_is_of_where_it_was_latency_ago():
    """Moving north at 1 m/s with 0.3 s of latency: each fix, sent 0.3 s after it was
    measured, is of the position then, not now."""
    p = positioner(usbl_noise_min_m=0.0, usbl_noise_range_frac=0.0, usbl_bearing_noise_deg=0.0,
                   usbl_outlier_prob=0.0, usbl_latency_s=0.3)
    got = []
    for k in range(1, int(3 * RATE)):
        t = k / RATE
        f = p.step(t, at(4.0 + t, 0.0, 1.0))
        if f is not None:
            got.append((t, f))
    assert len(got) == 6  # measured at 0, 0.5, ... 2.5 s
    for t, f in got:
        assert f.sent_usec == round(t * 1e6) and f.sent_usec - f.time_usec == 300000
        assert f.pos_ne_m[0] == pytest.approx(4.0 + f.time_usec * 1e-6, abs=1e-9)
        assert f.true_ne_m[0] < 4.0 + t - 0.29


def test_a_fix_measured_under_water_is_still_sent_after_surfacing():
    p = positioner(usbl_latency_s=0.3)
    assert p.step(0.0, at(4.0, 0.0, 1.0)) is None  # measured, not yet sent
    air = at(4.0, 0.0, -1.0)
    sent = [f for k in range(1, 200) if (f := p.step(k / RATE, air))]
    assert len(sent) == 1 and sent[0].time_usec == 0


def _parsed(data: bytes) -> list:
    m = mavlink.MAVLink(None)
    m.robust_parsing = True
    return m.parse_buffer(data) or []


def _frames(over: dict, n: int, seed: int = 3):
    sim = Simulator(load_config(overrides=over), start_ned_m=(5.0, 5.0, 1.0), seed=seed,
                    rate_hz=RATE)
    codec = HilCodec()
    return [(o := sim.step(OFF, False), codec.frame(o)) for _ in range(n)]


def test_gps_input_on_the_wire():
    frames = _frames({"usbl_enabled": 1}, 1200)
    sent = [(o, _parsed(d)) for o, d in frames if o.fix is not None]
    assert len(sent) == 6  # measured at 0, 0.5, ... 2.5 s, each sent 0.3 s later
    lat0, lon0 = math.radians(CFG.values["home_lat_deg"]), math.radians(CFG.values["home_lon_deg"])
    for out, msgs in sent:
        gi = next(m for m in msgs if m.get_type() == "GPS_INPUT")
        f = out.fix
        assert (gi.get_srcSystem(), gi.get_srcComponent()) == (SIM_SYSTEM_ID,
                                                                ACOUSTIC_COMPONENT_ID)
        assert ACOUSTIC_COMPONENT_ID == mavlink.MAV_COMP_ID_GPS2 and ACOUSTIC_GPS_ID == 1
        assert gi.gps_id == 1 and gi.fix_type == 3
        assert gi.time_usec == f.time_usec == f.sent_usec - 300000
        assert msgs[0].get_type() == "HIL_SENSOR" and msgs[0].time_usec == f.sent_usec
        n = math.radians(gi.lat * 1e-7 - math.degrees(lat0)) * EARTH_RADIUS_M
        e = math.radians(gi.lon * 1e-7 - math.degrees(lon0)) * EARTH_RADIUS_M * math.cos(lat0)
        assert (n, e) == pytest.approx(f.pos_ne_m, abs=0.01)
        assert gi.horiz_accuracy == pytest.approx(f.horiz_accuracy_m, rel=1e-6)
        ig = gi.ignore_flags
        for flag in ("ALT", "VDOP", "VEL_HORIZ", "VEL_VERT", "SPEED_ACCURACY",
                     "VERTICAL_ACCURACY"):
            assert ig & getattr(mavlink, f"GPS_INPUT_IGNORE_FLAG_{flag}"), flag
        assert not ig & mavlink.GPS_INPUT_IGNORE_FLAG_HORIZONTAL_ACCURACY
        assert not ig & mavlink.GPS_INPUT_IGNORE_FLAG_HDOP and gi.hdop == 1.0
        assert gi.satellites_visible == CFG.values["gps_satellites"]


def test_enabling_the_fix_changes_no_other_sensor():
    off = _frames({"dvl_enabled": 1}, 600)
    on = _frames({"dvl_enabled": 1, "usbl_enabled": 1}, 600)
    assert sum(o.fix is not None for o, _ in on) >= 2
    for (o1, _), (o2, _) in zip(off, on, strict=True):
        assert (o1.imu, o1.gps, o1.dvl) == (o2.imu, o2.gps, o2.dvl)


def test_same_seed_same_fixes():
    a = [o.fix for o, _ in _frames({"usbl_enabled": 1}, 800, seed=9) if o.fix]
    b = [o.fix for o, _ in _frames({"usbl_enabled": 1}, 800, seed=9) if o.fix]
    c = [o.fix for o, _ in _frames({"usbl_enabled": 1}, 800, seed=10) if o.fix]
    assert a == b and a != c


def test_the_truth_log_holds_the_last_fix(tmp_path):
    sim = Simulator(load_config(overrides={"usbl_enabled": 1}), start_ned_m=(5.0, 5.0, 1.0),
                    seed=5)
    path = tmp_path / "t.csv"
    log = TruthLog(path, 8)
    for _ in range(800):
        sim.step(OFF, False)
        log.step(sim, False)
    log.close()
    got = read(path)
    assert list(got)[-len(FIX_COLUMNS):] == list(FIX_COLUMNS) and "dvl_t_s" not in got
    assert len({t for t in got["fix_t_s"] if not math.isnan(t)}) == 4  # sent by 1.8 s
    k = -1
    assert math.hypot(got["fix_n_m"][k] - got["fix_true_n_m"][k],
                      got["fix_e_m"][k] - got["fix_true_e_m"][k]) < 6.0
