"""A rotor's medium from its ESC telemetry (speed and current), on the simulator's motors."""

import pytest

from autopilot.estimation.medium import MediumParams, RotorLoadMedium
from autopilot.loop import load_values
from autopilot.messages import EscTelemetry
from sim.model import load_config
from sim.simulator import Simulator


def telemetry(sim: Simulator) -> EscTelemetry:
    r = sim.rotors()
    return EscTelemetry(sim.time_s, r.omega_rad_s, r.current_a)


def run(sim, est, cmd, frames, every=4, hold=None):
    out = []
    for k in range(frames):
        if hold is not None:
            sim.body.state = list(hold)
        sim.step(cmd, True)
        if k % every == 0:  # the ESC array comes at 100 Hz
            out.append(est.update(telemetry(sim)))
    return out


def test_load_tells_air_from_water():
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    air = Simulator(load_config(), start_ned_m=(5.0, 5.0, -20.0), seed=1)
    res = run(air, est, [0.49994] * 8, 400)
    assert all(w is False for w in res[-1].wet)
    assert res[-1].rho_kg_m3 == pytest.approx([1.225] * 8, rel=0.02)
    water = Simulator(load_config(), start_ned_m=(5.0, 5.0, 1.5), seed=1)
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    res = run(water, est, [0.03] * 8, 400, hold=list(water.state))
    assert all(w is True for w in res[-1].wet)
    assert res[-1].rho_kg_m3 == pytest.approx([999.97] * 8, rel=0.05)


def test_spin_up_transients_do_not_look_wet():
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, -20.0), seed=1)
    res = run(sim, est, [0.8] * 8, 200, every=1)  # current-limited spin-up from rest
    assert all(w is not True for r in res for w in r.wet)


def test_lower_rotors_read_wet_as_they_enter_the_water():
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, -0.2), seed=1)
    # held with the lower hubs 0.11 m under water and the upper ones 0.07 m above it
    hold = list(sim.state)
    hold[2] = 0.02
    cmd = [0.3] * 4 + [0.03] * 4
    res = run(sim, est, cmd, 400, hold=hold)
    assert res[-1].wet[:4] == (False,) * 4 and res[-1].wet[4:] == (True,) * 4


def test_a_dry_rotor_braking_and_spinning_up_never_reads_wet():
    # the breach's pattern: upper rotors dry at full speed, cut at once (braking at the ESC's
    # current limit), then commanded back up, the ESC array at 100 Hz as the sim sends it
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, -20.0), seed=1)
    hold = list(sim.state)
    res = run(sim, est, [0.9] * 8, 200, hold=hold)
    for cmd in ([0.0] * 8, [0.05] * 8, [0.9] * 8, [0.02] * 8, [0.5] * 8):
        res += run(sim, est, cmd, 60, hold=hold)
    assert all(w is not True for r in res for w in r.wet)
    told = [w for r in res for w in r.wet if w is not None]
    assert len(told) > 0.3 * 8 * len(res)  # in steady state it still says dry


def test_a_wet_rotor_reads_wet_through_its_own_transients():
    # lower rotors held under water, commanded up and down within the water speed limit
    est = RotorLoadMedium(MediumParams.from_values(load_values()))
    sim = Simulator(load_config(), start_ned_m=(5.0, 5.0, 1.5), seed=1)
    hold = list(sim.state)
    res = []
    for cmd in ([0.03] * 8, [0.0] * 8, [0.03] * 8, [0.027] * 8):
        res += run(sim, est, cmd, 80, hold=hold)
    assert all(w is not False for r in res for w in r.wet)
    assert sum(w is True for r in res for w in r.wet) > 0.5 * 8 * len(res)
