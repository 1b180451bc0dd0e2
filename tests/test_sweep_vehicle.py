"""A campaign of another vehicle: each run's simulator and autopilot both built from it (a
varied vehicle value drawing only the simulated one), a flat quad's run flown on its four
rotors, and the truth's figures per rotor, each against its own type's limits and band."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import pytest

from sitl.sweep import cli as sweep
from sitl.sweep.campaign import RunSpec, Vary, build, draw, fly
from sitl.sweep.truthtrack import TruthTrack
from tests.test_sweep import SHORT  # a dive and a breach 2 m off the pad


def test_the_run_builds_the_sim_and_the_autopilot_of_its_vehicle():
    mass = Vary("mass_kg", 2.5, 2.5, "vehicle")  # the simulated vehicle's, not the autopilot's
    band = Vary("CUT_BAND_M", 0.07, 0.07, "autopilot")
    spec = RunSpec(SHORT, "short.yaml", 0, 0, (mass, band), vehicle="hydrone")
    sim, ap, _flight = build(spec, draw(spec))
    m = sim.model
    assert sim.cfg.vehicle.name == "hydrone" and len(m.rotors) == 8
    assert sim.cfg.values["mass_kg"] == 2.5 and m.mass_kg == 2.5
    assert m.rotor_omega_max_water_rad_s == (1.0,) * 4 + (150.0,) * 4
    assert ap.params.vehicle.name == "hydrone"
    assert ap.params.value("mass_kg") == 1.93  # the vehicle file's model
    assert ap.params.value("arm_length_m") == 0.2786
    assert ap.params.value("CUT_BAND_M") == 0.07
    assert [r.omega_max_water_rad_s for r in ap.geom] == [1.0] * 4 + [150.0] * 4

    quad = RunSpec(SHORT, "short.yaml", 0, 0, vehicle="flatquad")
    sim, ap, _ = build(quad, draw(quad))
    assert len(sim.model.rotors) == 4 and len(ap.geom) == 4
    assert ap.params.value("CA_ROTOR_COUNT") == 4
    assert sim.model.mass_kg == ap.params.value("mass_kg") == 2.0

    sim, ap, _ = build(RunSpec(SHORT, "short.yaml", 0, 0), draw(RunSpec(SHORT, "s", 0, 0)))
    assert sim.cfg.vehicle.name == ap.params.vehicle.name == "naviator"


@pytest.mark.sitl
def test_a_flat_quad_run_flies_on_its_four_rotors():
    seen = {"rotors": set(), "spun": 0.0}

    def watch(s, armed: bool) -> None:
        seen["rotors"].add(len(s.rotors().omega_rad_s))
        if armed:
            seen["spun"] = max(seen["spun"], *s.rotors().omega_rad_s)
    row = fly(RunSpec(SHORT, "short.yaml", 0, 0, (), 12.0, "flatquad"), watch)
    assert not row.completed and row.sim_s == pytest.approx(12.0, abs=0.01)
    assert row.reason.startswith("sim-time limit 12 s reached: t=12.00 s, mode ")
    assert "; truth: every rotor under water since " in row.reason, row.reason
    assert row.reason.endswith("fell back into the water"), row.reason  # one layer, all cut
    assert seen["rotors"] == {4} and seen["spun"] > 300.0


def test_a_vehicle_travels_to_the_workers_by_name_or_absolute_path(tmp_path, monkeypatch,
                                                                   capsys):
    monkeypatch.chdir(tmp_path)
    Path("my.yaml").write_text("base: flatquad\nmass_kg: 2.1\n")
    spec, v = sweep.load_vehicle("my.yaml")
    assert spec == str(tmp_path / "my.yaml") and v.n_rotors == 4
    assert sweep.load_vehicle("hydrone")[0] == "hydrone"
    assert sweep.load_vehicle(None)[0] == "naviator"
    assert sweep.declared_values(v)["vehicle"]["mass_kg"] == 2.1
    Path("bad.yaml").write_text("base: flatquad\nmass_kg: 99\n")
    mission = str(Path(__file__).resolve().parents[1] / "missions" / "naviator.yaml")
    for bad, why in (("bad.yaml", "--vehicle bad.yaml:2: mass_kg: 99.0 kg is outside"),
                     ("flatquadd", "--vehicle flatquadd: not a shipped vehicle")):
        assert sweep.main([mission, "--vehicle", bad, "--out", "o"]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"hauv-sitl sweep: {why}") and err.count("\n") == 1, err
        assert not Path("o").exists()
    assert sweep.main([mission, "--vehicle", "hydrone", "--vary", "mass_kg=60:70"]) == 2
    assert "(value 1.93 in hydrone)" in capsys.readouterr().err


class FakeSim:
    """What TruthTrack reads of a simulator, set by hand: the model is a real vehicle's."""

    def __init__(self, vehicle: str) -> None:
        from sim.model import load_config
        self.model = load_config(vehicle_file=vehicle).model
        n = len(self.model.rotors)
        self.time_s = 0.0
        self.body = SimpleNamespace(state=[0.0] * 6 + [1.0, 0.0, 0.0, 0.0] + [0.0] * 3,
                                    rotor_depths_m=lambda t: self.depths)
        self.motors = SimpleNamespace(current_a=[1.0] * n)
        self.omega, self.wet, self.depths = [0.0] * n, [0.0] * n, [-1.0] * n

    def rotors(self):
        return SimpleNamespace(omega_rad_s=tuple(self.omega), wet=tuple(self.wet))

    def frame(self, t: float, omega, wet, depths=None) -> None:
        self.time_s, self.omega, self.wet = t, list(omega), list(wet)
        if depths is not None:
            self.depths = list(depths)


