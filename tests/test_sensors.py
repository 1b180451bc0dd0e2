"""Sensors of the simulator core (pressure, GPS, IMU noise, the frame output) and the parameter
declarations."""

from __future__ import annotations

import math

import numpy as np
import pytest

import params
from sim.dynamics import Effects
from sim.hil import HilCodec
from sim.model import load_config
from sim.sensors import GPS_FIX_3D, GPS_FIX_NONE, isa_pressure_hpa
from sim.simulator import Simulator
from tests.helpers.simhelpers import CFG, HOVER_CMD, OFF, RATE, G, M, run, sim_at

# --- 11. pressure --------------------------------------------------------------------------------

def test_pressure_air_water_and_continuity():
    v = CFG.values
    slp, surf_alt = v["sea_level_pressure_hpa"], v["surface_alt_amsl_m"]
    baro_z = v["baro_z_m"]
    p_surface = isa_pressure_hpa(surf_alt, slp)

    # sensor 10 m above the water (level: its depth is d + baro_z); noise 0.012 hPa 1-sigma
    sim = sim_at(-10.0 - baro_z, Effects())
    sim.step(OFF, False)
    assert sim.imu().abs_pressure_hpa == pytest.approx(isa_pressure_hpa(surf_alt + 10.0, slp),
                                                       abs=0.1)
    # sensor 1 m under water: hydrostatic, rho g h (98 hPa per m)
    sim = sim_at(1.0 - baro_z, Effects())
    sim.step(OFF, False)
    want = p_surface + M.rho_water_kg_m3 * G * 1.0 / 100.0
    assert sim.imu().abs_pressure_hpa == pytest.approx(want, abs=0.1)

    # crossing: carry the sensor from 10 cm above to 10 cm below at 1 mm per frame (0.4 m/s)
    sim = sim_at(-0.1 - baro_z, Effects())
    pres = []
    for k in range(201):
        s = sim.body.state
        s[2] = -0.1 - baro_z + 0.001 * k
        s[3:6] = [0.0, 0.0, 0.0]
        sim.step(OFF, False)
        pres.append(sim.imu().abs_pressure_hpa)
    steps = np.abs(np.diff(pres))
    print(f"pressure across the surface: largest frame-to-frame step {steps.max():.3f} hPa")
    # 1 mm of water is 0.098 hPa, plus noise; a jump at the surface would show as > 0.5 hPa
    assert steps.max() < 0.5
    # and every sample sits on the profile: ISA above, hydrostatic below (5 sigma of noise)
    for k, got in enumerate(pres):
        z = -0.1 + 0.001 * k  # sensor depth
        want = (p_surface + M.rho_water_kg_m3 * G * z / 100.0 if z > 0.0
                else isa_pressure_hpa(surf_alt - z, slp))
        assert got == pytest.approx(want, abs=5 * v["baro_noise_hpa"]), z
    assert pres[0] == pytest.approx(isa_pressure_hpa(surf_alt + 0.1, slp), abs=0.1)
    assert pres[100] == pytest.approx(p_surface, abs=0.1)
    assert pres[-1] == pytest.approx(p_surface + M.rho_water_kg_m3 * G * 0.1 / 100, abs=0.1)


# --- 12. GPS -------------------------------------------------------------------------------------

def gps_samples(sim: Simulator, frames: int, armed_cmd=None):
    out = []
    for _ in range(frames):
        sim.step(armed_cmd or OFF, armed_cmd is not None)
        g = sim.gps()
        if g is not None:
            out.append((sim.time_s, g))
    return out


