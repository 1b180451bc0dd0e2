"""The sea floor (sim.floor): flat or sloped, its depth, its rays and its normal; the contact
that stops a sinking vehicle on it; and the truth log's floor columns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.dynamics import Effects
from sim.floor import Floor
from sim.model import load_config
from sim.simulator import Simulator, place_start
from sim.truthlog import FLOOR_COLUMNS, TruthLog, clearance_m, columns, read
from tests.helpers.simhelpers import CFG, OFF, RATE, run

SLOPE = {"floor_slope_deg": 10.0, "floor_downhill_deg": 90.0}  # falls away to the east


def sloped(**kw) -> Floor:
    return Floor.from_values({**CFG.values, **SLOPE, **kw})


def test_the_default_floor_is_flat_at_the_water_depth():
    f = Floor.from_values(CFG.values)
    assert f.is_flat and f == Floor.flat(CFG.values["water_depth_m"]) and f.depth_ref_m == 3.0
    for n, e in ((0.0, 0.0), (50.0, -20.0), (-1e3, 1e3)):
        assert f.depth_m(n, e) == 3.0
    assert f.near_d_m(7.0, 1.0, 0.5) == 3.0 - 0.5  # the broadphase the physics had


def test_a_sloped_floor_falls_toward_its_downhill_heading():
    f = sloped()
    t = math.tan(math.radians(10.0))
    assert f.depth_m(0.0, 0.0) == pytest.approx(3.0)  # through home at water_depth_m
    assert f.depth_m(0.0, 4.0) == pytest.approx(3.0 + 4.0 * t)  # deeper east
    assert f.depth_m(25.0, 0.0) == pytest.approx(3.0)  # level across the slope
    assert f.depth_m(0.0, -10.0) == pytest.approx(3.0 - 10.0 * t)
    assert f.depth_m(0.0, -100.0) == 0.0  # the shore: never above the water
    g = sloped(floor_downhill_deg=225.0, floor_ref_n_m=5.0, floor_ref_e_m=-2.0)  # to south-west
    assert g.depth_m(5.0, -2.0) == pytest.approx(3.0)
    step = 1.0 / math.sqrt(2.0)
    assert g.depth_m(5.0 - step, -2.0 - step) == pytest.approx(3.0 + t)
    assert g.depth_m(5.0 + step, -2.0 - step) == pytest.approx(3.0)


def test_the_broadphase_bounds_the_floor_within_reach():
    f = sloped(floor_slope_deg=30.0, floor_downhill_deg=40.0)
    rng = np.random.default_rng(0)
    reach = 0.6
    for _ in range(2000):
        n, e = rng.uniform(-20.0, 20.0, 2)
        a, r = rng.uniform(0.0, 2 * math.pi), rng.uniform(0.0, reach)
        # any point within reach of the CG that touches the floor means the CG is deeper
        # than near_d_m
        touch_d = f.depth_m(n + r * math.cos(a), e + r * math.sin(a))
        assert touch_d - reach >= f.near_d_m(n, e, reach) - 1e-12


def test_rays_to_a_flat_floor():
    f = Floor.flat(3.0)
    assert f.ray_m(1.0, 2.0, 1.0, 0.0, 0.0, 1.0) == (2.0, 1.0)
    a = math.radians(30.0)
    dist, cos_inc = f.ray_m(0.0, 0.0, 1.0, math.sin(a), 0.0, math.cos(a))
    assert dist == pytest.approx(2.0 / math.cos(a)) and cos_inc == pytest.approx(math.cos(a))
    assert f.ray_m(0.0, 0.0, 1.0, 1.0, 0.0, 0.0)[0] == math.inf  # level: never
    assert f.ray_m(0.0, 0.0, 1.0, 0.0, 0.0, -1.0)[0] == math.inf  # up
    assert f.ray_m(0.0, 0.0, -0.5, 0.0, 0.0, 1.0)[0] == math.inf  # from the air


def test_rays_to_a_sloped_floor_meet_it_on_the_plane():
    f = sloped()
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(500):
        n, e, d = rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.2, 2.5)
        u = rng.standard_normal(3)
        u /= np.linalg.norm(u)
        dist, cos_inc = f.ray_m(n, e, d, *u)
        if math.isinf(dist):
            continue
        hits += 1
        hn, he, hd = n + dist * u[0], e + dist * u[1], d + dist * u[2]
        assert hd == pytest.approx(f.depth_m(hn, he), abs=1e-9) and hd > 0.0
        _, nn, ne, nd = f.penetration(hn, he, hd)
        assert cos_inc == pytest.approx(u[0] * nn + u[1] * ne + u[2] * nd, abs=1e-12)
    assert hits > 100
    # straight down from above the slope: the plane's depth under it
    assert f.ray_m(0.0, 2.0, 1.0, 0.0, 0.0, 1.0)[0] == pytest.approx(f.depth_m(0.0, 2.0) - 1.0)
    # near the shore (the floor 0.18 m deep), 0.1 m down: a ray climbing more steeply than
    # the floor leaves the water first; one climbing less meets the floor
    t = math.tan(math.radians(10.0))
    e0 = -3.0 / t + 1.0
    steep = (0.0, -0.3, -math.sqrt(1.0 - 0.09))
    assert f.ray_m(0.0, e0, 0.1, *steep)[0] == math.inf
    shallow = (0.0, -math.sqrt(1.0 - 0.0025), -0.05)
    assert f.ray_m(0.0, e0, 0.1, *shallow)[0] == pytest.approx((t - 0.1) / (t - 0.05), rel=1e-2)


def test_the_slopes_normal_is_perpendicular_to_it():
    f = sloped(floor_slope_deg=25.0, floor_downhill_deg=-60.0)
    pen, un, ue, ud = f.penetration(1.0, 1.0, f.depth_m(1.0, 1.0) + 0.01)
    assert un * un + ue * ue + ud * ud == pytest.approx(1.0)
    assert ud == pytest.approx(math.cos(math.radians(25.0)))
    assert pen == pytest.approx(0.01 * math.cos(math.radians(25.0)))  # along the normal
    # along the floor (a tangent) the depth changes by the normal's tilt: t . n = 0
    tn, te = 0.3, -0.4
    td = f.depth_m(1.0 + tn, 1.0 + te) - f.depth_m(1.0, 1.0)
    assert tn * un + te * ue + td * ud == pytest.approx(0.0, abs=1e-12)


def _sink(over: dict, start: tuple[float, float, float], seconds: float) -> tuple[Simulator,
                                                                               list[float]]:
    sim = Simulator(load_config(overrides=over), start_ned_m=start, seed=2, rate_hz=RATE,
                    effects=Effects())
    clear = []
    for _ in range(int(seconds * RATE)):
        sim.step(OFF, False)
        clear.append(clearance_m(sim))
    return sim, clear


@pytest.mark.parametrize("over", [{}, SLOPE, {**SLOPE, "floor_slope_deg": 20.0,
                                              "floor_downhill_deg": 200.0}])
def test_a_sinking_vehicle_stops_at_the_floor(over):
    """0.70 N heavy in water, motors off: it sinks from 0.5 m above the floor and rests on it,
    the lowest contact point never more than a few mm in (the penalty spring's sag)."""
    floor = Floor.from_values({**CFG.values, **over})
    n, e = 5.0, 5.0
    sim, clear = _sink(over, (n, e, floor.depth_m(n, e) - 0.23 - 0.5), 6.0)
    s = sim.state
    print(f"{over}: clearance min {min(clear) * 1000:.2f} mm, end {clear[-1] * 1000:.2f} mm, "
          f"speed {math.hypot(*s[3:6]):.4f} m/s")
    assert clear[0] > 0.4 and min(clear) > -0.005
    assert abs(clear[-1]) < 0.003  # on the floor, not through it
    assert abs(s[5]) < 0.02  # stopped sinking (on a slope it may creep down it)
    assert s[2] < floor.depth_m(s[0], s[1])  # the CG above the floor under it


def test_a_start_below_a_sloped_floor_is_refused():
    cfg = load_config(overrides=SLOPE)
    with pytest.raises(ValueError, match="below the pool floor"):
        place_start(cfg, (0.0, -8.0, 2.0))  # the floor there is 1.59 m deep
    assert place_start(cfg, (0.0, 8.0, 4.0)) == (0.0, 8.0, 4.0)  # 4.41 m there


def test_the_truth_log_adds_the_floor_after_its_columns(tmp_path):
    sim = Simulator(load_config(overrides=SLOPE), start_ned_m=(4.0, 3.0, 1.0), seed=1)
    path = tmp_path / "t.csv"
    log = TruthLog(path, len(sim.model.rotors))
    for _ in range(80):
        sim.step(OFF, False)
        log.step(sim, False)
    log.close()
    got = read(path)
    assert list(got)[:len(columns(8))] == columns(8)  # the existing columns, unchanged
    assert list(got)[len(columns(8)):] == list(FLOOR_COLUMNS)  # no aid is on
    floor = sim.floor.depth_m(4.0, 3.0)
    assert got["floor_depth_m"][0] == pytest.approx(floor, abs=1e-4)
    # the lowest point over the floor: an uphill (west) foot, 0.2 m out at 45 deg
    uphill_foot = sim.floor.depth_m(4.0, 3.0 - 0.2 * math.sqrt(0.5))
    assert got["clearance_m"][0] == pytest.approx(uphill_foot - 1.0 - 0.23, abs=2e-3)


def test_an_empty_truth_log_still_has_its_header(tmp_path):
    path = tmp_path / "t.csv"
    TruthLog(path, 8).close()
    assert list(read(path)) == [*columns(8), *FLOOR_COLUMNS]


def test_the_pad_start_and_the_default_world_are_untouched():
    """The default world's sim: the floor flat, the body's the same, no aid built."""
    sim = Simulator(CFG, seed=1)
    assert sim.floor.is_flat and sim.body.floor == sim.floor and sim.dvl is None
    assert sim.usbl is None
    run(sim, OFF, 40, armed=False)
    assert sim.output.dvl is None and sim.output.fix is None
