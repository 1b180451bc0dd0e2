"""The 6-DOF simulator against an independent integration of the paper's 2-D model, eqs 29-31.

With the effects beyond the paper switched off (ideal motors, no added mass, no angular damping,
buoyancy at the CG, no ventilation, no contact) and symmetric left/right inputs, our 6-DOF
vehicle moves in the north-down plane and must follow

    X'' = sin(theta) T / m - 1/2 rho C_d A |v| X' / m                      (29)
    Z'' = -g + cos(theta) T / m - 1/2 rho C_d A |v| Z' / m                (30)
    theta'' = 2 K_T d sqrt(2)/2 rho (-w1^2 - w2^2 + w3^2 + w4^2) / I_yy  (31)

with T = 2 K_T rho (w1^2 + w2^2 + w3^2 + w4^2). The drag is the paper's F_d written as a force
opposing the velocity. Map: paper X = north n, paper Z = altitude -d, paper theta = -(our
pitch): our pitch is nose up positive and tilts the thrust toward -north, the paper's theta
tilts it toward +X. Paper rotors 1, 2 are the front arms' upper and lower rotors, 3, 4 the rear
arms' (each stands for the pair on the two arms, hence 2 K_T). In air rho = rho_air and
g = g_air; fully submerged rho = rho_water and g = g_water (Table I), which our sim reaches as
gravity minus buoyancy at the CG.
"""

from __future__ import annotations

import math

import pytest

import vehicles
from hauv.frames import euler_321
from sim.dynamics import Effects
from sim.model import load_config
from sim.simulator import Simulator

CFG = load_config()
M = CFG.model
V = CFG.values
RATE = 400.0
DT = 1.0 / RATE
PAPER_FX = Effects(gyroscopic=False, added_mass=False, angular_damping=False, drag=True,
                   buoyancy_torque=False, ventilation=False, contact=False, ideal_motors=True)
NE = (5.0, 5.0)  # clear of the launch pad (contact is off anyway)

# Tolerances. Both sides hold the same rotor speeds per 1/400 s frame (zero-order hold), so the
# only differences are our fixed-step RK4 (truncation about 1e-9 m over these runs) and the
# reference's rtol 1e-10. 0.1 mm and 0.005 deg are 20x tighter than 2 mm / 0.05 deg and still
# leave four orders of magnitude for rounding; a wrong sign, lever arm, density or pair factor
# shows as centimetres and degrees.
POS_TOL_M = 1e-4
ANG_TOL_DEG = 5e-3


def paper_rotor_groups() -> dict[int, list[int]]:
    """Motor indices behind each of the paper's omega_1..4, from the rotor table."""
    groups: dict[int, list[int]] = {1: [], 2: [], 3: [], 4: []}
    for r in vehicles.load().rotors:
        angle = math.degrees(math.atan2(r.pos_frd_m[1], r.pos_frd_m[0]))
        if abs(round(angle, 9)) == 45.0:  # front arms (body x > 0)
            key = 1 if r.layer == "upper" else 2
        elif abs(round(angle, 9)) == 135.0:  # rear arms
            key = 3 if r.layer == "upper" else 4
        else:
            raise AssertionError(f"unexpected arm angle {angle}")
        groups[key].append(r.number - 1)
    return groups


GROUPS = paper_rotor_groups()


def test_rotor_groups_match_the_paper():
    for key, idx in GROUPS.items():
        assert len(idx) == 2
        front = key in (1, 2)
        for i in idx:
            r = M.rotors[i]
            assert (r.pos_frd_m[0] > 0) == front
            assert r.upper == (key in (1, 3))
            # lever arm of eq 31: d sqrt(2)/2 along body x
            assert abs(r.pos_frd_m[0]) == pytest.approx(V["arm_length_m"] * math.sqrt(0.5),
                                                        rel=1e-12)
        # one rotor on each side: symmetric inputs give no roll; opposite spins, no yaw
        a, b = (M.rotors[i] for i in idx)
        assert a.pos_frd_m[1] == pytest.approx(-b.pos_frd_m[1], rel=1e-12)
        assert a.spin_z == -b.spin_z


def bump(t: float, t0: float, t1: float) -> float:
    """sin^2 pulse: 0 outside [t0, t1], 1 in the middle."""
    if t <= t0 or t >= t1:
        return 0.0
    return math.sin(math.pi * (t - t0) / (t1 - t0)) ** 2


def air_speeds(t: float) -> tuple[float, float, float, float]:
    """Rotor speeds (rad/s) of the paper's rotors 1..4: climb and sink around hover, a pitch-up
    then back, and later a pitch-down then back; upper and lower differ."""
    base = 386.5 * (1.0 + 0.04 * math.sin(2.0 * math.pi * t / 3.0))
    # front faster: nose up in our frame (paper theta decreases)
    pitch = 10.0 * (bump(t, 0.3, 0.6) - bump(t, 0.6, 0.9) - bump(t, 1.6, 1.9)
                    + bump(t, 1.9, 2.2) - 0.5 * bump(t, 2.4, 2.7))
    return (base + pitch + 3.0, base + pitch - 3.0, base - pitch + 3.0, base - pitch - 3.0)


