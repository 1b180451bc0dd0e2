"""The simulator built from a vehicle file: the default (the naviator) exactly as the declared
X8 built it, each rotor's own thrust axis, constants and full scale in the physics, the hull of
other rotor tables, and the link's arrays sized to the vehicle's rotors."""

from __future__ import annotations

import dataclasses
import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

import params
import vehicles
from sim import cli, server
from sim.dynamics import Effects, RigidBody, initial_state
from sim.hil import HilCodec
from sim.model import Model, Rotor, build_model, displaced_volume_m3, load_config
from sim.simulator import Simulator

# The declared X8 as params/vehicle.yaml's rotor table gave it: (index, arm deg, layer, spin)
X8 = [(0, 45.0, "upper", "ccw"), (1, -45.0, "upper", "cw"), (2, -135.0, "upper", "ccw"),
      (3, 135.0, "upper", "cw"), (4, -45.0, "lower", "ccw"), (5, 45.0, "lower", "cw"),
      (6, 135.0, "lower", "ccw"), (7, -135.0, "lower", "cw")]


def _x8_model_fields(p: dict) -> dict:
    """The Model's fields as build_model made them from the X8 table before the vehicle files
    (a copy of that construction: hull, feet, contacts, bounds)."""
    d, gap, arm_z = p["arm_length_m"], p["column_gap_m"], p["arm_z_m"]
    rotors = []
    for i, deg, layer, spin in X8:
        a = math.radians(deg)
        z = arm_z - gap / 2 if layer == "upper" else arm_z + gap / 2
        rotors.append((i, (d * math.cos(a), d * math.sin(a), z), -1.0 if spin == "ccw" else 1.0,
                       layer == "upper"))
    vol = displaced_volume_m3(p["mass_kg"], p["g_air_m_s2"], p["g_water_m_s2"],
                              p["rho_water_kg_m3"])
    min_half, r_col = p["hull_meniscus_m"], p["hull_column_radius_m"]
    top, bottom, n = p["hull_column_top_m"], p["hull_column_bottom_m"], p["hull_column_slices"]
    elems, length = [], bottom - top
    for k in range(n):
        elems.append((0.0, 0.0, top + (k + 0.5) * length / n, math.pi * r_col**2 * length / n,
                      max(math.hypot(length / (2 * n), r_col), min_half)))
    r_arm, arm_len = p["hull_arm_radius_m"], d - r_col
    arms = sorted({(r[1][0], r[1][1]) for r in rotors})
    for x, y in arms:
        for frac in (0.25, 0.75):
            s = (r_col + frac * arm_len) / d
            elems.append((x * s, y * s, arm_z, math.pi * r_arm**2 * arm_len / 2,
                          max(r_arm, min_half)))
    r_pod = p["hull_pod_radius_m"]
    for x, y in arms:
        for dz in (-gap / 4, gap / 4):
            elems.append((x, y, arm_z + dz, math.pi * r_pod**2 * gap / 2,
                          max(math.hypot(gap / 4, r_pod), min_half)))
    scale = vol / sum(e[3] for e in elems)
    elems = [(x, y, z, v * scale, h) for x, y, z, v, h in elems]
    ev = sum(e[3] for e in elems)
    cb = tuple(sum(e[i] * e[3] for e in elems) / ev for i in range(3))
    foot_r, foot_z = p["leg_foot_radius_m"], p["leg_foot_z_m"]
    angles = sorted({round(math.radians(deg), 12) for _, deg, _, _ in X8})
    contacts = ([(foot_r * math.cos(a), foot_r * math.sin(a), foot_z) for a in angles]
                + [r[1] for r in rotors] + [(0.0, 0.0, top), (0.0, 0.0, bottom)])
    reach = max(math.sqrt(x * x + y * y + z * z) + h for x, y, z, _, h in elems)
    reach = max(reach, max(math.sqrt(x * x + y * y + z * z) for x, y, z in contacts))
    band = p["surface_band_m"]
    wet = [(x, y, z, h) for x, y, z, _, h in elems] + [(*r[1], band) for r in rotors]
    kg = p["rho_water_kg_m3"] * vol
    return dict(
        mass_kg=p["mass_kg"], ixx_kg_m2=p["ixx_kg_m2"], iyy_kg_m2=p["iyy_kg_m2"],
        izz_kg_m2=p["izz_kg_m2"], g_m_s2=p["g_air_m_s2"], rho_air_kg_m3=p["rho_air_kg_m3"],
        rho_water_kg_m3=p["rho_water_kg_m3"], rotors=rotors, k_t_m4=p["k_t_m4"],
        k_q_m5=p["k_q_m5"], omega_max_air_rad_s=p["omega_max_air_rad_s"],
        omega_max_water_rad_s=p["omega_max_water_rad_s"],
        rotor_inertia_kg_m2=p["rotor_inertia_kg_m2"], displaced_volume_m3=vol,
        elem_x_m=tuple(e[0] for e in elems), elem_y_m=tuple(e[1] for e in elems),
        elem_z_m=tuple(e[2] for e in elems), elem_vol_m3=tuple(e[3] for e in elems),
        elem_half_m=tuple(e[4] for e in elems), cb_frd_m=cb,
        cd_area_m2=p["drag_coefficient"] * p["area_m2"],
        added_mass_kg=(p["added_mass_x"] * kg, p["added_mass_y"] * kg, p["added_mass_z"] * kg),
        added_inertia=p["added_inertia"], ang_damp_air_nms=p["ang_damp_air_nms"],
        ang_damp_water_nms=p["ang_damp_water_nms"], ang_drag_water_m5=p["ang_drag_water_m5"],
        surface_band_m=band, ventilation_loss=p["ventilation_loss"],
        ventilation_unsteady=p["ventilation_unsteady"], ventilation_hz=p["ventilation_hz"],
        contact_pts_frd_m=tuple(contacts), contact_stiffness_n_m=p["contact_stiffness_n_m"],
        contact_damping_n_s_m=p["contact_damping_n_s_m"],
        contact_friction=p["contact_friction"], contact_slip_m_s=p["contact_slip_m_s"],
        floor_depth_m=p["water_depth_m"], pad_half_m=p["pad_size_m"] / 2,
        pad_thickness_m=p["pad_thickness_m"], reach_m=reach + band + 0.01,
        wet_zmin_m=min(w[2] for w in wet), wet_zmax_m=max(w[2] for w in wet),
        wet_r_m=max(math.hypot(w[0], w[1]) for w in wet), wet_margin_m=max(w[3] for w in wet))


