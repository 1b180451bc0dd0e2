"""The fast paths are the same physics (or the same link) as the general one, only cheaper."""

import math
import random

from autopilot.link import telemetry
from autopilot.loop import Autopilot, load_values
from sim.dynamics import Effects, RigidBody, initial_state
from sim.model import load_config
from sim.simulator import Simulator
from tests.helpers.flight import run


def test_free_flight_derivative_equals_the_general_one():
    model = load_config().model
    rng = random.Random(3)
    for effects in (Effects(), Effects(drag=False, angular_damping=False, gyroscopic=False)):
        body = RigidBody(model, effects, [0.0] * 8, initial_state((0.0, 0.0, -5.0)))
        for _ in range(50):
            body.set_rotors([rng.uniform(0, 773) for _ in range(8)],
                            [rng.uniform(-0.3, 0.3) for _ in range(8)])
            q = [rng.gauss(0, 1) for _ in range(4)]
            qn = math.sqrt(sum(x * x for x in q))
            s = ([rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-30, -model.reach_m)]
                 + [rng.uniform(-5, 5) for _ in range(3)] + [x / qn for x in q]
                 + [rng.uniform(-3, 3) for _ in range(3)])
            fast, general = body._deriv_air(s, 0.0), body.deriv(s, 0.0)
            assert all(math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-12)
                       for a, b in zip(fast, general, strict=True))


def test_rotor_loads_fast_paths_equal_the_band_formula():
    model = load_config().model
    for depth in (-5.0, 5.0):
        body = RigidBody(model, Effects(), [0.0] * 8, initial_state((5.0, 5.0, depth)))
        wet, load = body.rotor_loads(0.0)
        wet2, factor = body.rotor_media(0.0)
        rho = model.rho_air_kg_m3 if depth < 0 else model.rho_water_kg_m3
        assert wet == wet2 == [0.0 if depth < 0 else 1.0] * 8
        assert load == [model.k_q_m5 * rho * f for f in factor]


# ---------------------------------------------------------------- the link's fast paths

def test_streams_due_at_once_give_what_each_streams_own_time_gives(monkeypatch):
    """Streams.due skips a tick that no stream is due in: the streams built at each tick are
    the ones a check of each stream's own due time finds (a twin whose skip is defeated),
    through interval changes."""
    ap = Autopilot(load_values())
    run(Simulator(load_config(), seed=2), ap, 1.0)
    built: list[int] = []

    def spy(mid: int):
        def build(_ap) -> list:
            built.append(mid)
            return []
        return build

    for mid, (hz, _) in list(telemetry.STREAMS.items()):
        monkeypatch.setitem(telemetry.STREAMS, mid, (hz, spy(mid)))
    streams, every = telemetry.Streams(), telemetry.Streams()
    rng = random.Random(3)
    for k in range(4000):
        now = k * 0.0025
        if rng.random() < 0.003:
            mid = rng.choice(list(telemetry.STREAMS))
            interval = rng.choice([-1, 0, 1e5, 2.5e3])
            for s in (streams, every):
                s.set_interval(mid, interval)
        if rng.random() < 0.001:
            rate, on = rng.choice([0.0, 20.0]), rng.random() < 0.8
            for s in (streams, every):
                s.set_all(rate, on)
        built.clear()
        every.next_due_s = -math.inf  # checks each stream's time at every tick
        every.due(ap, now)
        want = list(built)
        built.clear()
        streams.due(ap, now)
        assert built == want, (k, built, want)
