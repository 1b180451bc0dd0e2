"""X8 effectiveness and allocation (autopilot/mixing): per-rotor density, bounds, priorities."""

import math

import pytest

import params
from autopilot.mixing.allocation import Wrench, allocate
from autopilot.mixing.effectiveness import effectiveness
from autopilot.mixing.geometry import x8_geometry

V = {name: d.value for name, d in params.load("vehicle").items()}
KT, KQ = V["k_t_m4"], V["k_q_m5"]
RHO_A, RHO_W = V["rho_air_kg_m3"], V["rho_water_kg_m3"]
W_AIR, W_WATER = V["omega_max_air_rad_s"], V["omega_max_water_rad_s"]
GEOM = x8_geometry()
WEIGHT = V["mass_kg"] * V["g_air_m_s2"]
A = 0.3 / math.sqrt(2)  # arm length d at 45 degrees


def hand_x8(rho: list[float]) -> list[list[float]]:
    """The X8 matrix written out by hand from the motor table (FR FL RL RR upper, FL FR RR RL
    lower; CCW on 0, 2, 4, 6): rows thrust, roll (-y T), pitch (+x T), yaw (+K_Q for CCW)."""
    x = [A, A, -A, -A, A, A, -A, -A]
    y = [A, -A, -A, A, -A, A, A, -A]
    ccw = [1, -1, 1, -1, 1, -1, 1, -1]
    return [[KT * r for r in rho],
            [-yi * KT * r for yi, r in zip(y, rho, strict=True)],
            [xi * KT * r for xi, r in zip(x, rho, strict=True)],
            [c * KQ * r for c, r in zip(ccw, rho, strict=True)]]


@pytest.mark.parametrize("rho", [[RHO_A] * 8, [RHO_W] * 8, [RHO_A] * 4 + [RHO_W] * 4],
                         ids=["air", "water", "lower_wet"])
def test_effectiveness_matches_the_hand_computed_x8(rho):
    eff = effectiveness(GEOM, KT, KQ, rho)
    for got, want in zip(eff.rows(), hand_x8(rho), strict=True):
        assert got == pytest.approx(want, rel=1e-12, abs=1e-18)


def bounds(wmax: list[float], wmin: float = 0.0):
    return [wmin * wmin] * 8, [w * w for w in wmax]


def test_hover_in_air_is_table_i():
    eff = effectiveness(GEOM, KT, KQ, [RHO_A] * 8)
    out = allocate(eff, Wrench(WEIGHT, 0.0, 0.0, 0.0), *bounds([W_AIR] * 8))
    assert out.omega_rad_s == pytest.approx([386.5] * 8, abs=0.05)
    assert not out.saturation.any


def test_water_needs_816_times_less_omega_squared():
    eff = effectiveness(GEOM, KT, KQ, [RHO_W] * 8)
    out = allocate(eff, Wrench(0.70, 0.0, 0.0, 0.0), *bounds([W_WATER] * 8))
    assert out.omega_rad_s == pytest.approx([math.sqrt(0.70 / 8 / (KT * RHO_W))] * 8, rel=1e-6)


def test_mixed_media_and_a_cut_layer_still_meet_the_demand():
    demand = Wrench(WEIGHT, 0.3, -0.2, 0.05)
    rho = [RHO_A] * 4 + [RHO_W] * 4
    eff = effectiveness(GEOM, KT, KQ, rho)
    wmax = [W_AIR] * 4 + [W_WATER] * 4
    out = allocate(eff, demand, *bounds(wmax))
    assert not out.saturation.any
    assert [out.achieved.thrust_n, out.achieved.roll_nm, out.achieved.pitch_nm,
            out.achieved.yaw_nm] == pytest.approx([WEIGHT, 0.3, -0.2, 0.05], abs=1e-6)
    assert all(w <= m + 1e-9 for w, m in zip(out.omega_rad_s, wmax, strict=True))
    # the upper layer cut to zero (crossing): the lower four carry thrust and torques alone
    wmax_cut = [0.0] * 4 + [W_WATER] * 4
    cut = allocate(eff, demand, *bounds(wmax_cut))
    assert cut.omega_rad_s[:4] == (0.0, 0.0, 0.0, 0.0)
    assert cut.achieved.thrust_n == pytest.approx(WEIGHT, rel=1e-6)
    assert cut.achieved.yaw_nm == pytest.approx(0.05, abs=1e-6)