def test_rotor_limits_and_bands_are_each_rotors_own():
    """HyDrone: air propellers (773.1 rad/s in air, 1 in water) and thrusters (150 both):
    a thruster at 150 rad/s in the water is at its limit, not 150 times the propellers'."""
    s = FakeSim("hydrone")
    t = TruthTrack()
    s.body.state[2] = 1.0  # the CG under water: every rotor wet
    s.frame(0.0025, [0.5] * 4 + [150.0] * 4, [1.0] * 8)
    t.step(s)
    assert t.limit_ratio == pytest.approx(1.0)
    s.frame(0.005, [0.5] * 4 + [120.0] * 4, [1.0] * 8)
    t.step(s)
    assert t.figures().rotor_limit_ratio == pytest.approx(1.0)
    s.frame(0.0075, [2.0] * 4 + [0.0] * 4, [1.0] * 8)  # a propeller twice its water limit
    t.step(s)
    assert t.limit_ratio == pytest.approx(2.0)
    air = TruthTrack()
    s.body.state[2] = -1.0
    s.frame(0.01, [700.0] * 4 + [160.0] * 4, [0.0] * 8)  # in the air: a thruster over its own
    air.step(s)
    assert air.limit_ratio == pytest.approx(160.0 / 150.0)

    # the band: a thruster's (0.015 m) is a quarter of the propellers' (0.06 m); 0.03 m
    # above the surface a thruster is clear of its band, a propeller is not
    band_p, band_t = s.model.rotor_band_m[0], s.model.rotor_band_m[4]
    radii = [r.type.rotor_radius_m for r in s.model.rotors]
    assert band_t == pytest.approx(band_p * radii[4] / radii[0]) and band_t < 0.03 < band_p
    held = TruthTrack()
    cut = [0.0] * 8
    for k in range(41):  # 0.1 s held, every rotor dry at 0.03 m
        s.frame(1.0 + k * 0.0025, [100.0] * 8, [0.0] * 8, [-0.03] * 8)
        held.step(s)
        held.held(s, [False] * 8, cut)
    assert held.figures().dry_held_s == pytest.approx(0.1)
    only_props = TruthTrack()
    for k in range(41):
        s.frame(2.0 + k * 0.0025, [100.0] * 8, [0.0] * 8, [-0.03] * 8)
        only_props.step(s)
        only_props.held(s, [False] * 8, [0.0] * 4 + [1.0] * 4)  # the propellers held
    assert only_props.dry_held_s == 0.0  # within their band: the cut's business


def test_the_naviators_figures_are_as_the_declared_values_gave_them():
    """Per rotor equal: the naviator's limits and band are its declared ones."""
    s = FakeSim("naviator")
    m = s.model
    assert set(m.rotor_omega_max_air_rad_s) == {m.omega_max_air_rad_s}
    assert set(m.rotor_omega_max_water_rad_s) == {m.omega_max_water_rad_s}
    assert set(m.rotor_band_m) == {m.surface_band_m}
    t = TruthTrack()
    s.frame(0.0025, [700.0] * 8, [0.0] * 8)
    t.step(s)
    assert t.limit_ratio == 700.0 / m.omega_max_air_rad_s


def test_the_story_of_a_breach_that_fell_back():
    t = TruthTrack()
    dry, wet, half = [0.0] * 4, [1.0] * 4, [1.0, 1.0, 0.0, 0.0]
    for ts, depth, w in ((0.0, -1.0, dry), (1.0, 0.0, half), (1.2, 0.5, wet),  # the dive
                         (50.0, 0.1, half), (53.0, 0.05, half), (53.5, 0.3, wet),  # fell back
                         (300.0, 1.38, wet)):
        t.feed(ts, depth, 1.0, w, [1.0] * 4)
    assert t.story() == ("every rotor under water since 53.50 s (246.5 s), the CG 1.38 m "
                         "deep: the breach from 50.00 s fell back into the water")
    t.feed(300.5, 0.0, 1.0, half, [1.0] * 4)
    assert t.story().startswith("at the surface since 300.50 s (0.0 s) (2 of 4 rotors wet)")
    under = TruthTrack()
    for ts, depth, w in ((0.0, -1.0, dry), (1.0, 0.0, half), (1.2, 0.5, wet), (9.0, 2.0, wet)):
        under.feed(ts, depth, 1.0, w, [1.0] * 4)
    assert under.story().endswith("the CG 2.00 m deep, no breach tried since the dive")
    assert not math.isnan(under.depth_m)


def test_a_failsafe_out_of_auto_ends_the_run_failed_with_its_text():
    """As hauv-sitl --auto does: the flat quad's breach, sent back under water by the crossing
    timeout, ends its run there (it held DEPTH_HOLD to the sim limit, 245 s more a run)."""
    from sitl.sweep.campaign import Script

    class Gcs(SimpleNamespace):
        def tick(self) -> None: ...

        def where(self) -> str:
            return f"mode {self.m}, armed, item 6/7, last text \"Failsafe: ...\""

        def mode(self) -> str:
            return self.m

    g = Gcs(m="AUTO", armed=True, heard=True)
    s = Script(g, RunSpec("", "m.yaml", 0, 0), start_s=0.0)
    s.uploaded, s.started_at = True, 1.0
    assert s.step(2.0) is None and s.was_armed  # flying its mission
    g.m = "DIVE"
    done = s.step(3.0)
    assert done == (False, "the vehicle left AUTO in flight: mode DIVE, armed, item 6/7, "
                           "last text \"Failsafe: ...\"")
