"""The estimate a dive starts from: GPS velocity feedback to the attitude, and the water's drag
on the whole speed. Pure: synthetic sensors, time as an argument."""

import math

from autopilot.estimation.attitude import AttitudeFilter, AttitudeParams
from autopilot.estimation.gps_accel import GpsAccel
from autopilot.estimation.horizontal import HorizontalFilter, HorizontalParams
from autopilot.messages import GpsFix
from hauv.frames import euler_321, quat_from_euler, rotation

G = 9.81
DT = 1.0 / 400
MAG_NED = (0.2, 0.0, 0.4)
HOME = (47.0, 8.0)


def attitude(vel_tilt: float, acc_aided: float) -> AttitudeFilter:
    f = AttitudeFilter(AttitudeParams(0.3, 0.0, 0.15, 0.5, 0.0, G, 0.0, vel_tilt, acc_aided))
    f.initialised = True
    return f


def body(q, v_ned):
    """A NED vector in body FRD axes for the attitude q."""
    r = rotation(*q)
    return tuple(r[i] * v_ned[0] + r[3 + i] * v_ned[1] + r[6 + i] * v_ned[2] for i in range(3))


def fly(att: AttitudeFilter, pitch_of_t, seconds: float):
    """A multirotor pitching by pitch_of_t(t) (rad), its thrust alone accelerating it north
    (g tan pitch), GPS velocity perfect at 10 Hz: the largest pitch error (deg) over the last
    half, and the last north velocity error (m/s)."""
    hor = HorizontalFilter(HorizontalParams(1.0), HOME)
    acc = GpsAccel()
    v_n, worst, t = 0.0, 0.0, 0.0
    n = round(seconds / DT)
    for k in range(n):
        t = k * DT
        th = pitch_of_t(t)
        q = quat_from_euler(0.0, th, 0.0)
        a_n = -G * math.tan(th)  # nose down (pitch < 0) accelerates north
        rate = (pitch_of_t(t + 1e-4) - pitch_of_t(t - 1e-4)) / 2e-4
        if k % 40 == 0:
            fix = GpsFix(t, True, (v_n, 0.0, 0.0), HOME[0], HOME[1])
            acc.gps(fix)
            hor.gps(fix)
        f = body(q, (a_n, 0.0, -G))
        est = att.update(DT, (0.0, rate, 0.0), f, body(q, MAG_NED), acc.at(t),
                         hor.velocity_innovation(t))
        hor.predict(DT, est.quat, f)
        v_n += a_n * DT
        if k > n // 2:
            worst = max(worst, abs(math.degrees(euler_321(*est.quat)[1] - th)))
    return worst, hor.vel_ne_m_s[0] - v_n


def braking(t: float) -> float:
    """Out and back over a dive point: 15 degrees nose down, then 9 up, every 4 s."""
    return math.radians(-15.0 * math.sin(math.pi * t / 2.0) if t % 4.0 < 2.0
                        else 9.0 * math.sin(math.pi * (t - 2.0) / 2.0))


def test_the_attitude_follows_a_braking_tilt_with_gps_velocity_feedback():
    lag_old, dv_old = fly(attitude(0.0, 1.0), braking, 40.0)
    lag_new, dv_new = fly(attitude(0.5, 0.0), braking, 40.0)
    # the accelerometer pulled towards the lagging GPS-differenced acceleration: degrees
    assert lag_old > 0.5
    assert lag_new < 0.2 * lag_old
    assert abs(dv_new) < 0.01


def test_a_tilt_error_at_rest_is_removed_by_the_gps_velocity():
    att = attitude(0.5, 0.0)
    att.q = list(quat_from_euler(0.0, math.radians(1.0), 0.0))  # 1 degree off, at rest
    err, dv = fly(att, lambda t: 0.0, 20.0)
    assert err < 0.05 and abs(dv) < 0.005
    att = attitude(0.0, 0.0)  # no feedback and no levelling: it stays, and so does the drift
    att.q = list(quat_from_euler(0.0, math.radians(1.0), 0.0))
    err, dv = fly(att, lambda t: 0.0, 20.0)
    assert err > 0.9 and abs(dv) > 0.1


def test_the_water_damps_horizontal_motion_by_the_whole_speed():
    p = HorizontalParams(1.0, model_tau_s=1e-9, drag_n_s2_m2=24.6, mass_water_kg=3.55)

    def after(climb: float) -> float:
        h = HorizontalFilter(p, HOME)
        h.vel_ne_m_s = [0.05, 0.0]
        for _ in range(400):
            h.model(DT, (0.0, 0.0), True, climb)
        return h.vel_ne_m_s[0]

    k = p.drag_n_s2_m2 / p.mass_water_kg
    # drifting alone: 1 / (1 + k v0 t); rising at 0.6 m/s: nearly exp(-k 0.6 t)
    assert math.isclose(after(0.0), 0.05 / (1.0 + k * 0.05), rel_tol=0.02)
    assert math.isclose(after(0.6), 0.05 * math.exp(-k * 0.6), rel_tol=0.1)
