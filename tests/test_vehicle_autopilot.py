"""The autopilot built from a vehicle file: the default vehicle's geometry and effectiveness as
they always were, a mirrored table's yaw, a flat quad's one layer at the surface, the rotor
count and the vehicle's autopilot defaults in the parameter table, the modes and mission legs
refused where the rotors cannot fly the vehicle, each rotor's load judged by its own type, and
a bad --vehicle refused in one line before anything binds."""

from __future__ import annotations

import math
import socket

import pytest

import params
import vehicles
from autopilot import paramtable
from autopilot.cli import main
from autopilot.commander import Commander
from autopilot.estimation.medium import MediumParams, RotorLoadMedium
from autopilot.link.telemetry import servo_output
from autopilot.loop import Autopilot
from autopilot.messages import EscTelemetry
from autopilot.mixing.effectiveness import effectiveness
from autopilot.mixing.geometry import geometry
from autopilot.modes.nav import VehicleState
from autopilot.transition import CutParams, InterfaceCut
from hauv import mission as m
from vehicles.authority import matrix

V = {n: d.value for n, d in params.load("vehicle").items()}
RHO_A, RHO_W = V["rho_air_kg_m3"], V["rho_water_kg_m3"]
MEDIA = ([RHO_A] * 8, [RHO_W] * 8, [RHO_A] * 4 + [RHO_W] * 4, [RHO_W, RHO_A] * 4)
ROWS = [(45.0, "upper", "ccw"), (-45.0, "upper", "cw"), (-135.0, "upper", "ccw"),
        (135.0, "upper", "cw"), (-45.0, "lower", "ccw"), (45.0, "lower", "cw"),
        (135.0, "lower", "ccw"), (-135.0, "lower", "cw")]


def state(h: float = 0.05, in_water: bool = False) -> VehicleState:
    return VehicleState(10.0, (5.0, 5.0), (0.0, 0.0), -0.5 if in_water else h, 0.0, 0.0, 0.0,
                        True, 5.0)


def test_the_default_geometry_and_effectiveness_are_the_x8s_exactly():
    g = geometry()
    d, gap = V["arm_length_m"], V["column_gap_m"]
    for r, (deg, layer, spin) in zip(g, ROWS, strict=True):
        a = math.radians(deg)
        assert (r.x_m, r.y_m, r.z_m) == (d * math.cos(a), d * math.sin(a),
                                         -gap / 2 if layer == "upper" else gap / 2)
        assert r.spin_z == (-1.0 if spin == "ccw" else 1.0) and r.upper == (layer == "upper")
        assert (r.k_t_m4, r.k_q_m5) == (V["k_t_m4"], V["k_q_m5"])
        assert (r.omega_max_air_rad_s, r.omega_max_water_rad_s, r.full_scale_rad_s) == (
            773.1, 23.25, 773.1)
    kt, kq = V["k_t_m4"], V["k_q_m5"]
    for rho in MEDIA:  # the formulas it always had, bit for bit
        eff = effectiveness(g, rho)
        k = [kt * p for p in rho]
        assert eff.thrust == tuple(k)
        assert eff.roll == tuple(-r.y_m * ki for r, ki in zip(g, k, strict=True))
        assert eff.pitch == tuple(r.x_m * ki for r, ki in zip(g, k, strict=True))
        assert eff.yaw == tuple(-r.spin_z * kq * p for r, p in zip(g, rho, strict=True))
        b = matrix(vehicles.load().rotors) * rho  # vehicles.authority's convention
        for row, want in zip(eff.rows(), b, strict=True):
            assert row == pytest.approx(list(want), rel=1e-12, abs=1e-18)


def _file(tmp_path, name: str, rows: list[tuple[float, str, str]], extra: str = "") -> str:
    f = tmp_path / f"{name}.yaml"
    f.write_text("base: naviator\n" + extra + "rotors:\n" + "".join(
        f"  - {{arm_deg: {a}, layer: {layer}, spin: {s}}}\n" for a, layer, s in rows))
    return str(f)


def test_a_mirrored_vehicle_negates_the_yaw_row_and_nothing_else(tmp_path):
    flip = {"cw": "ccw", "ccw": "cw"}
    mirrored = vehicles.load(_file(tmp_path, "mirror", [(a, la, flip[s]) for a, la, s in ROWS]))
    g0, g1 = geometry(), geometry(mirrored)
    for rho in MEDIA:
        e0, e1 = effectiveness(g0, rho), effectiveness(g1, rho)
        assert (e1.thrust, e1.roll, e1.pitch) == (e0.thrust, e0.roll, e0.pitch)
        assert e1.yaw == tuple(-y for y in e0.yaw)