@pytest.mark.parametrize("over", [None, {"arm_length_m": 0.33, "column_gap_m": 0.2,
                                         "arm_z_m": 0.03, "mass_kg": 2.2, "k_t_m4": 1.5e-5}])
def test_the_default_vehicle_builds_the_x8_model_float_for_float(over):
    cfg = load_config(overrides=over)
    want = _x8_model_fields(cfg.values)
    m = cfg.model
    for name, value in want.items():
        got = getattr(m, name)
        if name == "rotors":
            got = [(r.index, r.pos_frd_m, r.spin_z, r.upper) for r in got]
        assert got == value, name  # ==, not approx: the same floats
    assert set(want) | {f.name for f in dataclasses.fields(Model) if f.name.startswith(
        ("rotor_", "upright"))} == {f.name for f in dataclasses.fields(Model)}
    assert m.upright and m.rotor_full_scale_rad_s == (773.1,) * 8
    assert m.rotor_band_m == (cfg.values["surface_band_m"],) * 8
    assert m.rotor_k_t_m4 == (cfg.values["k_t_m4"],) * 8


def _vehicle(tmp_path, rows: str, extra: str = "") -> vehicles.Vehicle:
    f = tmp_path / "v.yaml"
    f.write_text("base: naviator\n" + extra + "rotors:\n" + rows)
    return vehicles.load(f)


TILTED = ("  - {x_m: 0.2, y_m: 0.2, z_m: -0.05, spin: ccw, axis: [0.3, 0.0, -1.0]}\n"
          "  - {x_m: -0.2, y_m: -0.2, z_m: -0.05, spin: ccw, axis: [0.0, -0.2, -1.0]}\n"
          "  - {x_m: 0.2, y_m: -0.2, z_m: 0.05, spin: cw, axis: [-0.1, 0.4, -1.0]}\n"
          "  - {x_m: -0.2, y_m: 0.2, z_m: 0.05, spin: cw, type: small}\n")
SMALL = "rotor_types:\n  small: {k_t_m4: 1.0e-5, k_q_m5: 1.2e-7, rotor_inertia_kg_m2: 3.0e-5}\n"


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _expected_wrench(m: Model, rho: float, omega, torque, rate):
    """Body force and moment of the rotors by their definition: force K_T rho w^2 a, moment
    r x F + s Q a (the motor's reaction), gyroscopic -w x H with H = sum I w (-s a)."""
    f, mo, h = [0.0] * 3, [0.0] * 3, [0.0] * 3
    for r, w, tq in zip(m.rotors, omega, torque, strict=True):
        a = r.axis_frd
        force = [r.type.k_t_m4 * rho * w * w * c for c in a]
        arm = _cross(r.pos_frd_m, force)
        for k in range(3):
            f[k] += force[k]
            mo[k] += arm[k] + r.spin_z * tq * a[k]
            h[k] += r.type.rotor_inertia_kg_m2 * w * -r.spin_z * a[k]
    gyro = _cross(rate, h)
    return f, [mo[k] - gyro[k] for k in range(3)]


