"""X8 effectiveness and allocation (autopilot/mixing): per-rotor density, bounds, priorities;
and the allocator held to the bisecting allocator it replaced, on the corpus recorded from the
demo mission (tests/data/allocation_corpus.npz, see tests/helpers/allocation_corpus.py)."""

import math
import random

import numpy as np
import pytest

import params
from autopilot.mixing.allocation import Allocator, Wrench, allocate
from autopilot.mixing.effectiveness import effectiveness
from autopilot.mixing.geometry import geometry
from tests.helpers.allocation_corpus import load as load_corpus

# one worker replays the corpus for the module (a replay is 2-3 s of CPU)
pytestmark = pytest.mark.xdist_group("test_allocation")

V = {name: d.value for name, d in params.load("vehicle").items()}
KT, KQ = V["k_t_m4"], V["k_q_m5"]
RHO_A, RHO_W = V["rho_air_kg_m3"], V["rho_water_kg_m3"]
W_AIR, W_WATER = V["omega_max_air_rad_s"], V["omega_max_water_rad_s"]
GEOM = geometry()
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
    eff = effectiveness(GEOM, rho)
    for got, want in zip(eff.rows(), hand_x8(rho), strict=True):
        assert got == pytest.approx(want, rel=1e-12, abs=1e-18)


def bounds(wmax: list[float], wmin: float = 0.0):
    return [wmin * wmin] * 8, [w * w for w in wmax]


def test_hover_in_air_is_table_i():
    eff = effectiveness(GEOM, [RHO_A] * 8)
    out = allocate(eff, Wrench(WEIGHT, 0.0, 0.0, 0.0), *bounds([W_AIR] * 8))
    assert out.omega_rad_s == pytest.approx([386.5] * 8, abs=0.05)
    assert not out.saturation.any


def test_water_needs_816_times_less_omega_squared():
    eff = effectiveness(GEOM, [RHO_W] * 8)
    out = allocate(eff, Wrench(0.70, 0.0, 0.0, 0.0), *bounds([W_WATER] * 8))
    assert out.omega_rad_s == pytest.approx([math.sqrt(0.70 / 8 / (KT * RHO_W))] * 8, rel=1e-6)


def test_mixed_media_and_a_cut_layer_still_meet_the_demand():
    demand = Wrench(WEIGHT, 0.3, -0.2, 0.05)
    rho = [RHO_A] * 4 + [RHO_W] * 4
    eff = effectiveness(GEOM, rho)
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
    eff = effectiveness(GEOM, [RHO_A] * 8)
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
        eff = effectiveness(GEOM, rho)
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
    eff = effectiveness(GEOM, [RHO_A] * 8)
    lo, hi = bounds([W_AIR] * 3 + [0.0] * 5)  # three rotors left
    out = allocate(eff, Wrench(WEIGHT, 0.0, 0.0, 0.0), lo, hi)  # must not raise
    assert all(w == 0.0 for w in out.omega_rad_s[3:])
    with pytest.raises(ValueError, match="non-finite"):
        allocate(eff, Wrench(WEIGHT, math.nan, 0.0, 0.0), *bounds([W_AIR] * 8))


def test_under_water_roll_priority_keeps_the_yaw_that_fits():
    eff = effectiveness(GEOM, [RHO_W] * 8)
    lo, hi = bounds([W_WATER] * 8)
    out = allocate(eff, Wrench(0.70, 0.5, 0.0, 0.01), lo, hi)
    assert out.achieved.roll_nm == pytest.approx(0.5, abs=1e-6)
    assert out.achieved.yaw_nm == pytest.approx(0.01, abs=1e-6)


# --- the corpus ----------------------------------------------------------------------------
# "Relative" for a row means relative to what that row can produce: scale_r = sum_i |B_ri| hi_i
# (every rotor at its upper bound), in the row's own unit (N or N m). The entries of the torque
# rows are ~1e-7 N m per rad^2/s^2, so relative to them, or to a demand that may be zero, says
# nothing; relative to the row's reach, 1e-6 is 1e-6 of the largest thrust or torque the rotors
# can make on that axis in that frame.
MET_REL = 1e-6  # a demand met today is met within this of each row's scale
RP_GIVE = 0.01  # roll and pitch may fall short by this fraction of their demand more than today
EXCUSED_MAX = 0.002  # of the conceded cases, at most this fraction with an excused flag
FLAGS = ("roll_pitch", "yaw", "thrust_upper", "thrust_lower")


def replay(corpus, order) -> dict[str, np.ndarray]:
    """Every case through one Allocator in the given order (the recorded order is the
    Autopilot's: each case warm-started from the one before it)."""
    alloc = Allocator()
    effs: dict[int, object] = {}
    n = len(corpus)
    u, got, sat = np.zeros((n, 8)), np.zeros((n, 4)), np.zeros((n, 4), dtype=bool)
    for k in order:
        e = int(corpus.eff[k])
        eff = effs.get(e) or effs.setdefault(e, corpus.effectiveness(k))
        out = alloc.allocate(eff, Wrench(*(float(x) for x in corpus.demand[k])),
                             [float(x) for x in corpus.lo[k]], [float(x) for x in corpus.hi[k]],
                             int(corpus.iters[k]))
        u[k] = out.omega_sq
        a = out.achieved
        got[k] = (a.thrust_n, a.roll_nm, a.pitch_nm, a.yaw_nm)
        sat[k] = [getattr(out.saturation, f) for f in FLAGS]
    return {"omega_sq": u, "achieved": got, "saturation": sat}