def test_a_thrust_axis_follows_the_vehicle_files_column(tmp_path):
    f = tmp_path / "tilted.yaml"
    f.write_text("base: naviator\nrotors:\n" + "".join(
        f"  - {{arm_deg: {a}, layer: {la}, spin: {s}, axis: [0.1, -0.05, -1.0]}}\n"
        for a, la, s in ROWS))
    v = vehicles.load(f)
    eff = effectiveness(geometry(v), [RHO_W] * 8)
    for row, want in zip(eff.rows(), matrix(v.rotors) * RHO_W, strict=True):
        assert row == pytest.approx(list(want), rel=1e-12, abs=1e-18)


def test_a_flat_quad_is_one_layer_cut_all_at_once_and_none_released():
    flat = geometry(vehicles.load("flatquad"))
    assert len(flat) == 4 and all(r.upper for r in flat)  # one layer, not "all lower"
    assert [r.upper for r in geometry(vehicles.load("hydrone"))] == [True] * 4 + [False] * 4
    p = CutParams.from_values({n: d.value for n, d in params.load("autopilot").items()})
    cut = InterfaceCut(p, 4, [r.upper for r in flat])
    depths = [0.01 + r.z_m for r in flat]  # the CG 1 cm under, rising slowly
    out = cut.update(0.0, depths, [-0.02] * 4)
    assert out.in_zone == (True,) * 4 and out.scale == (p.floor,) * 4  # nothing else lifts
    x8 = geometry()
    wide = CutParams(True, 0.12, p.lead_s, 0.0, p.ramp_s, p.exit_m)
    two = InterfaceCut(wide, 8, [r.upper for r in x8])
    depths = [-0.075 if r.upper else 0.075 for r in x8]  # both layers in their zones
    out = two.update(0.0, depths, [-0.02] * 8)
    assert out.in_zone == (False,) * 4 + (True,) * 4  # two layers: the top one runs on


def test_the_rotor_count_is_a_read_only_parameter():
    nav, quad = paramtable.load(), paramtable.load(vehicle=vehicles.load("flatquad"))
    assert nav.values["CA_ROTOR_COUNT"] == 8 and quad.values["CA_ROTOR_COUNT"] == 4
    assert nav.names[-1] == "CA_ROTOR_COUNT" and len(nav) == len(params.load("autopilot")) + 1
    assert nav.names[:-1] == list(params.load("autopilot"))  # the indices as they were
    ok, why = quad.set("CA_ROTOR_COUNT", 8.0)
    assert not ok and "read-only" in why and quad.values["CA_ROTOR_COUNT"] == 4
    assert quad.declaration("CA_ROTOR_COUNT").is_int and quad.changed() == {}
    assert Autopilot(dict(nav.values)).params.values["CA_ROTOR_COUNT"] == 8  # plain values


def test_the_vehicles_values_and_autopilot_defaults_go_under_the_users(tmp_path):
    f = tmp_path / "heavy.yaml"
    f.write_text("base: flatquad\nmass_kg: 2.4\nautopilot:\n  CUT_BAND_M: 0.1\n"
                 "  TKOFF_ALT_M: 2.0\n")
    v = vehicles.load(f)
    t = paramtable.load({"CUT_BAND_M": 0.05, "RATE_KP": 10.0}, vehicle=v)
    assert t.values["mass_kg"] == 2.4 and t.values["TKOFF_ALT_M"] == 2.0
    assert t.values["CUT_BAND_M"] == 0.05 and t.values["RATE_KP"] == 10.0  # the user wins
    assert t.decls["TKOFF_ALT_M"].source == "vehicle heavy" and t.changed() == {}
    assert paramtable.load({"mass_kg": 3.0}, vehicle=v).values["mass_kg"] == 3.0
    ap = Autopilot(t)
    assert len(ap.geom) == 4 and ap.commander.v["mass_kg"] == 2.4
    assert len(ap.wet) == 4 and ap.load_medium.p.rotors and len(ap.load_medium.p.rotors) == 4
    pwm = servo_output(ap)[0]
    assert [getattr(pwm, f"servo{i}_raw") for i in range(1, 17)] == [1000] * 4 + [0] * 12


def test_where_the_rotors_cannot_fly_it_the_modes_and_legs_there_are_refused(tmp_path):
    weak = tmp_path / "weak.yaml"  # its rotors crawl under water: no depth can be held
    weak.write_text("base: naviator\nomega_max_water_rad_s: 1.0\n")
    c = Commander(paramtable.load(vehicle=vehicles.load(weak)))
    assert set(c.lacking) == {"water"} and "cannot hold its height under water" in \
        c.lacking["water"]
    c.update(state(), ready=True)
    assert c.arm(state()).ok
    for name in ("DIVE", "DEPTH_HOLD", "CRUISE"):
        assert c.lacking["water"] in c.set_mode(name, state(in_water=name != "DIVE")).reason
    r = c.set_mode("POSHOLD", state())
    assert r.ok, r
    assert c.set_mode("GUIDED", state()).ok
    r = c.goto(math.nan, math.nan, -1.0, state())
    assert not r.ok and r.reason == f"Goto: {c.lacking['water']}"
    assert c.goto(math.nan, math.nan, 2.0, state()).ok
    here = c.site
    lat, lon = m.from_local(10.0, 0.0, here)  # beside the pad
    dive = m.validate([m.MissionItem(m.NAV_TAKEOFF, alt_m=1.0),
                       m.MissionItem(m.NAV_WAYPOINT, lat_deg=lat, lon_deg=lon, alt_m=-1.0)],
                      here)
    r = c.set_mission(dive)
    assert not r.ok and r.reason == f"Mission: mission item 1: {c.lacking['water']}"
    assert Commander(paramtable.load()).lacking == {}  # the naviator flies in both