@pytest.mark.parametrize("depth, medium", [(-20.0, "air"), (3.0, "water")])
def test_a_tilted_rotor_pushes_along_its_axis(tmp_path, depth, medium):
    v = _vehicle(tmp_path, TILTED, SMALL)
    values = {**v.values, **{n: d.value for n, d in params.load("world").items()}}
    m = build_model(values, v)
    assert not m.upright and m.rotor_k_t_m4[3] == 1.0e-5
    fx = Effects(drag=False, angular_damping=False, added_mass=False, buoyancy_torque=False,
                 contact=False, ventilation=False)
    s = initial_state((5.0, 5.0, depth))
    s[10:13] = [0.4, -0.3, 0.7]  # turning: the gyroscopic torque
    body = RigidBody(m, fx, [0.0] * 4, s)
    omega, torque = [300.0, 350.0, 320.0, 410.0], [0.08, -0.05, 0.11, 0.07]
    body.set_rotors(omega, torque)
    rho = m.rho_air_kg_m3 if medium == "air" else m.rho_water_kg_m3
    f, mo = _expected_wrench(m, rho, omega, torque, s[10:13])
    buoy = 0.0 if medium == "air" else m.rho_water_kg_m3 * m.g_m_s2 * m.displaced_volume_m3
    derivs = [body.deriv(s, 0.0)] + ([body._free(s, 0.0)] if medium == "air" else [])
    p, q, r = s[10:13]
    ix, iy, iz = m.ixx_kg_m2, m.iyy_kg_m2, m.izz_kg_m2
    for k in derivs:  # level: body axes are NED's
        assert k[3:6] == pytest.approx([f[0] / m.mass_kg, f[1] / m.mass_kg,
                                        (f[2] - buoy) / m.mass_kg + m.g_m_s2], rel=1e-12)
        assert k[10:13] == pytest.approx([(mo[0] - (iz - iy) * q * r) / ix,
                                          (mo[1] - (ix - iz) * r * p) / iy,
                                          (mo[2] - (iy - ix) * p * q) / iz], rel=1e-12)


def test_the_general_sums_keep_the_upright_ones_signs():
    """With every axis body up the general sums (any axis) give the upright ones' wrench: the
    yaw of a CCW rotor's reaction is +z (clockwise), the gyroscopic torque that of eq 16."""
    cfg = load_config()
    fx = Effects(drag=False, contact=False)
    s = initial_state((5.0, 5.0, 0.05))  # the band: every path of the rotors' loop
    s[10:13] = [0.3, -0.2, 0.5]
    omega = [380.0 + 7 * i for i in range(8)]
    torque = [0.05 + 0.01 * i for i in range(8)]
    up = RigidBody(cfg.model, fx, [0.1 * i for i in range(8)], s)
    gen = RigidBody(cfg.model, fx, [0.1 * i for i in range(8)], s)
    gen._upright = gen._uniform = False  # the sums for any axis and constants
    for b in (up, gen):
        b.set_rotors(omega, torque)
    for st in (s, initial_state((5.0, 5.0, -20.0)), initial_state((5.0, 5.0, 3.0))):
        st[10:13] = s[10:13]
        assert gen.deriv(st, 0.01) == pytest.approx(up.deriv(st, 0.01), rel=1e-12, abs=1e-12)
        assert gen._deriv_air_tilted(st, 0.01) == pytest.approx(up._deriv_air(st, 0.01),
                                                                rel=1e-12, abs=1e-12)
    yaw = up.deriv(initial_state((5.0, 5.0, -20.0)), 0.0)[12]
    want = sum(-r.spin_z * tq for r, tq in zip(cfg.model.rotors, torque)) / cfg.model.izz_kg_m2
    assert yaw == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("name", ["flatquad", "hydrone"])
