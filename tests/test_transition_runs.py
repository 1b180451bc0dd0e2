"""Seeded runs of the five-stage mission that once went wrong at the surface, flown again in
process (the sweep's run: sim, autopilot and MAVLink links in lockstep, the ground station's
upload and start in sim time). Each names its campaign seed and run index, so `hauv-sitl
sweep missions/naviator.yaml --seed S` reproduces it as that run's row.

- seed 1, run 0: the breach took 1.53 s and tilted 15 degrees. The rotor-load medium read a
  dry upper rotor braking, then spinning up at its current limit, as wet: its limit fell to
  the water speed, its command collapsed every ESC report (10 ms), and the vehicle bobbed at
  the surface with the lower layer cut. (Run 15 of the same campaign went wrong the same way,
  1.62 s; `hauv-sitl sweep missions/naviator.yaml --seed 1` flies both.)
- seed 11, run 0, the cut band 50 % wider (0.12 m) and the column gap 20 % shorter (0.15 m):
  both layers sat in their cut zones at once, nothing lifted the vehicle through, the crossing
  failsafe sent it back under water and the mission never ended.
- seed 7, run 1, the barometer noise 0.025-0.05 hPa (it draws 0.041, 3.5 times the declared):
  the dive stalled at the surface, the lower layer cut and the vehicle hanging on the upper
  one with its CG 3 cm under water, while the height estimate read +0.1 m (the noise of the
  sensor, 2 cm in the air, folded by reading past-the-surface samples in water), until the
  crossing failsafe sent it back up. With the noise read in the estimate's medium it dived,
  and then missed the pad three times at the landing (the unbiased height's noise dipping
  below LAND_MISS_M for a frame); a miss now lasts LAND_MISS_S.
- seed 1, run 36 of the campaign with mass, column gap, cut band and where the mission is
  flown varied (CAMPAIGNS.md): the band 0.115 m, the gap 0.173 m, 0.72 m deep. The lower layer,
  wet and rising, was cut from the band (11 cm under the surface) while the top layer was
  still in its zone: nothing lifted the vehicle, it fell back and bobbed until the crossing
  failsafe sent it under water for good. A wet rotor rising is now cut from CUT_EXIT_M.

Each is flown to BREACH_AFTER_S after its breach ends (climbing out in the air, every figure
of the surface known), except seed 7's, which also went wrong at the landing: it flies to the
end and must complete the mission.
"""

from __future__ import annotations

import pytest

import missions
from sitl.sweep.campaign import UNTIL_REASON, RunSpec, Vary, fly
from sitl.sweep.draws import FLIGHT

pytestmark = pytest.mark.sitl

NAVIATOR = missions.path("naviator").read_text()
WIDE_BAND_SHORT_GAP = (Vary("CUT_BAND_M", 0.115, 0.12, "autopilot"),
                       Vary("column_gap_m", 0.144, 0.15, "vehicle"))
NOISY_BARO = (Vary("baro_noise_hpa", 0.025, 0.05, "vehicle"),)
VARIED = (Vary("mass_kg", 1.8, 2.2, "vehicle"), Vary("column_gap_m", 0.144, 0.216, "vehicle"),
          Vary("CUT_BAND_M", 0.04, 0.12, "autopilot"),
          Vary("mission_depth_m", 0.5, 2.5, FLIGHT), Vary("mission_bearing_deg", 0, 360, FLIGHT),
          Vary("start_yaw_deg", -180, 180, FLIGHT), Vary("FENCE_DEPTH_M", 2.9, 2.9, "autopilot"))
BREACH_AFTER_S = 3.0  # flown this long after the breach ends: in the air, climbing away


def past_the_breach(track) -> bool:
    """The breach has ended BREACH_AFTER_S ago (its last bob merged into it by then)."""
    done = [c for c in track.crossings if c.kind == "breach"]
    return bool(done) and track.t_s - done[-1].end_s >= BREACH_AFTER_S


@pytest.mark.parametrize(("seed", "run", "vary", "to_the_end"), [
    (1, 0, (), False), (11, 0, WIDE_BAND_SHORT_GAP, False),
    (7, 1, NOISY_BARO, True), (1, 36, VARIED, False)])
def test_a_run_that_once_failed_at_the_surface_crosses_cleanly(seed, run, vary, to_the_end):
    row = fly(RunSpec(NAVIATOR, "naviator.yaml", seed, run, vary),
              until=None if to_the_end else past_the_breach)
    f = row.figures
    if to_the_end:
        assert row.completed, row.reason
    else:
        assert row.reason == UNTIL_REASON, row.reason  # no failsafe, no refusal before it
        assert f.max_depth_m > 0.4 and row.sim_s < 70.0, row
    assert [c.kind for c in f.crossings] == ["dive", "breach"], f.crossings
    for c in f.crossings:
        assert c.end_s - c.start_s <= 1.5, c
        assert c.tilt_deg <= 15.0, c
