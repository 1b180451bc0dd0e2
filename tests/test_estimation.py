"""The autopilot's estimators on the simulator's seeded sensors, against the sim's truth."""

import math

import pytest

import params
from autopilot.estimation.attitude import AttitudeFilter, AttitudeParams
from autopilot.estimation.height import HeightFilter, HeightParams
from hauv.frames import euler_321
from sim.model import load_config
from sim.simulator import Simulator

HOVER = 0.49994
DT = 1.0 / 400


def values(**overrides) -> dict:
    v = {}
    for name in ("vehicle", "world", "autopilot"):
        v.update({n: d.value for n, d in params.load(name).items()})
    v.update(overrides)
    return v


def angle_err_deg(a: float, b: float) -> float:
    return abs(math.degrees((a - b + math.pi) % (2 * math.pi) - math.pi))


def fly(sim: Simulator, att: AttitudeFilter, hgt: HeightFilter | None, commands, frames: int,
        check=None, hold: int = 0) -> None:
    """Step the sim and feed its sensor samples to the filters, frame by frame. For the first
    `hold` frames the vehicle is held still where it started (booted in the hand)."""
    start = list(sim.state)
    for k in range(frames):
        cmd, armed = commands(k)
        if k < hold:
            sim.body.state = list(start)
        sim.step(cmd, armed)
        imu = sim.imu()
        est = att.update(DT, imu.gyro_frd_rad_s, imu.accel_frd_m_s2, imu.mag_frd_gauss)
        h = hgt.update(DT, est.quat, imu.accel_frd_m_s2, imu.abs_pressure_hpa) if hgt else None
        if check:
            check(k, est, h)


@pytest.mark.parametrize("yaw_deg", [0.0, 75.0, -150.0])
def test_attitude_aligns_at_rest_and_tracks_the_gyro_bias(yaw_deg):
    cfg = load_config()
    sim = Simulator(cfg, seed=4, yaw_rad=math.radians(yaw_deg))  # on the pad
    att = AttitudeFilter(AttitudeParams.from_values(values()))
    fly(sim, att, None, lambda k: ([0.0] * 8, False), 400 * 20)
    roll, pitch, yaw = euler_321(*att.q)
    t_roll, t_pitch, t_yaw = euler_321(*sim.state[6:10])
    # at rest an accelerometer bias cannot be told from tilt: level to within the bias's tilt
    ab_x, ab_y, _ = sim.sensors.accel_bias
    assert angle_err_deg(roll, t_roll) < math.degrees(abs(ab_y) / cfg.model.g_m_s2) + 0.1
    assert angle_err_deg(pitch, t_pitch) < math.degrees(abs(ab_x) / cfg.model.g_m_s2) + 0.1
    assert angle_err_deg(yaw, t_yaw) < 1.0
    true_bias = sim.sensors.gyro_bias
    # roll and pitch: within 0.2 mrad/s or 30 % of the true bias, whichever is larger; yaw is
    # observed only through the noisy magnetometer (and tilt error turns into heading error at
    # 66.6 deg inclination), so after 20 s it is known to about 1.5 mrad/s only
    for b, t in zip(att.bias[:2], true_bias[:2], strict=True):
        assert abs(b - t) < max(2e-4, 0.3 * abs(t)), (att.bias, true_bias)
    assert abs(att.bias[2] - true_bias[2]) < 1.5e-3



@pytest.mark.parametrize("seed", [3, 6])
def test_the_gyro_bias_is_calibrated_at_rest_in_the_first_second(seed):
    """EST_GYRO_CAL_S of averaging at rest gives the bias at once (seed 3's turn-on bias is
    10 mrad/s, which the integral alone still had 30 % of after 10 s); readiness waits for it;
    a vehicle moving meanwhile starts the average again."""
    sim = Simulator(load_config(), seed=seed)
    att = AttitudeFilter(AttitudeParams.from_values(values()))
    cal_s = values()["EST_GYRO_CAL_S"]
    seen: list[bool] = []
    fly(sim, att, None, lambda k: ([0.0] * 8, False), round(400 * cal_s) + 20,
        check=lambda k, est, h: seen.append(att.ready))
    assert not any(seen[:round(400 * cal_s) - 2]) and seen[-1]
    for b, t in zip(att.bias, sim.sensors.gyro_bias, strict=True):
        assert abs(b - t) < 5e-4, (att.bias, sim.sensors.gyro_bias)
    moved = AttitudeFilter(AttitudeParams.from_values(values()))
    still = (0.0, 0.0, 0.0)
    for k in range(round(400 * cal_s) - 10):  # a knock 0.1 s before the end: again from it
        gyro = (0.3, 0.0, 0.0) if k == round(400 * cal_s) - 50 else still
        moved.update(DT, gyro, (0.0, 0.0, -9.81), (0.2, 0.0, 0.4))
    assert not moved.ready


