"""hauv-sitl bench runs end to end in a short form: every part but the two demo flights, whose
crossing figures are computed here on the full-stack run's truth log (it dives and breaches),
with the allocator's corpus timing (part 7).
The targets are the bench's to judge; this only checks that it measures."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from sim.truthlog import read
from sitl.bench.ab import parse
from sitl.bench.cli import STAGES
from sitl.bench.flights import crossing_figures

pytestmark = pytest.mark.sitl


def test_a_short_bench_run_measures_every_part(tmp_path):
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bench", "--repeats", "1", "--paced",
                        "1", "--tick-seconds", "6", "--skip", "5", "--no-pin", "--keep",
                        str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    out = r.stdout
    assert r.returncode == 0, out + r.stderr
    assert re.search(r"^1\. floor .* (\d+) round trips/s", out, re.M), out
    rtf = re.search(r"^2\. full stack, lockstep at 400 Hz: +(\d+) frames/s = ([\d.]+)x", out, re.M)
    assert rtf and float(rtf.group(2)) > 0.5, out
    air = re.search(r"^   air only \(takeoff to 3 m, 10 m north, home to land\): ([\d.]+)x", out,
                    re.M)
    assert air and float(air.group(1)) > 0.5, out
    for cpu in re.finditer(r"^   (air only, )?CPU a frame: hauv-autopilot ([\d.]+) us, hauv-sim "
                           r"([\d.]+) us", out, re.M):
        assert all(1.0 < float(x) < 1e5 for x in cpu.groups()[1:]), out
    got, notes = parse(out)  # what `--against` reads of it: every number of parts 1, 2, 3, 7
    assert notes == [] and {"floor", "stack fps", "stack autopilot cpu us", "stack sim cpu us",
                            "air fps", "air autopilot cpu us", "air sim cpu us", "tick total",
                            "alloc median us", "alloc p99 us"} <= set(got), got
    assert {k[5:] for k in got if k.startswith("tick ")} == {*STAGES, "total"}, got
    for stage in STAGES:  # every stage timed, none left at zero
        m = re.search(rf"^   {re.escape(stage)} +([\d.]+)$", out, re.M)
        assert m and float(m.group(1)) > 0.0, (stage, out)
    assert re.search(r"^4\. paced at speedup 1 for 1 s: ([\d.]+) frames/s", out, re.M), out
    assert re.search(r"^6\. 100-item mission upload on loopback: (\d+) ms", out, re.M), out
    assert re.search(r"^7\. allocation over the corpus \((\d+) calls .* median ([\d.]+) us, "
                     r"p99 ([\d.]+) us a call", out, re.M), out
    fig = crossing_figures(read(tmp_path / "stack0" / "stack0-truth.csv"))
    assert len(fig["crossings"]) == 2, fig  # down and back up
    assert all(0.0 < dur < 5.0 and tilt < 90.0 for dur, _rev, tilt in fig["crossings"]), fig
    assert fig["current_a"] > 0.0 and fig["accel_m_s2"] > 0.0, fig


def test_the_per_tick_flight_flies_the_vehicle_given(monkeypatch):
    """Part 3 in process on a flat quad (4 rotors) and a two-type vehicle: every stage timed;
    the controls sized to the vehicle's rotors, not to eight."""
    from sim.simulator import Simulator
    from sitl.bench.cli import per_tick
    sizes = set()
    step = Simulator.step

    def counted(self, controls, armed):
        sizes.add((len(self.model.rotors), len(controls)))
        return step(self, controls, armed)
    monkeypatch.setattr(Simulator, "step", counted)
    for vehicle, n in (("flatquad", 4), ("hydrone", 8)):
        sizes.clear()
        per = per_tick(5.0, vehicle)
        assert all(per[k] > 0.0 for k in STAGES), (vehicle, per)
        assert sizes == {(n, n)}, (vehicle, sizes)


def test_a_bad_vehicle_is_refused_before_anything_runs():
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bench", "--vehicle", "flatquadd"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == ("hauv-sitl bench: --vehicle flatquadd: not a shipped vehicle (flatquad, "
                        "hydrone, naviator) nor a file; did you mean flatquad?\n")