def test_gps_fix_in_air_none_under_water_and_reacquire():
    period = 1.0 / CFG.values["gps_rate_hz"]
    sim = sim_at(-30.0, Effects(ideal_motors=True))
    air = gps_samples(sim, int(2 * RATE), [HOVER_CMD] * 8)
    times = [t for t, _ in air]
    assert len(air) in (20, 21)  # 10 Hz over 2 s
    assert np.allclose(np.diff(times[1:]), period, atol=1e-9)
    assert all(g.fix_type == GPS_FIX_3D and g.lat_e7 != 0 and g.lon_e7 != 0 for _, g in air)

    sim = sim_at(1.0, Effects())
    water = gps_samples(sim, int(1 * RATE))
    assert len(water) in (10, 11)
    assert np.allclose(np.diff([t for t, _ in water][1:]), period, atol=1e-9)
    assert all(g.fix_type == GPS_FIX_NONE and g.lat_e7 == 0 and g.lon_e7 == 0
               for _, g in water)

    # lift the antenna out of the water (high enough to fall for 3 s without landing)
    t_out = sim.time_s
    s = sim.body.state
    s[2] = -60.0
    s[3:6] = [0.0, 0.0, 0.0]
    after = gps_samples(sim, int(3 * RATE))
    assert len(after) in (30, 31)  # still 10 Hz
    first_fix = next(t for t, g in after if g.fix_type == GPS_FIX_3D)
    assert all(g.fix_type == GPS_FIX_3D for t, g in after if t >= first_fix)
    reacq = CFG.values["gps_reacquire_s"]
    print(f"fix back {first_fix - t_out:.3f} s after surfacing (gps_reacquire_s {reacq})")
    # the first tick after surfacing starts the clock; ticks are 0.1 s apart
    assert first_fix - t_out == pytest.approx(reacq, abs=0.15)


# --- 13. sensor determinism and noise ------------------------------------------------------------

def imu_run(seed: int, frames: int = 200):
    sim = sim_at(-30.0, Effects(), seed=seed)
    out = []
    for k in range(frames):
        sim.step([0.3 + 0.2 * math.sin(k / 20.0)] * 8, True)
        out.append(sim.imu())
    return out


def test_sensors_deterministic_by_seed():
    a, b, c = imu_run(7), imu_run(7), imu_run(8)
    assert a == b
    assert a != c
    assert sum(x.accel_frd_m_s2 != y.accel_frd_m_s2 for x, y in zip(a, c, strict=True)) > 190


def test_imu_noise_level_in_free_fall():
    v = CFG.values
    sim = sim_at(-200.0, Effects(drag=False), seed=11)  # free fall: true specific force 0
    acc, gyro = [], []
    for _ in range(800):
        sim.step(OFF, False)
        smp = sim.imu()
        acc.append(smp.accel_frd_m_s2)
        gyro.append(smp.gyro_frd_rad_s)
    acc, gyro = np.array(acc), np.array(gyro)
    sa = v["imu_accel_noise_m_s2_rthz"] * math.sqrt(RATE)
    sg = v["imu_gyro_noise_rad_s_rthz"] * math.sqrt(RATE)
    print(f"accel std {acc.std(axis=0, ddof=1)} (expected {sa:.4f}), gyro std "
          f"{gyro.std(axis=0, ddof=1)} (expected {sg:.5f})")
    # 800 samples estimate a std to 2.5% (1 sigma); the bias walk adds < 3%: 20% is ample
    for k in range(3):
        assert acc[:, k].std(ddof=1) == pytest.approx(sa, rel=0.2)
        assert gyro[:, k].std(ddof=1) == pytest.approx(sg, rel=0.2)
    # the mean is the turn-on bias (1-sigma 0.03 m/s^2, 3e-3 rad/s): 5 sigma
    assert np.all(np.abs(acc.mean(axis=0)) < 5 * v["imu_accel_bias_init_m_s2"])
    assert np.all(np.abs(gyro.mean(axis=0)) < 5 * v["imu_gyro_bias_init_rad_s"])


# --- 14. parameters ------------------------------------------------------------------------------

def test_param_errors_name_the_parameter():
    with pytest.raises(params.ParamError, match="mass_kg"):
        load_config(overrides={"mass_kg": -1})
    with pytest.raises(params.ParamError, match="no_such_param"):
        load_config(overrides={"no_such_param": 1.0})
    with pytest.raises(params.ParamError, match="g_water_m_s2"):
        load_config(overrides={"g_water_m_s2": "heavy"})