def test_other_rotor_tables_build_their_hull(name):
    cfg = load_config(vehicle_file=name)
    m, v = cfg.model, cfg.values
    assert len(m.rotors) == cfg.vehicle.n_rotors == len(m.rotor_k_t_m4)
    assert sum(m.elem_vol_m3) == pytest.approx(m.displaced_volume_m3, rel=1e-12)
    assert m.displaced_volume_m3 == displaced_volume_m3(v["mass_kg"], v["g_air_m_s2"],
                                                        v["g_water_m_s2"], v["rho_water_kg_m3"])
    cbx, cby, cbz = m.cb_frd_m
    assert abs(cbx) < 1e-12 and abs(cby) < 1e-12  # symmetric under a quarter turn
    assert v["hull_column_top_m"] < cbz < 0.0  # above the CG: a righting moment
    hubs = {(r.pos_frd_m[0], r.pos_frd_m[1]) for r in m.rotors}
    feet = [p for p in m.contact_pts_frd_m if p[2] == v["leg_foot_z_m"]]
    assert len(hubs) == len(feet) == 4
    for x, y in hubs:  # the pods at each hub span its rotors' z (at least a pod diameter)
        zs = [r.pos_frd_m[2] for r in m.rotors if r.pos_frd_m[:2] == (x, y)]
        pods = [z for ex, ey, z in zip(m.elem_x_m, m.elem_y_m, m.elem_z_m, strict=True)
                if (ex, ey) == (x, y)]
        span = max(max(zs) - min(zs), 2 * v["hull_pod_radius_m"])
        assert pods == pytest.approx([(max(zs) + min(zs)) / 2 - span / 4,
                                      (max(zs) + min(zs)) / 2 + span / 4], abs=1e-15)
    if name == "hydrone":
        thr = [r for r in m.rotors if r.type.name == "thruster"]
        assert [r.index for r in thr] == [4, 5, 6, 7] and not any(r.upper for r in thr)
        assert m.rotor_full_scale_rad_s == (773.1,) * 4 + (150.0,) * 4
        assert m.rotor_band_m[4] == pytest.approx(v["surface_band_m"] * 0.035 / 0.14)
    place = Simulator(cfg, seed=1)  # it stands on the pad and steps
    place.step([0.0] * len(m.rotors), False)
    assert place.state[2] == pytest.approx(-v["leg_foot_z_m"], abs=1e-3)


def test_a_thruster_in_air_makes_the_air_share_of_its_water_thrust():
    cfg = load_config(vehicle_file="hydrone")
    m = cfg.model
    fx = Effects(ideal_motors=True)
    cmd = [0.0] * 4 + [0.6] * 4  # the thrusters only, 0.6 of their 150 rad/s
    got = {}
    for medium, d in (("air", -20.0), ("water", 1.5)):
        sim = Simulator(cfg, start_ned_m=(5.0, 5.0, d), seed=1, effects=fx)
        sim.step(cmd, True)
        rep = sim.rotors()
        assert rep.omega_rad_s == (0.0,) * 4 + (0.6 * 150.0,) * 4
        got[medium] = rep.thrust_n[4:]
    for air, water in zip(got["air"], got["water"], strict=True):
        assert water == pytest.approx(6.7e-7 * m.rho_water_kg_m3 * 90.0 ** 2, rel=1e-12)
        assert air / water == pytest.approx(m.rho_air_kg_m3 / m.rho_water_kg_m3, rel=1e-12)


def test_each_motor_has_its_types_constants():
    cfg = load_config(vehicle_file="hydrone")
    sim = Simulator(cfg, start_ned_m=(5.0, 5.0, 1.5), seed=1)
    mps = sim.motors.mps
    assert [mp.current_max_a for mp in mps] == [25.0] * 4 + [15.0] * 4
    assert [mp.inertia_kg_m2 for mp in mps] == [6.0e-5] * 4 + [1.0e-5] * 4
    assert {(mp.kp, mp.ki) for mp in mps} == {(cfg.values["esc_kp"], cfg.values["esc_ki"])}
    for _ in range(200):  # full command under water: each ESC at its own limit
        sim.step([1.0] * 8, True)
    assert max(sim.motors.current_a[4:]) <= 15.0 + 1e-9
    assert max(sim.motors.current_a[:4]) == pytest.approx(25.0)


def _arrays(sim: Simulator) -> dict[int, list[float]]:
    codec = HilCodec()
    parser = mavlink.MAVLink(None)
    msgs = parser.parse_buffer(codec.frame(sim.output)) or []
    return {m.array_id: list(m.data) for m in msgs if m.get_type() == "DEBUG_FLOAT_ARRAY"}