def test_a_vehicle_that_cannot_lift_itself_in_air_is_refused_a_takeoff(tmp_path):
    sub = tmp_path / "sub.yaml"
    sub.write_text("base: naviator\nomega_max_air_rad_s: 100.0\n")
    c = Commander(paramtable.load(vehicle=vehicles.load(sub)))
    assert set(c.lacking) == {"air"}
    c.update(state(), ready=True)
    assert c.arm(state()).ok
    r = c.takeoff(1.0, state())
    assert not r.ok and r.reason == f"Takeoff: {c.lacking['air']}"
    assert c.lacking["air"] in c.set_mode("POSHOLD", state()).reason
    assert c.lacking["air"] in c.set_mode("RTL", state()).reason


def test_each_rotor_is_judged_by_its_own_type():
    """The hydrone's thrusters draw too little current to tell air from water (they go by
    their depth); its air propellers are judged as the declared rotor is."""
    hyd = paramtable.load(vehicle=vehicles.load("hydrone"))
    g = geometry(hyd.vehicle, hyd.values)
    p = MediumParams.from_values(hyd.values, g)
    v = hyd.values
    assert [r[3] for r in p.rotors[:4]] == [v["EST_WET_OMEGA"]] * 4
    assert all(r[3] > g[4].omega_max_water_rad_s for r in p.rotors[4:])
    assert MediumParams.from_values(v).rotors == ()  # no geometry: every rotor declared
    est = RotorLoadMedium(p)
    w = [300.0] * 4 + [150.0] * 4  # steady: the currents are the loads, all in water
    cur = [r.k_q_m5 * RHO_W * wi * wi / r.motor_ke_v_s_rad for r, wi in zip(g, w, strict=True)]
    est.update(EscTelemetry(0.0, tuple(w), tuple(cur), 16.0, 10.0))
    out = est.update(EscTelemetry(0.01, tuple(w), tuple(cur), 16.0, 10.0))
    assert out.wet == (True,) * 4 + (None,) * 4
    assert out.rho_kg_m3[0] == pytest.approx(RHO_W)


def test_a_bad_vehicle_is_refused_in_one_line_before_anything_binds(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: naviator\nmass_kg: heavy\n")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # had it bound first, it would wait a second for a simulator and exit 1
    assert main(["--vehicle", str(bad), "--sim", f"udpin:127.0.0.1:{port}",
                 "--sim-timeout", "1", "--no-default-outs"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}:2: " in err and "mass_kg" in err, err
    assert main(["--vehicle", "octo"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a shipped vehicle" in err, err


def test_the_heartbeat_type_follows_the_rotor_count():
    from pymavlink.dialects.v20 import development as mav

    from autopilot.link.gcs_link import MAV_TYPES

    def of(n: int) -> int:
        return next(t for k, t in MAV_TYPES if n <= k)

    assert of(8) == mav.MAV_TYPE_OCTOROTOR and of(4) == mav.MAV_TYPE_QUADROTOR
    assert of(12) == mav.MAV_TYPE_DODECAROTOR and of(6) == mav.MAV_TYPE_HEXAROTOR
    assert of(5) == mav.MAV_TYPE_HEXAROTOR and of(16) == mav.MAV_TYPE_DODECAROTOR
    assert of(1) == mav.MAV_TYPE_COAXIAL


def test_a_world_file_moves_the_autopilots_rotors_as_it_moves_the_sims(tmp_path):
    """A --world (or --params) value of a vehicle declaration is set over the vehicle file's
    before the rotors are placed, in the autopilot as in hauv-sim: arm_length_m 0.35 puts
    both processes' rotor 1 at the same hub."""
    from autopilot.mixing.geometry import geometry
    from sim.model import load_config
    world = tmp_path / "w.yaml"
    world.write_text("arm_length_m: 0.35\n")
    sim_hub = load_config(world).model.rotors[0].pos_frd_m
    over = params.load_file(world, ("vehicle", "world"))
    v = paramtable.load_vehicle(None, over)
    g = geometry(v, paramtable.load(over, vehicle=v).values)[0]
    assert (g.x_m, g.y_m, g.z_m) == sim_hub and abs(sim_hub[0] - 0.35 * 0.5 ** 0.5) < 1e-12