def test_table_i_values():
    v = CFG.values
    table_i = {
        "mass_kg": 2.00, "iyy_kg_m2": 3.46e-2, "k_t_m4": 1.34e-5, "arm_length_m": 0.3,
        "drag_coefficient": 0.8, "area_m2": 6.16e-2, "rho_air_kg_m3": 1.225,
        "rho_water_kg_m3": 999.97, "g_air_m_s2": 9.81, "g_water_m_s2": 0.35,
        "omega_max_air_rad_s": 773.1, "omega_max_water_rad_s": 23.25,
        "kp1": 1.50, "kd1": -1.70, "kp2": 1.00, "kd2": -0.84,
    }
    for name, want in table_i.items():
        assert v[name] == want, name
    # and the model uses them
    assert (M.mass_kg, M.iyy_kg_m2, M.k_t_m4, M.g_m_s2) == (2.0, 3.46e-2, 1.34e-5, 9.81)
    assert (M.rho_air_kg_m3, M.rho_water_kg_m3) == (1.225, 999.97)
    assert M.cd_area_m2 == pytest.approx(0.8 * 6.16e-2, rel=1e-12)
    assert (M.omega_max_air_rad_s, M.omega_max_water_rad_s) == (773.1, 23.25)
    for r in M.rotors:
        assert math.hypot(r.pos_frd_m[0], r.pos_frd_m[1]) == pytest.approx(0.3, abs=1e-12)
    assert M.displaced_volume_m3 * 1000 == pytest.approx(1.93, abs=0.005)  # litres


# --- 15. battery and magnetometer ----------------------------------------------------------------

def test_battery_sags_under_load_and_drains():
    hover = sim_at(-20.0)
    full = sim_at(-20.0)
    run(hover, [HOVER_CMD] * 8, 400)
    run(full, [1.0] * 8, 400)
    b_h, b_f = hover.battery, full.battery
    ocv = b_h.open_circuit_v()
    # terminal voltage = OCV - R I: more current, more sag
    assert b_h.voltage_v == pytest.approx(ocv - b_h.resistance_ohm * b_h.current_a, abs=1e-9)
    assert b_f.current_a > 4 * b_h.current_a
    assert b_f.voltage_v < b_h.voltage_v - 0.5
    # coulomb counting: at steady hover, 1 s more draws current * 1 s; soc follows capacity
    before, soc0 = b_h.consumed_mah, b_h.soc
    run(hover, [HOVER_CMD] * 8, 400)
    assert b_h.consumed_mah - before == pytest.approx(b_h.current_a / 3.6, rel=0.01)
    assert soc0 - b_h.soc == pytest.approx((b_h.consumed_mah - before) * 3.6
                                           / b_h.capacity_as, rel=1e-6)
    assert b_f.soc < b_h.soc
    # an almost empty pack gives a lower voltage for the same load
    low = Simulator(load_config(overrides={"battery_soc_initial": 0.05}),
                    start_ned_m=(5.0, 5.0, -20.0), seed=1)
    run(low, [HOVER_CMD] * 8, 400)
    assert low.battery.voltage_v < b_h.voltage_v - 1.0


def test_magnetometer_follows_heading():
    vals = CFG.values
    incl = math.radians(vals["mag_inclination_deg"])
    decl = math.radians(vals["mag_declination_deg"])
    h = vals["mag_intensity_gauss"] * math.cos(incl)
    down = vals["mag_intensity_gauss"] * math.sin(incl)
    for yaw_deg in (0.0, 90.0, -135.0):
        sim = Simulator(CFG, start_ned_m=(5.0, 5.0, -20.0), seed=2,
                        yaw_rad=math.radians(yaw_deg), effects=Effects(drag=False))
        mags = []
        for _ in range(200):
            sim.step(OFF, False)
            mags.append(sim.imu().mag_frd_gauss)
        mx, my, mz = (float(np.mean([m[i] for m in mags])) for i in range(3))
        # the horizontal field seen in the body turns opposite to the heading
        a = decl - math.radians(yaw_deg)
        assert mx == pytest.approx(h * math.cos(a), abs=2e-3)
        assert my == pytest.approx(h * math.sin(a), abs=2e-3)
        assert mz == pytest.approx(down, abs=2e-3)