def test_yaw_gives_first_then_thrust_then_roll_pitch():
    eff = effectiveness(GEOM, KT, KQ, [RHO_A] * 8)
    lo, hi = bounds([W_AIR] * 8)
    # far too much yaw: thrust, roll and pitch are met, yaw is cut back but not to zero
    out = allocate(eff, Wrench(WEIGHT, 0.5, 0.5, 50.0), lo, hi)
    assert out.saturation.yaw and not out.saturation.roll_pitch
    assert out.achieved.thrust_n == pytest.approx(WEIGHT, rel=1e-6)
    assert (out.achieved.roll_nm, out.achieved.pitch_nm) == pytest.approx((0.5, 0.5), abs=1e-6)
    assert 0.0 < out.achieved.yaw_nm < 50.0
    # more thrust than the rotors have, with a roll demand: roll is kept, thrust gives
    out = allocate(eff, Wrench(5 * WEIGHT, 2.0, 0.0, 0.0), lo, hi)
    assert out.saturation.thrust_upper and not out.saturation.roll_pitch
    assert out.achieved.roll_nm == pytest.approx(2.0, abs=1e-6)
    assert WEIGHT < out.achieved.thrust_n < 4 * WEIGHT
    # a roll demand beyond any thrust level: roll and pitch are scaled, and it says so
    out = allocate(eff, Wrench(WEIGHT, 20.0, 0.0, 0.0), lo, hi)
    assert out.saturation.roll_pitch
    assert 0.0 < out.achieved.roll_nm < 20.0
    assert all(0.0 <= w <= W_AIR + 1e-9 for w in out.omega_rad_s)


def test_every_reachable_demand_is_met_exactly():
    """Random demands that some bounded u meets (we build them from one): the allocator must
    meet each, in mixed media and with rotors cut, and report no saturation."""
    import random

    rng = random.Random(5)
    cases = [([RHO_A] * 4 + [RHO_W] * 4, [W_AIR] * 4 + [W_WATER] * 4),
             ([RHO_A] * 7 + [RHO_W], [W_AIR] * 7 + [W_WATER]),
             ([RHO_A] * 8, [0.0] * 4 + [W_AIR] * 4)]
    for rho, wmax in cases:
        eff = effectiveness(GEOM, KT, KQ, rho)
        lo, hi = bounds(wmax)
        for _ in range(150):
            u = [rng.uniform(0.0, h) for h in hi]
            want = [sum(c * x for c, x in zip(row, u, strict=True)) for row in eff.rows()]
            out = allocate(eff, Wrench(*want), lo, hi)
            got = [out.achieved.thrust_n, out.achieved.roll_nm, out.achieved.pitch_nm,
                   out.achieved.yaw_nm]
            assert not out.saturation.any, (want, got)
            assert got == pytest.approx(want, rel=1e-5, abs=1e-7)
            assert all(a - 1e-6 <= x <= b + 1e-6 for x, a, b in zip(out.omega_sq, lo, hi,
                                                                    strict=True))


def test_zero_yaw_with_few_rotors_and_non_finite_demands():
    eff = effectiveness(GEOM, KT, KQ, [RHO_A] * 8)
    lo, hi = bounds([W_AIR] * 3 + [0.0] * 5)  # three rotors left
    out = allocate(eff, Wrench(WEIGHT, 0.0, 0.0, 0.0), lo, hi)  # must not raise
    assert all(w == 0.0 for w in out.omega_rad_s[3:])
    with pytest.raises(ValueError, match="non-finite"):
        allocate(eff, Wrench(WEIGHT, math.nan, 0.0, 0.0), *bounds([W_AIR] * 8))


def test_under_water_roll_priority_keeps_the_yaw_that_fits():
    eff = effectiveness(GEOM, KT, KQ, [RHO_W] * 8)
    lo, hi = bounds([W_WATER] * 8)
    out = allocate(eff, Wrench(0.70, 0.5, 0.0, 0.01), lo, hi)
    assert out.achieved.roll_nm == pytest.approx(0.5, abs=1e-6)
    assert out.achieved.yaw_nm == pytest.approx(0.01, abs=1e-6)