def water_speeds(t: float) -> tuple[float, float, float, float]:
    """Water speeds near the 2.55 rad/s that holds the 0.70 N net weight."""
    base = 2.6 * (1.0 + 0.3 * math.sin(2.0 * math.pi * t / 4.0))
    pitch = 0.8 * (bump(t, 0.2, 0.6) - bump(t, 0.6, 1.0) - bump(t, 1.8, 2.2)
                   + bump(t, 2.2, 2.6) + 0.5 * bump(t, 3.0, 3.5))
    return (base + pitch + 0.2, base + pitch - 0.2, base - pitch + 0.2, base - pitch - 0.2)


def paper_rhs(rho: float, g: float, w: tuple[float, float, float, float]):
    m, k_t, iyy = V["mass_kg"], V["k_t_m4"], V["iyy_kg_m2"]
    lever = V["arm_length_m"] * math.sqrt(2.0) / 2.0
    drag_k = 0.5 * rho * V["drag_coefficient"] * V["area_m2"]
    w1, w2, w3, w4 = (x * x for x in w)
    thrust = 2.0 * k_t * rho * (w1 + w2 + w3 + w4)
    theta_dd = 2.0 * k_t * lever * rho * (-w1 - w2 + w3 + w4) / iyy

    def rhs(_t, y):
        _, _, th, vx, vz, om = y
        sp = math.hypot(vx, vz)
        return [vx, vz, om,
                math.sin(th) * thrust / m - drag_k * sp * vx / m,
                -g + math.cos(th) * thrust / m - drag_k * sp * vz / m,
                theta_dd]

    return rhs


def compare(speeds, rho: float, g: float, start_d: float, seconds: float,
            pitch0_rad: float = 0.0, depth_range=None) -> None:
    from scipy.integrate import solve_ivp  # here, not at collection (each xdist worker's)

    wmax = M.omega_max_air_rad_s
    sim = Simulator(CFG, start_ned_m=(*NE, start_d), seed=5, rate_hz=RATE, effects=PAPER_FX,
                    pitch_rad=pitch0_rad)
    y = [NE[0], -start_d, -pitch0_rad, 0.0, 0.0, 0.0]  # X, Z, theta and their rates
    worst_pos = worst_ang = worst_sym = 0.0
    theta_seen = []
    for k in range(int(round(seconds * RATE))):
        t0 = k * DT
        w = speeds(t0)  # held for the frame on both sides
        controls = [0.0] * 8
        for key, idx in GROUPS.items():
            for i in idx:
                controls[i] = w[key - 1] / wmax
        sim.step(controls, True)
        sol = solve_ivp(paper_rhs(rho, g, w), (t0, t0 + DT), y, method="DOP853",
                        rtol=1e-10, atol=1e-12)
        assert sol.success
        y = sol.y[:, -1].tolist()

        s = sim.state
        roll, pitch, yaw = euler_321(*s[6:10])
        theta_seen.append(y[2])
        worst_pos = max(worst_pos, abs(s[0] - y[0]), abs(-s[2] - y[1]))
        worst_ang = max(worst_ang, math.degrees(abs(-pitch - y[2])))
        worst_sym = max(worst_sym, abs(roll), abs(yaw), abs(s[1] - NE[1]))
        if depth_range is not None:
            assert depth_range[0] < s[2] < depth_range[1], "left the medium"
        else:
            assert s[2] < -M.reach_m, "left the air"
    print(f"rho {rho}: X {y[0]:.4f} Z {y[1]:.4f} theta {math.degrees(y[2]):.3f} deg; "
          f"worst position error {worst_pos:.2e} m, angle {worst_ang:.2e} deg, "
          f"roll/yaw/east {worst_sym:.1e}; theta range "
          f"{math.degrees(min(theta_seen)):.1f}..{math.degrees(max(theta_seen)):.1f} deg")
    # the inputs really pitched it both ways and moved it
    assert max(theta_seen) > math.radians(5.0) and min(theta_seen) < -math.radians(5.0)
    assert worst_pos < POS_TOL_M
    assert worst_ang < ANG_TOL_DEG
    # planar: symmetric inputs leave roll, yaw and east exactly at rest (rounding only)
    assert worst_sym < 1e-9


def test_planar_air_matches_paper_equations():
    compare(air_speeds, M.rho_air_kg_m3, V["g_air_m_s2"], start_d=-30.0, seconds=3.0)


def test_planar_water_matches_paper_equations():
    # fully submerged means every hull element and rotor is deeper than the reach (0.42 m)
    compare(water_speeds, M.rho_water_kg_m3, V["g_water_m_s2"], start_d=1.5, seconds=4.0,
            pitch0_rad=math.radians(-8.0),
            depth_range=(M.reach_m, M.floor_depth_m - M.reach_m))
