"""Seeded runs of the five-stage mission that once went wrong at the surface, flown again in
process (the sweep's run: sim, autopilot and MAVLink links in lockstep, the ground station's
upload and start in sim time). Each names its campaign seed and run index, so `hauv-sitl
sweep missions/naviator.yaml --seed S` reproduces it as that run's row.

- seed 1, runs 0 and 15: the breach took 1.53 and 1.62 s and tilted 15 degrees. The rotor-load
  medium read a dry upper rotor braking, then spinning up at its current limit, as wet: its
  limit fell to the water speed, its command collapsed every ESC report (10 ms), and the
  vehicle bobbed at the surface with the lower layer cut.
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
"""

from __future__ import annotations

import pytest

import missions
from sitl.campaign import RunSpec, Vary, fly

pytestmark = pytest.mark.sitl

NAVIATOR = missions.path("naviator").read_text()
WIDE_BAND_SHORT_GAP = (Vary("CUT_BAND_M", 0.115, 0.12, "autopilot"),
                       Vary("column_gap_m", 0.144, 0.15, "vehicle"))
NOISY_BARO = (Vary("baro_noise_hpa", 0.025, 0.05, "vehicle"),)


@pytest.mark.parametrize(("seed", "run", "vary"), [
    (1, 0, ()), (1, 15, ()), (11, 0, WIDE_BAND_SHORT_GAP), (7, 1, NOISY_BARO)])
def test_a_run_that_once_failed_at_the_surface_crosses_cleanly(seed, run, vary):
    row = fly(RunSpec(NAVIATOR, "naviator.yaml", seed, run, vary))
    f = row.figures
    assert row.completed, row.reason
    assert [c.kind for c in f.crossings] == ["dive", "breach"], f.crossings
    for c in f.crossings:
        assert c.end_s - c.start_s <= 1.5, c
        assert c.tilt_deg <= 15.0, c
