"""The simulator's hot loops give, float for float, what their plain transcriptions give: the
ESC and motor step (every branch: the duty and current limits, braking to a stop within a
step, the integrator's anti-wind-up, a bank at rest told to stay so; the stop needs a negative
load, the fluid driving the rotor: with loads >= 0 it cannot be reached) and the battery's step
(through empty and while charging), over random inputs. The transcriptions below are the loops
as they were written before they were made faster (494ce81)."""

from __future__ import annotations

import math
import random

import pytest

from sim.battery import Battery, ocv_cell_v
from sim.model import load_config
from sim.motors import MotorBank, MotorParams


def _motors_reference(mb: MotorBank, cmd, load_k, v_bus: float, dt: float) -> float:
    omega, cur, torque, duty_l, integ = (mb.omega_rad_s, mb.current_a, mb.torque_nm, mb.duty,
                                         mb._integ)
    v = v_bus if v_bus > 1e-3 else 1e-3
    bus = 0.0
    for mp, ix in mb._groups:
        ke, res, imax, kp, ki, ir = (mp.ke_v_s_rad, mp.resistance_ohm, mp.current_max_a,
                                     mp.kp, mp.ki, mp.inertia_kg_m2)
        kv_r = ke * v / res
        for i in ix:
            w_cmd = cmd[i]
            k = load_k[i]
            w = omega[i]
            err = w_cmd - w
            if w_cmd <= 0.0:
                integ[i] = 0.0
            u = ke * w_cmd / v + kp * err + integ[i]
            u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            a = dt * k
            b = ir + dt * ke * ke / res
            c = ir * w + dt * kv_r * u
            w1 = 2.0 * c / (b + math.sqrt(b * b + 4.0 * a * c)) if c > 0.0 else 0.0
            i_m = (u * v - ke * w1) / res
            limited = False
            if i_m > imax or i_m < -imax:
                limited = True
                i_m = imax if i_m > 0.0 else -imax
                c = ir * w + dt * ke * i_m
                if c > 0.0:
                    w1 = 2.0 * c / (ir + math.sqrt(ir * ir + 4.0 * a * c))
                else:
                    w1 = 0.0
                    i_m = -ir * w / (dt * ke) if dt > 0.0 else 0.0
            if w_cmd > 0.0 and not limited and (0.0 < u < 1.0 or (u >= 1.0) == (err < 0.0)):
                integ[i] += ki * err * dt
            if limited:
                u = (res * i_m + ke * w1) / v
                u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)
            omega[i] = w1
            cur[i] = i_m
            torque[i] = ke * i_m
            duty_l[i] = u
            bus += u * i_m
    mb.bus_current_a = bus
    return bus


def _state(mb: MotorBank) -> list:
    return [list(mb.omega_rad_s), list(mb.current_a), list(mb.torque_nm), list(mb.duty),
            list(mb._integ), mb.bus_current_a]


def test_the_motor_step_is_its_transcription_float_for_float():
    rng = random.Random(5)
    cfg = load_config(vehicle_file="hydrone")  # two rotor types: two groups of constants
    mps = [MotorParams.of(r.type, cfg.values) for r in cfg.model.rotors]
    branches = set()
    for case in range(400):
        scale = rng.choice((1.0, 1e-3, 30.0))  # tiny inertia and long steps: braking stops
        ps = [MotorParams(p.ke_v_s_rad, p.resistance_ohm, p.current_max_a * rng.choice((1, 0.1)),
                          p.kp, p.ki, p.inertia_kg_m2 * scale) for p in mps]
        fast, plain = MotorBank(ps), MotorBank(ps)
        fast._integ[:] = plain._integ[:] = [rng.uniform(-0.5, 1.5) for _ in ps]
        fast.omega_rad_s[:] = plain.omega_rad_s[:] = [rng.uniform(0.0, 900.0) for _ in ps]
        stopped = case % 7 == 0  # at rest, told to stay so: the bank's shortcut
        if stopped:
            fast.omega_rad_s[:] = plain.omega_rad_s[:] = [rng.choice((0.0, -0.0)) for _ in ps]
            fast.current_a[:] = plain.current_a[:] = [rng.uniform(-5, 5) for _ in ps]
        for _ in range(5):
            cmd = [rng.choice((0.0, -1.0, rng.uniform(0.0, 900.0))) for _ in ps]
            if stopped:
                cmd = [rng.choice((0.0, -0.0)) for _ in ps]
            # a negative load (the fluid driving the rotor) is the only way to the branch
            # that brakes a rotor to a stop within the step
            load = [rng.choice((1e-7, 1e-4, rng.uniform(0.0, 1e-3), -rng.uniform(0.0, 1e-3)))
                    for _ in ps]
            v = rng.choice((16.8, 0.0, rng.uniform(1.0, 25.0)))
            dt = rng.choice((0.0025, 0.01, 0.0))
            try:
                bus = fast.step(cmd, load, v, dt)
            except ValueError:  # a negative load's square root: both refuse it
                with pytest.raises(ValueError):
                    _motors_reference(plain, cmd, load, v, dt)
                break
            assert bus == _motors_reference(plain, cmd, load, v, dt)
            assert repr(_state(fast)) == repr(_state(plain)), case
            branches.update((c < 0.0, abs(c) >= p.current_max_a, w == 0.0)
                            for c, w, p in zip(fast.current_a, fast.omega_rad_s, ps))
    # both current limits, and a rotor braked to a stop within the step
    assert {(False, True, False), (True, True, False)} <= branches
    assert (True, False, True) in branches


def _battery_reference(b: Battery, load_a: float, dt: float) -> float:
    i = load_a + b.avionics_a
    b.current_a = i
    b.soc = max(-1.0, min(1.0, b.soc - i * dt / b.capacity_as))
    b.consumed_mah += i * dt / 3.6
    v = b.cells * ocv_cell_v(b.soc, b.ocv_table, b.empty_slope_v) - b.resistance_ohm * i
    b.voltage_v = v if v > 0.0 else 0.0
    b.energy_j += b.voltage_v * i * dt
    return b.voltage_v


def test_the_battery_step_is_its_transcription_through_empty_and_charging():
    cfg = load_config()
    values = {**cfg.values, "battery_capacity_mah": 10.0}
    fast, plain = (Battery(values, cfg.battery_ocv_cell_v) for _ in range(2))
    rng = random.Random(2)
    socs = []
    for k in range(6000):
        load = rng.uniform(-40.0, 60.0) if k % 3 else rng.choice((0.0, 500.0, -500.0))
        assert fast.step(load, 0.0025) == _battery_reference(plain, load, 0.0025)
        assert repr(vars_of(fast)) == repr(vars_of(plain))
        socs.append(fast.soc)
    assert min(socs) == -1.0 and max(socs) == 1.0 and any(-1.0 < s < 0.0 for s in socs)


def vars_of(b: Battery) -> tuple:
    return b.soc, b.voltage_v, b.current_a, b.consumed_mah, b.energy_j
