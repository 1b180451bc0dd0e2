"""The benchmark's hook on the tick: with a stage timer, each tick reports its estimator,
allocation and modes-and-control wall seconds; without one, the tick reads no clock."""

import pytest

import autopilot.loop as loop
from autopilot.loop import Autopilot, load_values
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run

STAGES = ("estimator", "allocation", "modes and control")


def test_each_tick_reports_its_three_stages():
    sim = Simulator(load_config(), seed=4)
    ap = Autopilot(load_values())
    got: list[tuple[str, float]] = []
    ap.stage_timer = lambda stage, s: got.append((stage, s))
    run(sim, ap, 1.2)  # booting on the ground: disarmed, nothing to allocate
    assert len(got) == 3 * 480 and {name for name, _ in got} == set(STAGES)
    assert all(s >= 0.0 for _, s in got) and all(s == 0.0 for n, s in got if n == STAGES[1])
    c = ap.commander
    assert c.arm(ap.state).ok and c.takeoff(1.0, ap.state).ok
    got.clear()
    run(sim, ap, 1.0)  # flying: the allocation runs every tick
    spent = {name: [s for n, s in got if n == name] for name in STAGES}
    assert all(len(x) == 400 for x in spent.values())
    assert all(s > 0.0 for s in spent["allocation"][-100:])
    assert -sim.state[2] > 0.3  # it flew, timed


def test_without_a_timer_the_tick_reads_no_clock(monkeypatch):
    def no_clock() -> float:
        raise AssertionError("perf_counter read without a stage timer")
    monkeypatch.setattr(loop, "perf_counter", no_clock)
    sim = Simulator(load_config(), seed=4)
    ap = Autopilot(load_values())
    run(sim, ap, 1.2)
    assert ap.commander.arm(ap.state).ok and ap.commander.takeoff(1.0, ap.state).ok
    run(sim, ap, 0.5)
    ap.stage_timer = lambda _stage, _s: None
    with pytest.raises(AssertionError, match="perf_counter"):
        run(sim, ap, 0.01)
