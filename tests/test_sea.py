"""The sea (sim.sea) and the physics that uses it: the drawn waves have the requested spectrum,
a rotor held in space wets and dries at the waves' period, the pressure and the GPS follow the
local surface, a drifting body goes with the current and with the orbital motion, and the
calm pool has none of it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.model import load_config
from sim.sea import Sea, SeaParams, jonswap, wavenumber
from sim.simulator import Simulator

OFF = [0.0] * 8


def sea(**over) -> Sea:
    return Sea(SeaParams.from_values(load_config(overrides=over).values), over.pop("seed", 0)
               if "seed" in over else 0)


def spectral_moments(hs: float, tp: float, gamma: float = 3.3) -> tuple[float, float]:
    """m0 and m2 of the requested JONSWAP spectrum (numerically, 0.2-6 omega_p)."""
    wp = 2 * math.pi / tp
    w = np.linspace(0.2 * wp, 6 * wp, 20000)
    s = jonswap(w, hs, tp, gamma)
    return float(np.trapezoid(s, w)), float(np.trapezoid(s * w * w, w))


@pytest.mark.parametrize(("hs", "tp", "seed"), [(0.2, 3.0, 0), (0.2, 3.0, 7), (0.5, 5.0, 1)])
def test_a_long_record_has_the_requested_hs_and_tp(hs, tp, seed):
    s = Sea(SeaParams.from_values(load_config(overrides={"wave_hs_m": hs, "wave_tp_s": tp})
                                  .values), seed)
    from scipy import signal  # here, not at collection: 1.5 s of CPU for each xdist worker

    fs = 8.0
    t = np.arange(0.0, 3600.0, 1.0 / fs)
    eta = s.elevation_series_m(2.0, -1.0, t)
    f, pxx = signal.welch(eta, fs=fs, nperseg=4096)
    hs_rec = 4.0 * math.sqrt(float(np.trapezoid(pxx, f)))
    tp_rec = 1.0 / f[int(np.argmax(pxx))]
    print(f"Hs {hs_rec:.3f} m (asked {hs}), Tp {tp_rec:.2f} s (asked {tp})")
    assert abs(hs_rec - hs) <= 0.1 * hs
    assert abs(tp_rec - tp) <= 0.1 * tp


def test_the_components_obey_finite_depth_dispersion():
    w = np.array([0.5, 2.0, 6.0])
    for h in (3.0, 1000.0):
        k = wavenumber(w, h, 9.81)
        assert np.allclose(w * w, 9.81 * k * np.tanh(k * h), rtol=1e-10)
    assert np.allclose(wavenumber(w, 1000.0, 9.81), w * w / 9.81)  # deep water
    assert np.all(wavenumber(w, 3.0, 9.81) > w * w / 9.81)  # shallower: shorter waves


def test_the_sea_is_fixed_by_the_seed_and_the_calm_pool_has_none():
    a, b = sea(wave_hs_m=0.2), sea(wave_hs_m=0.2)
    assert a.elevation_m(1.0, 2.0, 3.0) == b.elevation_m(1.0, 2.0, 3.0)
    other = Sea(a.p, 1)
    assert other.elevation_m(1.0, 2.0, 3.0) != a.elevation_m(1.0, 2.0, 3.0)
    calm = sea()
    assert calm.calm and calm.patch(0.0, 0.0, 1.0, 5.0) is None
    sim = Simulator(load_config(), seed=0)
    for _ in range(40):
        sim.step(OFF, False)
    assert sim.body.patch is None and sim.surface_up_m() == 0.0


def test_a_long_crested_sea_is_the_same_along_its_crests():
    s = sea(wave_hs_m=0.3, wave_dir_deg=90.0)  # travelling east: crests run north-south
    assert s.elevation_m(0.0, 1.0, 4.0) == pytest.approx(s.elevation_m(25.0, 1.0, 4.0), abs=1e-9)
    assert abs(s.elevation_m(0.0, 1.0, 4.0) - s.elevation_m(0.0, 3.0, 4.0)) > 1e-3


def held_sim(over: dict, pos_ned_m: tuple[float, float, float], seed: int = 0) -> Simulator:
    sim = Simulator(load_config(overrides=over), start_ned_m=pos_ned_m, seed=seed)
    sim.held = True
    return sim


def upcrossings(x: np.ndarray) -> int:
    return int(np.sum((x[:-1] <= 0.0) & (x[1:] > 0.0)))


def hysteresis(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """1 from each time x reaches hi until it is back to lo, else 0."""
    out, state = np.zeros(len(x), dtype=int), 0
    for i, v in enumerate(x):
        state = 1 if v >= hi else (0 if v <= lo else state)
        out[i] = state
    return out


def test_a_rotor_held_in_space_is_wet_and_dry_at_the_waves_period():
    hs, tp = 0.2, 3.0
    cfg = load_config(overrides={"wave_hs_m": hs, "wave_tp_s": tp})
    lower = next(r for r in cfg.model.rotors if not r.upper)
    sim = held_sim({"wave_hs_m": hs, "wave_tp_s": tp}, (6.0, 0.0, -lower.pos_frd_m[2]))
    seconds = 150.0
    wet, t = [], []
    for _ in range(int(seconds * sim.rate_hz)):
        sim.step(OFF, False)
        wet.append(sim.rotors().wet[lower.index])
        t.append(sim.time_s)
    w = np.array(wet)
    cycles = upcrossings(w - 0.5)  # the hub's depth under the local surface through 0
    m0, m2 = spectral_moments(hs, tp)
    tz = 2.0 * math.pi * math.sqrt(m0 / m2)  # the mean zero-upcrossing period
    # wholly dry to wholly wet, against the waves at the hub summed whole (the physics uses a
    # plane moving with the surface near the vehicle): the same waves wet it
    full = int(np.sum(np.diff(hysteresis(w, 0.0, 1.0)) > 0))
    x, y, _ = lower.pos_frd_m
    eta = sim.sea.elevation_series_m(6.0 + x, y, np.array(t))
    band = sim.model.surface_band_m
    full_eta = int(np.sum(np.diff(hysteresis(eta, -band, band)) > 0))
    print(f"{cycles} wet-dry cycles in {seconds:g} s: {seconds / cycles:.2f} s; Tz {tz:.2f} s; "
          f"wholly dry to wholly wet {full}, the surface beyond the band {full_eta}")
    assert abs(seconds / cycles - tz) <= 0.1 * tz
    assert full > 20 and abs(full - full_eta) <= 1


def test_under_water_the_pressure_follows_the_waves_above_less_with_depth():
    over = {"wave_hs_m": 0.3, "wave_tp_s": 3.0, "baro_noise_hpa": 0.0}
    swings = []
    for depth in (0.5, 1.8):
        sim = held_sim(over, (6.0, 0.0, depth))
        p, eta = [], []
        for _ in range(int(60 * sim.rate_hz)):
            o = sim.step(OFF, False)
            p.append(o.imu.abs_pressure_hpa)
            eta.append(sim.surface_up_m())
        rho_g = sim.model.rho_water_kg_m3 * sim.model.g_m_s2 / 100.0  # hPa per m
        head = (np.array(p) - np.mean(p)) / rho_g
        e = np.array(eta) - np.mean(eta)
        gain = float(np.dot(head, e) / np.dot(e, e))  # pressure head per metre of surface
        swings.append(gain)
        # linear theory: each component's head decays as cosh(k (h - d)) / cosh(k h); over a
        # long record the regression weighs them by their variance
        h, k, a2 = sim.model.floor_depth_m, sim.sea.k_rad_m, sim.sea.amp_m ** 2
        expect = float(np.sum(a2 * np.cosh(k * (h - depth)) / np.cosh(k * h)) / np.sum(a2))
        print(f"at {depth} m: pressure head {gain:.3f} m per metre of surface (linear theory "
              f"{expect:.3f}), correlation {np.corrcoef(head, e)[0, 1]:.3f}")
        assert abs(gain - expect) < 0.1 * expect
    assert swings[1] < swings[0] < 1.0  # it decays with depth


def test_gps_is_lost_while_a_crest_covers_the_antenna():
    over = {"wave_hs_m": 0.3, "wave_tp_s": 3.0, "gps_reacquire_s": 0.0}
    cfg = load_config(overrides=over)
    ant_z = cfg.values["gps_antenna_z_m"]  # FRD: above the CG
    sim = held_sim(over, (6.0, 0.0, -ant_z - 0.05))  # the antenna 5 cm above the mean level
    fixes = []
    for _ in range(int(60 * sim.rate_hz)):
        o = sim.step(OFF, False)
        if o.gps is not None:
            covered = sim.surface_up_m() > 0.05
            fixes.append((covered, o.gps.fix_type >= 3))
    lost = [not f for c, f in fixes if c]
    kept = [f for c, f in fixes if not c]
    print(f"{len(lost)} reports under a crest, {len(kept)} clear")
    assert lost and kept and sum(lost) >= 0.9 * len(lost) and sum(kept) >= 0.9 * len(kept)


def test_a_body_adrift_goes_with_the_current():
    sim = Simulator(load_config(overrides={"current_n_m_s": 0.3, "current_e_m_s": -0.1}),
                    start_ned_m=(6.0, 0.0, 1.0), seed=0)
    for _ in range(int(8 * sim.rate_hz)):
        sim.step(OFF, False)
    vn, ve = sim.state[3], sim.state[4]
    print(f"adrift after 8 s: {vn:.3f}, {ve:.3f} m/s")
    assert abs(vn - 0.3) < 0.03 and abs(ve + 0.1) < 0.03


def test_a_body_adrift_under_the_waves_sways_with_the_water():
    """Nearly neutral (the hull displaces all but 0.07 kg of its mass), a submerged body
    moves with the orbital velocity: Froude-Krylov and added-mass forces, drag on the
    relative velocity."""
    sim = Simulator(load_config(overrides={"wave_hs_m": 0.3, "wave_tp_s": 3.0}),
                    start_ned_m=(6.0, 0.0, 1.0), seed=2)
    vel, flow = [], []
    for k in range(int(20 * sim.rate_hz)):
        sim.step(OFF, False)
        if k > 4 * sim.rate_hz:
            vel.append(sim.state[3])
            flow.append(sim.body.patch.flow_at(sim.time_s)[0])
    v, u = np.array(vel), np.array(flow)
    ratio = float(np.std(v) / np.std(u))
    print(f"the body's north speed sways {ratio:.2f} of the water's, correlation "
          f"{np.corrcoef(v, u)[0, 1]:.3f}")
    assert 0.85 < ratio < 1.05 and np.corrcoef(v, u)[0, 1] > 0.95