def test_battery_collapses_past_empty():
    sim = Simulator(load_config(overrides={"battery_soc_initial": 0.0}),
                    start_ned_m=(5.0, 5.0, -20.0), seed=1)
    run(sim, [HOVER_CMD] * 8, 400)
    v_early = sim.battery.voltage_v
    sim.battery.soc = -0.1  # 300 mAh past empty
    run(sim, [HOVER_CMD] * 8, 40)
    assert sim.battery.voltage_v < v_early - 3.0  # about 1 V per cell lower


# --- 16. one frame's output ----------------------------------------------------------------------

def test_step_samples_the_frame_once_and_packing_draws_nothing():
    sim = sim_at(-10.0, Effects())
    with pytest.raises(RuntimeError):
        sim.output  # noqa: B018 - nothing is sampled before the first step
    out = sim.step(OFF, False)
    assert sim.output is out and sim.imu() is out.imu and sim.gps() is out.gps
    assert out.frame == 1 and out.time_usec == out.imu.time_usec == 2500
    bias = list(sim.sensors.gyro_bias)
    datagram = HilCodec().frame(out)
    assert HilCodec().frame(out) == datagram  # a function of the frame alone
    assert sim.sensors.gyro_bias == bias and sim.output is out and sim.imu() is out.imu


def test_the_noise_stream_does_not_depend_on_what_is_read():
    """A sim whose every frame is packed and one never read give the same frames."""
    read, unread = sim_at(-10.0, Effects(), seed=9), sim_at(-10.0, Effects(), seed=9)
    codec = HilCodec()
    for k in range(100):
        codec.frame(read.step(OFF, False))
        if k % 7 == 6:
            run(unread, OFF, 7)
            assert unread.output == read.output


def test_reports_come_at_their_decimated_rates():
    sim = Simulator(CFG, seed=1, truth_rate_hz=50.0)
    outs = [sim.step(OFF, False) for _ in range(400)]

    def due(kind: str) -> list[int]:
        return [o.frame for o in outs if getattr(o, kind) is not None]

    assert due("esc") == list(range(4, 401, 4))  # 100 Hz
    assert due("battery") == list(range(40, 401, 40))  # 10 Hz
    assert due("truth") == list(range(8, 401, 8))  # 50 Hz
    assert due("gps") == [1, *range(40, 401, 40)]  # 10 Hz from the first frame
    last = outs[-1]
    assert last.truth is not None and last.truth.pos_ned_m == tuple(sim.state[:3])
    assert last.truth.rotors == sim.rotors()
    assert last.battery is not None and last.battery.voltage_v == sim.battery.voltage_v
    none = Simulator(CFG, seed=1, truth_rate_hz=0.0)
    assert all(none.step(OFF, False).truth is None for _ in range(40))


def test_stage_timers_report_each_stage_by_name():
    sim, codec = sim_at(-10.0, Effects()), HilCodec()
    calls: list[tuple[str, float]] = []
    sim.stage_timer = codec.stage_timer = lambda stage, s: calls.append((stage, s))
    codec.decode(codec.frame(sim.step(OFF, False)))
    assert [c[0] for c in calls] == ["physics", "sensors", "sim encode", "sim decode"]
    assert all(0.0 <= s < 1.0 for _, s in calls)


def test_a_held_vehicle_stays_put_and_reads_rest_until_let_go():
    sim = sim_at(-10.0, Effects())
    sim.held = True
    start = list(sim.state)
    run(sim, OFF, 40)
    assert sim.state == start and sim.accel_ned_m_s2 == (0.0, 0.0, 0.0)
    assert sim.imu().accel_frd_m_s2[2] == pytest.approx(-G, abs=0.2)
    sim.held = False
    run(sim, OFF, 40)
    assert sim.state[2] > start[2] + 0.01  # let go, it falls