def test_attitude_follows_a_rolling_and_pitching_vehicle():
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, -20.0), seed=5)
    att = AttitudeFilter(AttitudeParams.from_values(values()))
    # held still for a second (the filter levels itself on 1 g), then hovering
    fly(sim, att, None, lambda k: ([HOVER] * 8, True), 400, hold=400)
    assert att.initialised
    right = (0, 3, 5, 6)
    front = (0, 1, 4, 5)

    def commands(k: int):
        phase = (k // 60) % 4  # 0.15 s each: roll right, roll back, pitch up, pitch back
        cmd = [HOVER] * 8
        for i in range(8):
            if phase == 0 and i in right:
                cmd[i] -= 0.01
            if phase == 1 and i in right:
                cmd[i] += 0.01
            if phase == 2 and i in front:
                cmd[i] += 0.01
            if phase == 3 and i in front:
                cmd[i] -= 0.01
        return cmd, True

    worst = [0.0]
    moved = [0.0]

    def check(k, est, _h):
        r, p, y = euler_321(*est.quat)
        tr, tp, ty = euler_321(*sim.state[6:10])
        moved[0] = max(moved[0], abs(math.degrees(tr)), abs(math.degrees(tp)))
        worst[0] = max(worst[0], angle_err_deg(r, tr), angle_err_deg(p, tp), angle_err_deg(y, ty))

    fly(sim, att, None, commands, 240 * 2, check)
    assert moved[0] > 3.0  # the manoeuvre did tilt it
    # the accelerometer sees thrust, not gravity, while the tilted vehicle accelerates: the
    # complementary filter leans towards level by about Kp times the tilt-seconds
    assert worst[0] < 1.0


def test_height_through_the_surface_is_continuous_and_tracks_truth():
    start_up_m = 0.6
    v = values(EST_BOOT_DH_M=start_up_m - 0.23)
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, -start_up_m), seed=6)
    att = AttitudeFilter(AttitudeParams.from_values(v))
    hgt = HeightFilter(HeightParams.from_values(v))
    errs_air, errs_water, est_h = [], [], []
    flips = []

    def check(k, est, h):
        truth = -sim.state[2]
        est_h.append(h.height_m)
        (errs_air if truth > 0.3 else errs_water if truth < -0.5 else []).append(
            abs(h.height_m - truth))
        flips.append(h.sensor_in_water)

    # motors off: it drops into the water and sinks at its terminal speed
    # held at 0.6 m for the boot calibration, then let go with the motors off: it drops in
    fly(sim, att, hgt, lambda k: ([0.0] * 8, False), 400 * 7, check, hold=400)
    assert -sim.state[2] < -0.8  # ended well under water
    assert max(errs_air) < 0.15  # air: pressure noise is about 0.1 m
    assert max(errs_water[200:]) < 0.03  # water: 816 times the resolution
    assert max(abs(b - a) for a, b in zip(est_h, est_h[1:])) < 0.02  # no jump at the surface
    assert not any(flips[:400]) and all(flips[-400:])  # dry while held, wet at the end


def test_height_on_the_pad_after_a_hop():
    v = values()
    sim = Simulator(load_config(), seed=7)
    att = AttitudeFilter(AttitudeParams.from_values(v))
    hgt = HeightFilter(HeightParams.from_values(v))
    errs = []
    hop = range(400, 700)  # after the 1 s boot calibration on the pad
    fly(sim, att, hgt, lambda k: ([0.6] * 8 if k in hop else [0.0] * 8, k in hop), 400 * 5,
        lambda k, est, h: errs.append(abs(h.height_m + sim.state[2])))
    assert hgt.ready
    assert max(errs) < 0.2
    assert sum(errs[-400:]) / 400 < 0.03  # back on the pad


