"""Physics of the simulator core against Table I and first principles (in-process, no sockets).

Conventions: world NED (d > 0 under water, surface at d = 0), body FRD, quaternion (w, x, y, z)
body -> NED. Tests in water start at n = e = 5 m, clear of the 2 m launch pad at home. Every
test is seeded and runs a few seconds of sim time at most.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vehicles
from hauv.frames import euler_321, rotation
from sim.dynamics import Effects
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.simhelpers import (
    CFG,
    HOVER_CMD,
    INERTIA,
    OFF,
    RATE,
    WATER_NE,
    G,
    M,
    kinetic_energy,
    lowest_contact_depth,
    run,
    sim_at,
    specific_force_frd,
    world_depth,
)

# --- 1. Table I: hover at half speed, thrust-to-weight 4 -----------------------------------------

@pytest.mark.parametrize("ideal", [True, False], ids=["ideal_motors", "real_motors"])
def test_table_i_hover_and_full_thrust(ideal):
    sim = sim_at(-20.0, Effects(ideal_motors=ideal))
    weight = M.mass_kg * G
    # the real ESC needs to spin up and remove its droop: settle 0.5 s, then look at 0.25 s
    run(sim, [HOVER_CMD] * 8, 200)
    acc_z, imu_z = [], []
    for _ in range(100):
        sim.step([HOVER_CMD] * 8, True)
        acc_z.append(sim.accel_ned_m_s2[2])
        imu_z.append(sim.imu().accel_frd_m_s2[2])
    # speed: the governor's integral removes the load droop; 0.1 rad/s is the Table I rounding
    for w in sim.motors.omega_rad_s:
        assert w == pytest.approx(386.5, abs=0.1)
    # hover: 0.49994 is hover to 1.5e-4 (0.0014 m/s^2) and drag at < 0.5 m/s adds < 0.005
    assert max(abs(a) for a in acc_z) < 0.01
    assert specific_force_frd(sim)[2] == pytest.approx(-G, abs=0.01)
    # measured: noise 0.037 m/s^2 per sample (mean of 100: 0.004) plus a 0.03 (1 sigma) bias
    assert float(np.mean(imu_z)) == pytest.approx(-G, abs=0.15)

    # full command: 773.1 rad/s, four times the weight; the real motor settles in 0.5 s
    run(sim, [1.0] * 8, 200)
    twr = sum(sim.rotors().thrust_n) / weight
    print(f"ideal={ideal}: thrust-to-weight {twr:.4f}, omega {sim.motors.omega_rad_s[0]:.2f}")
    assert twr == pytest.approx(4.0, rel=0.02)
    for w in sim.motors.omega_rad_s:
        assert w == pytest.approx(M.omega_max_air_rad_s, rel=0.005)


# --- 2. free fall --------------------------------------------------------------------------------

def test_free_fall_in_air():
    sim = sim_at(-50.0, Effects(drag=False))
    d0 = sim.state[2]
    for k in range(1, 201):  # 0.5 s
        sim.step(OFF, False)
        # constant acceleration: RK4 is exact, so only rounding separates these
        assert sim.accel_ned_m_s2[2] == pytest.approx(G, abs=0.01)
        assert abs(sim.accel_ned_m_s2[0]) < 1e-9 and abs(sim.accel_ned_m_s2[1]) < 1e-9
        t = k / RATE
        assert sim.state[2] - d0 == pytest.approx(0.5 * G * t * t, abs=1e-9)
    assert sim.state[5] == pytest.approx(G * 0.5, abs=1e-9)
    assert specific_force_frd(sim)[2] == pytest.approx(0.0, abs=1e-6)


# --- 3. buoyancy ---------------------------------------------------------------------------------

def test_buoyancy_fully_submerged():
    g_water = CFG.values["g_water_m_s2"]
    buoyancy = M.rho_water_kg_m3 * G * M.displaced_volume_m3
    # Table I: m (g - g_water) = 2 x 9.46 = 18.92 N; net weight m g_water = 0.70 N
    assert buoyancy == pytest.approx(18.92, abs=1e-9)
    assert M.mass_kg * G - buoyancy == pytest.approx(0.70, abs=1e-9)

    sim = sim_at(1.5, Effects(added_mass=False, drag=False))
    sim.step(OFF, False)
    assert sim.body.immersion == 1.0
    # at rest: only weight and buoyancy act, constant over the frame (exact to rounding)
    assert sim.accel_ned_m_s2[2] == pytest.approx(g_water, abs=1e-9)
    assert sim.accel_ned_m_s2[2] == pytest.approx(0.35, abs=1e-9)

    sim = sim_at(1.5, Effects(drag=False))
    sim.step(OFF, False)
    # added mass along body z (level: body z is down) joins the inertia, not the weight
    expected = 0.70 / (M.mass_kg + M.added_mass_kg[2])
    assert sim.accel_ned_m_s2[2] == pytest.approx(expected, abs=1e-9)


# --- 4. terminal sink speed ----------------------------------------------------------------------

def test_terminal_sink_speed():
    net = M.mass_kg * CFG.values["g_water_m_s2"]
    v_term = math.sqrt(2.0 * net / (M.rho_water_kg_m3 * M.cd_area_m2))
    assert v_term == pytest.approx(0.1686, abs=1e-4)
    sim = sim_at(0.6, Effects())  # all effects, added mass on; fully submerged below 0.42 m
    run(sim, OFF, 1400)  # 3.5 s: time constant about 0.5 s; ends near 2.0 m, clear of the floor
    v_early = sim.state[5]
    run(sim, OFF, 200)
    print(f"sink speed {sim.state[5]:.5f} m/s (expected {v_term:.5f})")
    assert sim.state[2] < M.floor_depth_m - M.reach_m
    # the brief's +-3% (the sim matches to 1e-6; the tolerance is for a drag law that blends)
    assert sim.state[5] == pytest.approx(v_term, rel=0.03)
    assert sim.state[5] == pytest.approx(v_early, rel=0.005)  # steady


# --- 5. floating ---------------------------------------------------------------------------------

def test_positively_buoyant_vehicle_floats():
    cfg = load_config(overrides={"g_water_m_s2": -0.3})
    m = cfg.model
    f_expected = m.mass_kg / (m.rho_water_kg_m3 * m.displaced_volume_m3)  # 9.81 / 10.11
    assert f_expected == pytest.approx(9.81 / 10.11, rel=1e-9)
    sim = sim_at(0.6, Effects(), cfg=cfg)
    sim.step(OFF, False)
    assert sim.body.immersion == 1.0  # starts fully submerged
    frames = int(12 * RATE)
    window = int(2 * RATE)
    imm, vd, rise_speed = [], [], 0.0
    for k in range(frames):
        sim.step(OFF, False)
        rise_speed = max(rise_speed, -sim.state[5])
        if k >= frames - window:
            imm.append(sim.body.immersion)
            vd.append(sim.state[5])
    f_mean = float(np.mean(imm))
    buoy = m.rho_water_kg_m3 * m.g_m_s2 * m.displaced_volume_m3 * f_mean
    print(f"floating: immersion {f_mean:.5f} (expected {f_expected:.5f}), rise speed "
          f"{rise_speed:.3f}, last-2 s |vd| max {max(abs(v) for v in vd):.4f}, "
          f"CG depth {sim.state[2]:.4f}")
    # it rose and broke the surface: the hull is partly out of the water
    assert rise_speed > 0.1
    assert min(imm) > 0.0 and max(imm) < 1.0
    # heave is damped only by quadratic drag, so it still rings a few mm after 12 s: the mean
    # over 2 s (about 1.5 heave periods) is within 0.002 of the volume balance (0.2% of weight)
    assert f_mean == pytest.approx(f_expected, abs=0.002)
    assert buoy == pytest.approx(m.mass_kg * m.g_m_s2, rel=0.003)
    assert max(abs(v) for v in vd) < 0.05
    assert max(abs(v) for v in vd) < 0.3 * rise_speed  # decaying
    assert abs(sim.state[5]) < 0.05


# --- 6. resting on the pool floor and on the pad -------------------------------------------------

def test_rests_on_pool_floor():
    sim = sim_at(2.5, Effects())
    run(sim, OFF, int(4 * RATE))  # lands after about 1.5 s
    s = sim.state
    speed = math.sqrt(s[3] ** 2 + s[4] ** 2 + s[5] ** 2)
    rate = math.sqrt(s[10] ** 2 + s[11] ** 2 + s[12] ** 2)
    low = lowest_contact_depth(sim)
    print(f"floor: lowest point {low:.5f} m, speed {speed:.2e}, rate {rate:.2e}")
    assert speed < 1e-3 and rate < 1e-3
    # penalty contact: 0.70 N on four feet at 3000 N/m sinks 0.06 mm; allow a few mm
    assert low == pytest.approx(M.floor_depth_m, abs=0.003)
    roll, pitch, _ = euler_321(*s[6:10])
    assert abs(roll) < 1e-3 and abs(pitch) < 1e-3


def test_sits_on_pad_at_rest():
    sim = Simulator(CFG, seed=1)  # default start: standing on the pad at home
    run(sim, OFF, int(1.0 * RATE), armed=False)
    s = sim.state
    sag = M.mass_kg * G / (4 * CFG.values["contact_stiffness_n_m"])  # 1.6 mm on four feet
    low = lowest_contact_depth(sim)
    assert abs(s[0]) < 1e-6 and abs(s[1]) < 1e-6
    assert math.sqrt(s[3] ** 2 + s[4] ** 2 + s[5] ** 2) < 1e-4
    assert low == pytest.approx(sag, abs=0.001)  # deck flush with the surface at d = 0
    assert all(w == 0.0 for w in sim.rotors().wet)  # lower rotors clear of the water


# --- 7. energy conservation with the dissipative effects off -------------------------------------

NO_LOSS = dict(drag=False, angular_damping=False, contact=False)


def test_energy_conserved_in_air_tumbling():
    sim = sim_at(-100.0, Effects(**NO_LOSS))
    sim.body.state[3:6] = [3.0, -2.0, -5.0]
    sim.body.state[10:13] = [1.2, -0.8, 2.5]  # all three axes: exercises w x I w

    def energy(s):
        return kinetic_energy(s, INERTIA) + M.mass_kg * G * (-s[2])

    def ang_mom_ned(s):
        r = rotation(*s[6:10])
        h = [INERTIA[i] * s[10 + i] for i in range(3)]
        return np.array([r[3 * i] * h[0] + r[3 * i + 1] * h[1] + r[3 * i + 2] * h[2]
                         for i in range(3)])

    e0, h0 = energy(sim.state), ang_mom_ned(sim.state)
    ke0 = kinetic_energy(sim.state, INERTIA)  # 38 J: a scale free of the potential's datum
    rot0 = kinetic_energy([0.0] * 10 + sim.state[10:13], INERTIA)
    worst = 0.0
    for _ in range(int(3 * RATE)):
        sim.step(OFF, False)
        worst = max(worst, abs(energy(sim.state) - e0))
    assert sim.state[2] < -M.reach_m  # stayed in the air
    h1 = ang_mom_ned(sim.state)
    rot1 = kinetic_energy([0.0] * 10 + sim.state[10:13], INERTIA)
    print(f"air: |dE| max {worst:.3e} J of E0 {e0:.1f} J, rot KE {rot0:.5f} -> {rot1:.5f}, "
          f"|dH| {np.linalg.norm(h1 - h0):.2e}")
    # 1e-4 relative to the initial kinetic energy (stricter than to E0, which has a datum);
    # RK4 at 2.5 ms conserves it to about 1e-11 J here
    assert worst < 1e-4 * ke0
    # torque-free: rotational energy and world-frame angular momentum are invariants too
    # (RK4 at 2.5 ms on rates of a few rad/s: errors of order 1e-7)
    assert rot1 == pytest.approx(rot0, rel=1e-4)
    assert np.linalg.norm(h1 - h0) < 1e-4 * np.linalg.norm(h0)
    # the tumble really coupled the axes (Izz != Ixx): the body rates changed
    assert abs(sim.state[10] - 1.2) > 0.05 or abs(sim.state[11] + 0.8) > 0.05


def test_energy_conserved_submerged_buoyancy_pendulum():
    sim = sim_at(1.5, Effects(added_mass=False, **NO_LOSS), pitch_rad=math.radians(30.0))
    buoy = M.rho_water_kg_m3 * G * M.displaced_volume_m3

    def energy(s):
        return (kinetic_energy(s, INERTIA) + M.mass_kg * G * (-s[2])
                - buoy * (-world_depth(s, M.cb_frd_m)))

    e0 = energy(sim.state)
    worst, pitches = 0.0, []
    for _ in range(int(2 * RATE)):
        sim.step(OFF, False)
        worst = max(worst, abs(energy(sim.state) - e0))
        pitches.append(euler_321(*sim.state[6:10])[1])
    assert M.reach_m < sim.state[2] < M.floor_depth_m - M.reach_m  # fully submerged throughout
    # the swing: righting moment B |z_cb| sin 30 deg; it exchanges about 0.034 J of energy
    swing_j = buoy * abs(M.cb_frd_m[2]) * (1.0 - math.cos(math.radians(30.0)))
    ke = kinetic_energy(sim.state, INERTIA)
    print(f"water: |dE| max {worst:.3e} J, swing energy {swing_j:.4f} J, KE end {ke:.4f} J, "
          f"pitch range {math.degrees(min(pitches)):.1f}..{math.degrees(max(pitches)):.1f}")
    assert max(pitches) - min(pitches) > math.radians(20.0)  # buoyancy torque swung it
    # 1e-4 of the energy exchanged (swing plus sinking, about 0.5 J) as an absolute bound
    assert worst < 1e-4 * (swing_j + ke)


# --- 8. convergence across a crossing ------------------------------------------------------------

def crossing_schedule(t: float) -> float:
    """Below hover in air (sinks at about 1.9 m/s^2), cut just before the lower rotors meet the
    surface so the vehicle falls through it, then barely spinning (below the 0.70 N net weight).
    """
    return 0.45 if t < 0.52 else 0.002


def run_crossing(substeps: int) -> Simulator:
    sim = Simulator(CFG, start_ned_m=(*WATER_NE, -0.6), seed=3, rate_hz=RATE,
                    substeps=substeps)
    for k in range(int(2.5 * RATE)):
        sim.step([crossing_schedule(k / RATE)] * 8, True)
    return sim


def quat_angle_deg(a, b) -> float:
    dot = abs(sum(x * y for x, y in zip(a, b, strict=True)))
    return math.degrees(2.0 * math.acos(min(1.0, dot)))


def test_convergence_across_the_surface():
    ref = run_crossing(8)
    # the run really crossed: from 0.6 m altitude to about 0.5 m depth
    assert 0.4 < ref.state[2] < 0.7
    pos_err, att_err = {}, {}
    for sub in (1, 2, 4):
        sim = run_crossing(sub)
        pos_err[sub] = math.dist(sim.state[:3], ref.state[:3])
        att_err[sub] = quat_angle_deg(sim.state[6:10], ref.state[6:10])
        print(f"substeps {sub}: position error {pos_err[sub] * 1000:.3f} mm, "
              f"attitude error {att_err[sub]:.4f} deg (vs substeps 8)")
    # the 400 Hz frame alone is good to 1 cm and 0.5 deg through the crossing
    assert pos_err[1] < 0.01
    assert att_err[1] < 0.5
    assert pos_err[1] > pos_err[2] > pos_err[4]
    assert att_err[1] > att_err[2] > att_err[4]


# --- 9. rotor heights from the full pose ---------------------------------------------------------

def test_rotor_depths_under_pitch():
    pitch = math.radians(70.0)
    sim = sim_at(0.0, Effects(ideal_motors=True), pitch_rad=pitch)
    v = CFG.values
    d, gap, arm_z = v["arm_length_m"], v["column_gap_m"], v["arm_z_m"]
    expected = []
    for r in vehicles.load().rotors:  # motor order; hubs on the coaxial arms
        a = math.atan2(r.pos_frd_m[1], r.pos_frd_m[0])
        x = d * math.cos(a)
        z = arm_z - gap / 2 if r.layer == "upper" else arm_z + gap / 2
        # pitch about body y (nose up): a body vector (x, y, z) has world down -x sin + z cos
        expected.append(-x * math.sin(pitch) + z * math.cos(pitch))
    depths = sim.body.rotor_depths_m()
    for got, want in zip(depths, expected, strict=True):
        assert got == pytest.approx(want, abs=1e-12)
    # PHYSICS.md: at 70 degrees the rotors span about +-0.23 m vertically
    assert max(depths) == pytest.approx(0.23, abs=0.005)
    assert min(depths) == pytest.approx(-0.23, abs=0.005)

    band = M.surface_band_m
    wet, _ = sim.body.rotor_media(0.0)
    dry = [i for i, z in enumerate(depths) if z < -band]
    sunk = [i for i, z in enumerate(depths) if z > band]
    assert sorted(dry + sunk) == list(range(8))  # at 70 deg every hub is clear of the band
    assert all(wet[i] == 0.0 for i in dry) and all(wet[i] == 1.0 for i in sunk)
    assert all(M.rotors[i].pos_frd_m[0] > 0 for i in dry)  # the front arms are up

    # one frame with the paper's motors: dry rotors give air thrust, sunk ones water thrust
    c = 0.02
    sim.step([c] * 8, True)
    rep = sim.rotors()
    w = c * M.omega_max_air_rad_s
    for i in dry:
        assert rep.wet[i] == 0.0
        assert rep.thrust_n[i] == pytest.approx(M.k_t_m4 * M.rho_air_kg_m3 * w * w, rel=1e-9)
    for i in sunk:
        assert rep.wet[i] == 1.0
        assert rep.thrust_n[i] == pytest.approx(M.k_t_m4 * M.rho_water_kg_m3 * w * w, rel=1e-9)


def test_band_thrust_reaches_the_body():
    """Inside the band a rotor's density blends with the C1 ramp 3x^2 - 2x^3, and the thrust the
    rotor report shows is the force the body feels (level, at rest, drag and extras off)."""
    band = M.surface_band_m
    z_lower = 0.5 * CFG.values["column_gap_m"]
    fx = Effects(ideal_motors=True, ventilation=False, drag=False, added_mass=False,
                 contact=False)
    sim = sim_at(-0.03 - z_lower, fx)  # lower hubs 3 cm above the surface, inside the band
    c = 0.05
    sim.step([c] * 8, True)
    rep = sim.rotors()
    w = c * M.omega_max_air_rad_s
    x = (-0.03 + band) / (2 * band)
    ramp = x * x * (3 - 2 * x)
    for r in M.rotors:
        rho = M.rho_air_kg_m3 if r.upper else (
            M.rho_air_kg_m3 + ramp * (M.rho_water_kg_m3 - M.rho_air_kg_m3))
        assert rep.thrust_n[r.index] == pytest.approx(M.k_t_m4 * rho * w * w, rel=1e-6)
    buoy = M.rho_water_kg_m3 * G * M.displaced_volume_m3 * sim.body.immersion
    want = G - (buoy + sum(rep.thrust_n)) / M.mass_kg
    # the body moves 2e-5 m in the frame, changing the blend by < 0.1%
    assert sim.accel_ned_m_s2[2] == pytest.approx(want, abs=0.01)
    assert 0.0 < sim.body.immersion < 1.0


# --- 10. the motor spike and the throttle cut ----------------------------------------------------

def lower_rotor_crossing(cut: bool) -> dict[str, float]:
    """Sink on 0.47 (below hover) from 0.5 m altitude (lower rotors 0.41 m above the water),
    motors spun up first while the vehicle is held. The lower rotors meet the surface at about
    0.87 m/s. With `cut` each rotor's command is 0 while its hub is within 2 cm of the band or
    deeper, as the autopilot's per-rotor cut does.
    """
    cmd = 0.47
    band = M.surface_band_m
    sim = sim_at(-0.5, Effects(), seed=2)
    held = list(sim.body.state)
    for _ in range(120):  # 0.3 s on the stand: rotors at speed, ESC settled
        sim.step([cmd] * 8, True)
        sim.body.state = list(held)
    out = {"current": -math.inf, "thrust": 0.0, "force": 0.0, "entry_speed": math.nan}
    entered = False
    for _ in range(int(1.2 * RATE)):
        near = [z > -band - 0.02 for z in sim.body.rotor_depths_m()]
        if any(near) and not entered:
            entered = True
            out["entry_speed"] = sim.state[5]
        sim.step([0.0 if cut and near[i] else cmd for i in range(8)], True)
        if entered:  # from the first rotor reaching the band on: the crossing
            rep = sim.rotors()
            out["current"] = max(out["current"], max(rep.current_a))
            out["thrust"] = max(out["thrust"], max(rep.thrust_n))
            out["force"] = max(out["force"], -specific_force_frd(sim)[2])
    return out


def test_motor_spike_and_throttle_cut():
    imax = CFG.values["motor_current_max_a"]
    hover_thrust = M.mass_kg * G / 8  # 2.45 N per rotor
    a = lower_rotor_crossing(cut=False)
    b = lower_rotor_crossing(cut=True)
    print(f"no cut: {a}\ncut:    {b}")
    assert a["entry_speed"] == pytest.approx(b["entry_speed"])
    # A: a lower rotor at air speed meets water: current pinned at the ESC limit, thrust several
    # times hover, and the vehicle is thrown back (upward specific force of several g)
    assert a["current"] == pytest.approx(imax, rel=1e-6)
    assert a["thrust"] >= 3 * hover_thrust
    # B: cut before the band: no current or thrust spike (the spinning-down rotors still give
    # up to about 2.6x hover as they enter at 0.87 m/s; the cut margin is only 2 cm)
    assert b["current"] < 0.2 * imax
    assert a["current"] >= 3 * b["current"]
    assert b["thrust"] < 3 * hover_thrust
    assert a["force"] >= 3 * b["force"]


def test_rotor_leaving_water_over_speeds():
    cmd = 0.03  # 23.2 rad/s, the water operating speed
    sim = sim_at(0.6, Effects(), seed=2)
    held = list(sim.body.state)
    for _ in range(int(2 * RATE)):  # held under water (58 N of thrust would lift it)
        sim.step([cmd] * 8, True)
        sim.body.state = list(held)
    w_cmd = cmd * M.omega_max_air_rad_s
    assert sim.motors.omega_rad_s[0] == pytest.approx(w_cmd, rel=0.005)  # settled in water
    s = list(sim.body.state)
    s[2] = -5.0
    s[3:6] = [0.0, 0.0, 0.0]
    s[10:13] = [0.0, 0.0, 0.0]
    sim.body.state = s
    peak = []
    for _ in range(int(1.0 * RATE)):
        sim.step([cmd] * 8, True)
        peak.append(max(sim.motors.omega_rad_s))
    print(f"leaving the water: peak {max(peak):.1f} rad/s for {w_cmd:.2f} commanded, "
          f"after 1 s {sim.motors.omega_rad_s[0]:.2f}")
    # the integrator still holds the water load's duty: the unloaded rotor races
    assert max(peak) > 1.3 * w_cmd
    for w in sim.motors.omega_rad_s:
        assert w == pytest.approx(w_cmd, rel=0.02)


def test_energy_conserved_with_added_mass_in_water():
    """Kirchhoff's equations: with added mass and no losses, 1/2 v.M.v + 1/2 w.I.w is constant
    while the body translates and tumbles (neutrally buoyant, so no potential energy)."""
    cfg = load_config(overrides={"g_water_m_s2": 0.0})
    m = cfg.model
    sim = Simulator(cfg, start_ned_m=(*WATER_NE, 1.5), seed=1,
                    effects=Effects(drag=False, angular_damping=False, contact=False,
                                    buoyancy_torque=False))
    s = sim.body.state
    s[3], s[10], s[11], s[12] = 1.0, 0.3, 1.0, -0.2
    scale = 1.0 + m.added_inertia

    def energy(s: list[float]) -> float:
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(*s[6:10])
        vn, ve, vd = s[3:6]
        vb = (r00 * vn + r10 * ve + r20 * vd, r01 * vn + r11 * ve + r21 * vd,
              r02 * vn + r12 * ve + r22 * vd)
        kin = sum(0.5 * (m.mass_kg + a) * v * v for a, v in zip(m.added_mass_kg, vb, strict=True))
        return kin + 0.5 * scale * sum(i * w * w for i, w in zip(INERTIA, s[10:13], strict=True))

    e0 = energy(sim.state)
    worst = 0.0
    for _ in range(800):
        sim.step(OFF, False)
        worst = max(worst, abs(energy(sim.state) / e0 - 1.0))
    assert worst < 1e-6
    # the anisotropic added mass makes the world velocity wander (Munk moment, w x M v)
    assert abs(sim.state[4]) + abs(sim.state[5]) > 1e-3


# --- 16. torque signs through the actuators, and a hop off the pad -------------------------------

@pytest.mark.parametrize("rotors, axis, sign", [
    ((0, 1, 4, 5), 11, +1),  # front arms harder: nose up (+q)
    ((0, 3, 5, 6), 10, -1),  # right arms (45 and 135 deg) harder: right side up (-p)
    ((0, 2, 4, 6), 12, +1),  # CCW rotors harder: their reaction yaws the body clockwise (+r)
])
def test_actuator_torque_signs(rotors, axis, sign):
    for ideal in (True, False):
        sim = sim_at(-20.0, effects=Effects(ideal_motors=ideal))
        run(sim, [HOVER_CMD] * 8, 200)
        cmd = [HOVER_CMD + (0.02 if i in rotors else 0.0) for i in range(8)]
        run(sim, cmd, 20)
        assert sign * sim.state[axis] > 1e-3, (ideal, sim.state[10:13])
        others = [a for a in (10, 11, 12) if a != axis]
        assert all(abs(sim.state[a]) < 0.05 * abs(sim.state[axis]) for a in others)


def test_hop_off_the_pad_and_land_back():
    sim = Simulator(CFG, seed=1)
    start = list(sim.state)
    run(sim, [0.6] * 8, 300)  # 0.75 s at 1.44 x hover thrust
    assert sim.state[2] < start[2] - 0.3
    run(sim, OFF, 1600)  # motors off: it falls back onto the deck and settles
    s = sim.state
    assert abs(s[2] - start[2]) < 0.005  # feet on the deck again (small sag)
    assert abs(s[0]) < 0.05 and abs(s[1]) < 0.05
    assert math.sqrt(s[3] ** 2 + s[4] ** 2 + s[5] ** 2) < 0.01
    roll, pitch, _ = euler_321(*s[6:10])
    assert abs(math.degrees(roll)) < 1.0 and abs(math.degrees(pitch)) < 1.0
