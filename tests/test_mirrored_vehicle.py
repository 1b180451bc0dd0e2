"""Every rotor's spin mirrored: the naviator with each CW rotor made CCW and each CCW rotor CW
flies the paper's five stages in lockstep (in process, as a sweep's run), and its yaw
commands are the naviator's mirrored: the speed difference between the rotors that spin one
way and those that spin the other (sum of spin_z omega^2, counted with the naviator's spins)
has the opposite sign wherever the yaw demand is large, while the flight itself is the same
to within centimetres."""

from __future__ import annotations

import numpy as np
import pytest

import missions
import vehicles
from sitl.sweep.campaign import RunSpec, fly

MIRRORED = "base: naviator\nrotors:\n" + "".join(
    f"  - {{arm_deg: {deg}, layer: {layer}, spin: {spin}}}\n"
    for deg, layer, spin in ((45, "upper", "cw"), (-45, "upper", "ccw"), (-135, "upper", "cw"),
                             (135, "upper", "ccw"), (-45, "lower", "cw"), (45, "lower", "ccw"),
                             (135, "lower", "cw"), (-135, "lower", "ccw")))


def _flight(vehicle: str | None) -> tuple[object, np.ndarray]:
    """The run's row and, every 8th frame: t, the yaw differential, north, east, down."""
    spins = [r.spin_z for r in vehicles.load().rotors]  # the naviator's, for both
    rec: list[tuple[float, ...]] = []

    def watch(sim, _armed: bool) -> None:
        if sim.frame % 8 == 0:
            w, s = sim.rotors().omega_rad_s, sim.body.state
            rec.append((sim.time_s, sum(p * x * x for p, x in zip(spins, w)), s[0], s[1], s[2]))

    row = fly(RunSpec(missions.path("naviator").read_text(), "naviator.yaml", 0, 0,
                      vehicle=vehicle), watch=watch)
    return row, np.array(rec)


@pytest.mark.sitl
def test_mirrored_spins_fly_the_five_stages_with_the_yaw_mirrored(tmp_path):
    f = tmp_path / "mirrored.yaml"
    f.write_text(MIRRORED)
    v = vehicles.load(f)
    assert [r.spin_z for r in v.rotors] == [-r.spin_z for r in vehicles.load().rotors]
    nav, a = _flight(None)
    mir, b = _flight(str(f))
    for row in (nav, mir):
        assert row.completed, row.reason
        assert row.figures.dive_crossing_s <= 1.5 and row.figures.breach_crossing_s <= 1.5
    n = min(len(a), len(b))
    a, b = a[:n], b[:n]
    corr = float(np.corrcoef(a[:, 1], b[:, 1])[0, 1])
    big = np.abs(a[:, 1]) > 0.2 * np.max(np.abs(a[:, 1]))
    opposite = float(np.mean(np.sign(a[big, 1]) == -np.sign(b[big, 1])))
    apart = float(np.max(np.abs(a[:, 2:5] - b[:, 2:5])))
    print(f"yaw differential: correlation {corr:.2f}, opposite at {opposite:.0%} of the "
          f"{int(big.sum())} frames of large yaw demand; the paths at most {apart:.3f} m apart")
    assert corr < -0.5 and big.sum() >= 10 and opposite >= 0.8
    assert apart < 0.5