@pytest.mark.parametrize("name, n", [("naviator", 8), ("flatquad", 4)])
def test_the_esc_and_truth_arrays_are_sized_to_the_rotors(name, n):
    sim = Simulator(load_config(vehicle_file=name), start_ned_m=(5.0, 5.0, -5.0), seed=1)
    for _ in range(8):  # at 400 Hz the ESC report is due every 4 frames, the truth every 8
        sim.step([0.3] * n, True)
    assert sim.output.esc is not None and sim.output.truth is not None
    arr = _arrays(sim)
    esc, tru, mb = arr[1], arr[2], sim.motors
    f32 = pytest.approx
    assert esc[:n] == f32(mb.omega_rad_s, rel=1e-6) and esc[n:2 * n] == f32(mb.current_a,
                                                                             rel=1e-6)
    assert esc[2 * n] == f32(sim.battery.voltage_v, rel=1e-6)
    assert esc[2 * n + 1] == f32(mb.bus_current_a, rel=1e-6) and not any(esc[2 * n + 2:])
    rep = sim.output.truth
    assert tru[:n] == f32(rep.rotors.thrust_n, rel=1e-6)
    assert tru[n:2 * n] == f32(rep.rotors.wet) and tru[2 * n:3 * n] == f32(rep.rotor_depths_m,
                                                                            rel=1e-6)
    assert not any(tru[3 * n:])


def test_hauv_sim_takes_a_shipped_vehicle_and_refuses_a_bad_file(tmp_path, monkeypatch,
                                                                  capsys):
    built = []

    class StartedError(Exception):
        pass

    def fake(sim, *_a, **_k):
        built.append(sim)
        raise StartedError

    monkeypatch.setattr(server, "SimServer", fake)
    with pytest.raises(StartedError):
        cli.main(["--vehicle", "flatquad", "--autopilot", "127.0.0.1:9"])
    assert len(built[0].model.rotors) == 4 and built[0].cfg.vehicle.name == "flatquad"
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: naviator\nrotors:\n  - {x_m: 0.2, y_m: 0.2, z_m: 0.0, spin: up}\n")
    assert cli.main(["--vehicle", str(bad), "--autopilot", "127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.splitlines() == [f"hauv-sim: {bad}:3: rotor 1: spin 'up': cw or ccw (seen from "
                                "above)"]
    assert len(built) == 1  # refused before anything was bound


def test_the_sim_rotor_keeps_the_vehicles_row():
    m = load_config(vehicle_file="hydrone").model
    v = vehicles.load("hydrone")
    for r, vr in zip(m.rotors, v.rotors, strict=True):
        assert isinstance(r, Rotor)
        assert (r.index + 1, r.pos_frd_m, r.spin_z, r.axis_frd, r.type) == (
            vr.number, vr.pos_frd_m, vr.spin_z, vr.axis_frd, vr.type)


def test_the_reach_covers_a_large_rotors_wetting_band(tmp_path):
    """The free-flight shortcut (nothing within reach_m of the surface) must count the band
    of a rotor larger than the declared one: its band scales with its radius."""
    import vehicles
    from sim.model import load_config
    f = tmp_path / "big.yaml"
    f.write_text("base: naviator\nrotor_types:\n  big: {rotor_radius_m: 0.3}\nrotors:\n"
                 + "".join(f"  - {{arm_deg: {a}, spin: {s}, type: big}}\n"
                           for a, s in ((45, "ccw"), (-45, "cw"), (-135, "ccw"), (135, "cw"))))
    m = load_config(vehicle_file=f).model
    assert vehicles.load(f).rotors[0].type.rotor_radius_m == 0.3
    far = max(math.sqrt(sum(c * c for c in r.pos_frd_m)) + b
              for r, b in zip(m.rotors, m.rotor_band_m, strict=True))
    assert m.reach_m > far


@pytest.mark.sitl
def test_a_run_to_stop_on_disarm_ends_when_its_autopilot_goes_silent_armed():
    """hauv-sim --stop-on-disarm (a run that ends by itself) also ends once the autopilot, having
    armed, has been silent GONE_S: an autopilot whose --auto mission was abandoned by a
    failsafe ends armed, and the lockstep sim waited for it for ever."""
    import time

    from sim.server import GONE_S
    from tests.helpers.hilpeer import HilPeer
    with HilPeer("--speedup", "0", "--stop-on-disarm", "1") as peer:
        peer.fly([0.3] * 8, 0.5, armed=True)  # armed, then silent
        t0 = time.monotonic()
        peer.proc.wait(timeout=GONE_S + 10.0)
        took = time.monotonic() - t0
        err = peer.close()
    assert peer.proc.returncode == 0, err
    assert GONE_S - 0.5 < took < GONE_S + 5.0, took
    assert "having armed, has been silent 5 s: the run is over" in err, err
