"""The interface throttle cut as a pure state machine, time passed in (down and up)."""

import pytest

import params
from autopilot.mixing.geometry import geometry
from autopilot.transition import CutParams, InterfaceCut

P = CutParams.from_values({n: d.value for n, d in params.load("autopilot").items()})
GEOM = geometry()
DT = 0.0025


def run_crossing(cut: InterfaceCut, d0: float, v_down: float, seconds: float):
    """A level vehicle moving vertically at v_down: each rotor hub's depth over time."""
    out = []
    for k in range(round(seconds / DT) + 1):
        t = k * DT
        d = d0 + v_down * t
        depths = [d + g.z_m for g in GEOM]
        out.append((t, depths, cut.update(t, depths, [v_down] * 8)))
    return out


def test_dive_cuts_each_layer_before_it_wets_and_ramps_it_back():
    cut = InterfaceCut(P, 8)
    trace = run_crossing(cut, -0.5, 0.5, 2.0)
    lead = P.band_m + P.lead_s * 0.5
    out = max(P.exit_m, P.band_m - P.lead_s * 0.5)  # through the surface, heading away
    for _, depths, o in trace:
        for i, depth in enumerate(depths):
            if -lead < depth < out:
                assert o.scale[i] == P.floor and o.in_zone[i]  # cut ahead of the surface
            if depth > out + 0.01:
                assert not o.in_zone[i]  # in the water and going deeper: its medium's limit
            if depth < -lead - 0.01:
                assert o.scale[i] == 1.0  # far above: full authority
    # lower rotors (4-7) cut first, upper (0-3) later: the layers cross one after the other
    first_cut = [next(t for t, _, o in trace if o.in_zone[i]) for i in range(8)]
    assert max(first_cut[4:]) < min(first_cut[:4])
    # after the crossing everything ramps back to 1 within CUT_RAMP_S of leaving the zone
    t_end, _, last = trace[-1]
    assert last.scale == (1.0,) * 8
    ramping = [o.scale[0] for t, d, o in trace if not o.in_zone[0] and d[0] > 0][:3]
    assert 0.0 <= ramping[0] < ramping[1] < ramping[2] < 1.0


def test_breach_is_the_same_logic_upwards():
    cut = InterfaceCut(P, 8)
    trace = run_crossing(cut, 0.6, -0.4, 2.5)
    first_cut = [next(t for t, _, o in trace if o.in_zone[i]) for i in range(8)]
    assert max(first_cut[:4]) < min(first_cut[4:])  # upper layer breaks the surface first
    out = max(P.clear_m, P.band_m - P.lead_s * 0.4)  # out of the water: its blades dry first
    for _, depths, o in trace:
        for i, depth in enumerate(depths):
            if -out < depth < P.band_m:  # a wet rotor rising is slow already: no lead
                assert o.scale[i] == P.floor
            if depth > P.band_m + 0.01 or depth < -out - 0.01:
                assert not o.in_zone[i]
    assert trace[-1][2].scale == (1.0,) * 8


def test_a_rotor_rising_out_of_the_water_stays_cut_until_its_blades_are_clear():
    assert P.clear_m > P.exit_m  # the defaults: past the sim's 0.06 m wetting band, and more
    between = -(P.exit_m + P.clear_m) / 2  # above the surface, inside clear_m, past exit_m
    rising = InterfaceCut(P, 1)
    assert rising.update(0.0, [0.01], [-0.5]).in_zone == (True,)  # wet, rising: cut
    assert rising.update(0.1, [between], [-0.5]).in_zone == (True,)  # not dry enough yet
    assert rising.update(0.2, [-P.clear_m - 0.005], [-0.5]).in_zone == (False,)
    # in the air at the same height, hovering or sinking, the zone is the band's and the lead's
    assert InterfaceCut(P, 1).update(0.0, [between], [0.0]).in_zone == (
        (abs(between) < P.band_m,))
    sinking = InterfaceCut(P, 1).update(0.0, [-P.band_m - 0.01], [0.5])
    assert sinking.in_zone == (True,)  # the lead: a braking rotor needs time to stop