def test_heading_error_is_corrected_by_the_magnetometer():
    from hauv.frames import quat_from_euler

    sim = Simulator(load_config(), seed=4)
    att = AttitudeFilter(AttitudeParams.from_values(values()))
    fly(sim, att, None, lambda k: ([0.0] * 8, False), 10)
    att.q = list(quat_from_euler(0.0, 0.0, math.radians(10.0)))  # 10 degrees off
    errs = []
    fly(sim, att, None, lambda k: ([0.0] * 8, False), 400 * 8,
        lambda k, est, h: errs.append(angle_err_deg(euler_321(*est.quat)[2],
                                                    euler_321(*sim.state[6:10])[2])))
    assert errs[400] < 7.0  # falling after a second
    assert max(errs[-400:]) < 3.0


def test_an_absurd_pressure_reading_is_not_fused():
    """One broken barometer sample (the sim-link fuzz sent 3.4e38 hPa) must not throw the
    height to 1e21 m: outside a high mountain to 5 m below the pool floor it is not fused."""
    from autopilot.estimation.height import HeightFilter, HeightParams
    from autopilot.loop import load_values
    h = HeightFilter(HeightParams.from_values(load_values()))
    level, rest = (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -9.81)
    for _ in range(800):
        h.update(0.0025, level, rest, 1010.0)
    before = h.height_m
    for bad in (3.4e38, -1e30, 1e12, 0.0):
        est = h.update(0.0025, level, rest, bad)
        assert abs(est.height_m - before) < 0.01 and math.isfinite(est.climb_m_s)
    assert h.unfused_s == 0.01  # the failsafes are told (FS_EKF_S)
    h.update(0.0025, level, rest, 1010.0)
    assert h.unfused_s == 0.0


def held_height_bias_m(fold: float, noise_hpa: float, cg_up_m: float, seconds: float = 60.0,
                       seed: int = 3) -> float:
    """The height filter's mean error (m) with the sensor held still, the CG cg_up_m above
    the surface, level, on seeded white pressure noise of noise_hpa (1 sigma)."""
    import random
    v = values(EST_BARO_FOLD=fold)
    hp = HeightParams.from_values(v)
    f = HeightFilter(hp)
    rnd = random.Random(seed)
    g, p_s = hp.g_m_s2, 1010.0

    def reading(sensor_up_m: float) -> float:
        rho = hp.rho_air_kg_m3 if sensor_up_m > 0.0 else hp.rho_water_kg_m3
        return p_s - rho * g * sensor_up_m / 100.0 + noise_hpa * rnd.gauss(0.0, 1.0)

    boot_sensor = hp.boot_height_m - hp.baro_frd_m[2]
    for _ in range(int((hp.cal_s + 0.1) / DT)):
        f.update(DT, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -g), reading(boot_sensor))
    f.p_surface_hpa = p_s  # the boot's own averaging error aside: the folding alone
    f.height_m, f.climb_m_s = cg_up_m, 0.0
    errs = []
    for k in range(int(seconds / DT)):
        est = f.update(DT, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -g),
                       reading(cg_up_m - hp.baro_frd_m[2]))
        if k * DT > 5.0:
            errs.append(est.height_m - cg_up_m)
    return sum(errs) / len(errs)


@pytest.mark.parametrize("cg_up_m", [-0.03, 0.0])
def test_pressure_noise_at_the_surface_is_not_folded_into_a_height_bias(cg_up_m):
    """The CG 3 cm under (the sensor, 5 cm above it, 2 cm in the air) or at the surface: a
    noisy reading pushed past the surface pressure was read with the water's density, so the
    noise above counted and the noise below hardly did, and the estimate sat high (at three
    times the declared noise, 0.12 m: a dive stalled at the surface believing it was in the
    air). Read in the estimate's medium for EST_BARO_FOLD sigmas past the surface, it is
    within 1 cm at the declared noise and 5 cm at three times it."""
    declared = values()["baro_noise_hpa"]
    old = held_height_bias_m(0.0, 3 * declared, cg_up_m)
    new_declared = held_height_bias_m(values()["EST_BARO_FOLD"], declared, cg_up_m)
    new_noisy = held_height_bias_m(values()["EST_BARO_FOLD"], 3 * declared, cg_up_m)
    print(f"CG {cg_up_m:+.2f} m: bias at 3x noise {old:+.3f} m read in the reading's medium, "
          f"{new_noisy:+.3f} m folded back; {new_declared:+.3f} m at the declared noise")
    assert old > 0.08  # the bias the campaign found
    assert abs(new_declared) < 0.01 and abs(new_noisy) < 0.05
