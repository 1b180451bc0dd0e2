"""The fast paths are the same physics as the general one, only cheaper."""

import math
import random

from sim.dynamics import Effects, RigidBody, initial_state
from sim.model import load_config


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