@pytest.fixture(scope="module")
def corpus():
    return load_corpus()


@pytest.fixture(scope="module")
def new(corpus):
    return replay(corpus, range(len(corpus)))


@pytest.fixture(scope="module")
def scale(corpus):
    return np.einsum("nri,ni->nr", np.abs(corpus.rows[corpus.eff]), corpus.hi)


def test_the_corpus_covers_both_flights_and_the_hard_cases(corpus):
    assert len(corpus) >= 20000
    assert set(np.unique(corpus.cut)) == {0, 1}
    hard = corpus.bvls > 0
    assert hard.sum() > 10000 and (~hard).sum() > 10000  # BVLS ran / the fast path met it
    inputs = np.hstack([corpus.eff[:, None], corpus.demand, corpus.lo, corpus.hi])
    assert len(np.unique(inputs, axis=0)) == len(corpus)  # deduplicated


def test_every_rotor_stays_within_its_bounds(corpus, new):
    u, lo, hi = new["omega_sq"], np.minimum(corpus.lo, corpus.hi), corpus.hi
    assert ((u >= lo) & (u <= hi)).all()


def test_every_demand_met_today_is_met_with_the_same_wrench(corpus, new, scale):
    met = ~corpus.saturation.any(axis=1)
    assert not new["saturation"][met].any(), np.flatnonzero(met & new["saturation"].any(1))
    err = np.abs(new["achieved"] - corpus.achieved)[met]
    assert (err <= MET_REL * scale[met]).all(), (err / np.maximum(scale[met], 1e-300)).max()


def test_no_more_roll_and_pitch_given_up_than_today(corpus, new, scale):
    rest = corpus.saturation.any(axis=1)
    want = corpus.demand[rest, 1:3]
    short_new = np.linalg.norm(new["achieved"][rest, 1:3] - want, axis=1)
    short_today = np.linalg.norm(corpus.achieved[rest, 1:3] - want, axis=1)
    allowed = short_today + RP_GIVE * np.linalg.norm(want, axis=1) + MET_REL * scale[rest, 1]
    assert (short_new <= allowed).all(), np.flatnonzero(rest)[short_new > allowed]


def excuses(corpus, new) -> dict[str, np.ndarray]:
    """The conceded cases whose flags differ from today's, by why today's flag was an artefact
    of the bisection (each a mask over the corpus); a difference none of them explains is left
    out of all of them.

    - roll_pitch: today scaled roll and pitch at mid-range thrust, where they did not fit;
      the new answer meets them at another thrust (less given up, not more).
    - thrust: today moved thrust to mid-range although roll and pitch fit no better there;
      the new answer keeps the demanded thrust.
    - yaw: today kept yaw with thrust moved further from the demand than roll and pitch need
      plus the slack (2^-ALLOC_ITER of the way to mid-range): the bisection's last step fell
      short of where roll and pitch first fit, by up to that slack again."""
    old, sat = corpus.saturation, new["saturation"]
    diff = old != sat
    rows = corpus.rows[corpus.eff]
    lo = np.minimum(corpus.lo, corpus.hi)
    mid = np.einsum("ni,ni->n", rows[:, 0], 0.5 * (lo + corpus.hi))
    want_t = corpus.demand[:, 0]
    slack = np.abs(mid - want_t) * 2.0 ** -corpus.iters.astype(float)
    moved_today = np.abs(corpus.achieved[:, 0] - want_t)
    moved_new = np.abs(new["achieved"][:, 0] - want_t)
    only = {f: diff[:, i] & ~np.delete(diff, i, axis=1).any(axis=1) for i, f in enumerate(FLAGS)}
    thrust_only = (diff[:, 2] | diff[:, 3]) & ~diff[:, 0] & ~diff[:, 1]
    return {
        "roll_pitch": only["roll_pitch"] & old[:, 0] & ~sat[:, 0],
        "thrust": thrust_only & ~sat[:, 2] & ~sat[:, 3] & old[:, 0],
        "yaw": only["yaw"] & ~old[:, 1] & sat[:, 1]
        & (moved_today > np.maximum(moved_new, slack) * (1 + 1e-9) + 1e-12),
    }


def test_conceded_cases_report_the_same_concessions(corpus, new):
    rest = corpus.saturation.any(axis=1)
    diff = (corpus.saturation != new["saturation"]).any(axis=1)
    why = excuses(corpus, new)
    excused = np.zeros(len(corpus), dtype=bool)
    for mask in why.values():
        excused |= mask
    unexplained = np.flatnonzero(diff & ~excused)
    assert not len(unexplained), [(int(k), corpus.saturation[k].tolist(),
                                   new["saturation"][k].tolist()) for k in unexplained[:10]]
    counts = {k: int(m.sum()) for k, m in why.items()}
    assert excused.sum() <= EXCUSED_MAX * rest.sum(), counts


def test_the_answer_does_not_depend_on_the_warm_start(corpus, new, scale):
    order = list(range(len(corpus)))
    random.Random(7).shuffle(order)
    again = replay(corpus, order)
    assert (again["saturation"] == new["saturation"]).all()
    assert (np.abs(again["achieved"] - new["achieved"]) <= 1e-9 * scale).all()
