"""Controller step responses on ideal plants (pure, time passed in), with the default gains of
both media: rise, overshoot, settling, and the integrators removing a steady disturbance."""

import math

import pytest

from autopilot.control.attitude import AttitudeController, AttitudeGains
from autopilot.control.gains import blend, water_values
from autopilot.control.horizontal import HorizontalGains, PositionController
from autopilot.control.vertical import HeightController, VerticalGains
from autopilot.loop import load_values
from hauv.frames import euler_321, quat_from_euler, quat_integrate

V = load_values()
W = water_values(V)
POS_DT = 1.0 / V["POS_LOOP_HZ"]


def step_stats(t, y, target):
    rise = next((ti for ti, yi in zip(t, y, strict=True) if yi >= 0.9 * target), math.inf)
    over = max(y) - target
    settled = next((t[k] for k in range(len(y))
                    if all(abs(yy - target) <= 0.05 * target for yy in y[k:])), math.inf)
    return rise, over, settled


@pytest.mark.parametrize("medium", ["air", "water"])
def test_height_step_and_a_steady_disturbance(medium):
    """A double integrator (the thrust feed-forward cancels the weight) with a 0.5 m/s^2
    unmodelled push down: 1 m step."""
    gains = VerticalGains.from_values(V if medium == "air" else W)
    ctl = HeightController(gains)
    h = climb = 0.0
    t, y = [], []
    for k in range(int(15.0 / POS_DT)):
        a = ctl.update(POS_DT, 1.0, h, climb) - 0.5
        climb += a * POS_DT
        h += climb * POS_DT
        t.append(k * POS_DT)
        y.append(h)
    rise, over, settled = step_stats(t, y, 1.0)
    print(f"{medium}: rise {rise:.2f} s, overshoot {over * 100:.0f} %, settled {settled:.1f} s")
    assert rise < 2.5 and over < 0.25 and settled < 10.0
    assert abs(y[-1] - 1.0) < 0.01  # the integrator carries the disturbance


@pytest.mark.parametrize("medium", ["air", "water"])
def test_attitude_step_on_a_rigid_body(medium):
    """20 deg pitch step on the body of Table I's inertia (the rate loop every 400 Hz frame,
    the attitude loop at ATT_LOOP_HZ), torque applied as asked."""
    vals = V if medium == "air" else W
    ctl = AttitudeController(AttitudeGains.from_values(vals))
    inertia = (V["ixx_kg_m2"], V["iyy_kg_m2"], V["izz_kg_m2"])
    q, w = list(quat_from_euler(0.0, 0.0, 0.3)), [0.0, 0.0, 0.0]
    q_sp = quat_from_euler(0.0, math.radians(20.0), 0.3)
    dt, every = 1.0 / 400.0, round(400.0 / V["ATT_LOOP_HZ"])
    sp = (0.0, 0.0, 0.0)
    t, y = [], []
    for k in range(800):
        if k % every == 0:
            sp = ctl.rate_setpoint(tuple(q), q_sp)
        tau = ctl.rate_torque(dt, tuple(w), sp)
        w = [wi + ti / ii * dt for wi, ti, ii in zip(w, tau, inertia, strict=True)]
        q = quat_integrate(q, tuple(w), dt)
        roll, pitch, yaw = euler_321(*q)
        t.append(k * dt)
        y.append(math.degrees(pitch))
        assert abs(math.degrees(roll)) < 0.5 and abs(yaw - 0.3) < 0.01  # no cross-coupling
    rise, over, settled = step_stats(t, y, 20.0)
    print(f"{medium}: rise {rise:.2f} s, overshoot {over:.1f} deg, settled {settled:.2f} s")
    assert rise < 0.6 and over < 3.0 and settled < 1.5


def test_position_step_is_speed_limited_and_settles():
    ctl = PositionController(HorizontalGains.from_values(V))
    p = v = 0.0
    t, y, speeds = [], [], []
    for k in range(int(20.0 / POS_DT)):
        a, _ = ctl.update(POS_DT, (5.0, 0.0), (p, 0.0), (v, 0.0))
        v += a * POS_DT
        p += v * POS_DT
        t.append(k * POS_DT)
        y.append(p)
        speeds.append(v)
    rise, over, settled = step_stats(t, y, 5.0)
    assert max(speeds) <= V["VEL_MAX_M_S"] * 1.1  # the speed limit
    assert over < 0.3 and settled < 10.0 and abs(y[-1] - 5.0) < 0.02


def test_blend_is_air_at_zero_water_at_one():
    air, water = VerticalGains.from_values(V), VerticalGains.from_values(W)
    assert blend(air, water, 0.0) == air and blend(air, water, 1.0) == water
    half = blend(air, water, 0.5)
    assert half.hgt_kp == pytest.approx(0.5 * (air.hgt_kp + water.hgt_kp))


def test_what_a_tilt_buys_in_air_and_under_water():
    from autopilot.outer import horizontal_authority, slew_tilt, thrust_direction
    v = load_values()
    g_air, tilt_air, m_air = horizontal_authority(v, 0.0)
    assert g_air == pytest.approx(v["g_air_m_s2"]) and m_air == pytest.approx(v["mass_kg"])
    assert tilt_air == pytest.approx(math.radians(v["TILT_MAX_DEG"]))
    g_w, tilt_w, m_w = horizontal_authority(v, 1.0)
    # weight less buoyancy (0.7 N) over the mass with its added mass (3.5 kg): 0.2 m/s^2
    assert 0.15 < g_w < 0.25 and 3.0 < m_w < 4.0
    assert tilt_w == pytest.approx(math.radians(v["TILT_MAX_DEG_W"]))
    # in the air: a minus gravity, as before; under water the depth first
    assert thrust_direction(1.0, 0.0, 2.0, g_air, 1.0, 0.0) == (1.0, 0.0, -(g_air + 2.0))
    ratio = v["mass_kg"] / m_w
    assert thrust_direction(0.1, 0.0, 0.0, g_w, ratio, 1.0) == (0.1, 0.0, -g_w)  # hovering
    n, _, d = thrust_direction(0.1, 0.0, -0.5 * g_w / ratio, g_w, ratio, 1.0)  # half of it
    assert n == pytest.approx(0.05) and d == -g_w
    assert thrust_direction(0.1, 0.0, -2.0, g_w, ratio, 1.0)[:2] == (0.0, 0.0)  # sinking: level
    # slewed at the rate; level at once
    rate, dt = math.radians(10.0), 0.02
    assert slew_tilt((0.0, 0.0), (1.0, 0.0), rate, dt) == (pytest.approx(rate * dt), 0.0)
    assert slew_tilt((0.5, 0.0), (0.0, 0.0), rate, dt) == (0.0, 0.0)
    assert slew_tilt((0.1, 0.0), (0.1 + 1e-4, 0.0), rate, dt) == (0.1 + 1e-4, 0.0)