def test_a_breach_never_cuts_both_layers_at_once():
    # the column gap is wider than the zone the upper layer leaves plus the one the lower
    # enters: some rotors always push (with both cut at once nothing lifts the vehicle through;
    # a dive has gravity)
    trace = run_crossing(InterfaceCut(P, 8), 0.6, -0.7, 2.5)
    assert not any(all(o.in_zone) for _, _, o in trace)
    # a 50 % wider band: for a moment at most (it was the whole gap: 0.17 s at 0.7 m/s)
    p = CutParams(True, 1.5 * P.band_m, P.lead_s, P.floor, P.ramp_s, P.exit_m)
    trace = run_crossing(InterfaceCut(p, 8), 0.6, -0.7, 2.5)
    assert sum(all(o.in_zone) for _, _, o in trace) * DT <= 0.05


def test_ramp_uses_the_time_passed_in_only():
    cut = InterfaceCut(P, 1)
    assert cut.update(0.0, [0.0], [0.0]).scale == (P.floor,)
    assert cut.update(10.0, [-1.0], [0.0]).scale == (P.floor,)  # left the zone at t = 10 s
    mid = cut.update(10.0 + P.ramp_s / 2, [-1.0], [0.0]).scale[0]
    assert mid == pytest.approx(P.floor + (1 - P.floor) / 2)
    assert cut.update(10.0 + P.ramp_s, [-1.0], [0.0]).scale == (1.0,)


def test_disabled_cut_never_limits_but_still_reports_the_zone():
    cut = InterfaceCut(CutParams(False, P.band_m, P.lead_s, P.floor, P.ramp_s, P.exit_m), 8)
    for _, _, o in run_crossing(cut, -0.5, 0.5, 2.0):
        assert o.scale == (1.0,) * 8
    assert any(o.in_zone[0] for _, _, o in run_crossing(cut, -0.5, 0.5, 2.0))


def test_when_every_rotor_is_cut_rising_the_top_layer_runs_on():
    """A band wider than half the layers' gap (0.15 m here, 0.12 m band): with the vehicle's
    CG at the surface both layers are in their zones. Rising slowly (or stopped), the layer in
    the air runs on until it leaves its zone; sinking, nothing is released (its weight takes
    it through)."""
    wide = CutParams(True, 0.12, P.lead_s, 0.0, P.ramp_s, P.exit_m)
    depths = [-0.075] * 4 + [0.075] * 4  # upper layer in the air, lower in the water
    upper = [True] * 4 + [False] * 4
    cut = InterfaceCut(wide, 8, upper)
    assert cut.update(0.0, depths, [-0.02] * 8).in_zone == (False,) * 4 + (True,) * 4
    out = cut.update(wide.ramp_s, depths, [-0.02] * 8)
    assert out.scale == (1.0,) * 4 + (0.0,) * 4  # ramped back in ramp_s, the wet layer cut
    sinking = InterfaceCut(wide, 8, upper)
    for t in (0.0, wide.ramp_s):
        assert sinking.update(t, depths, [0.3] * 8).scale == (0.0,) * 8
    one_layer = InterfaceCut(wide, 4)  # no second layer: nothing else could lift
    assert one_layer.update(0.0, [0.01] * 4, [0.0] * 4).scale == (0.0,) * 4


def test_a_wet_rotor_rising_is_cut_from_the_exit_margin_not_a_wider_band():
    """With the band wider than CUT_EXIT_M, the lower layer (wet, rising) keeps pushing until
    its hub is within the exit margin: cut from the band, it left the vehicle with nothing
    lifting it while the top layer was still in its zone."""
    wide = CutParams(True, 0.12, P.lead_s, 0.0, P.ramp_s, 0.08)
    cut = InterfaceCut(wide, 1)
    assert cut.update(0.0, [0.10], [-0.5]).in_zone == (False,)  # rising, 10 cm under
    assert cut.update(0.01, [0.07], [-0.5]).in_zone == (True,)
    sinking = InterfaceCut(wide, 1)  # heading away from the surface, under water: the band
    assert sinking.update(0.0, [0.10], [0.0]).in_zone == (True,)
