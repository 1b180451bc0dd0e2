"""The pytest plugin as a user meets it: the example of docs/testing.md, copied out of the page
into a folder of its own, run by a plain `python -m pytest` (the plugin found through its entry
point, no conftest), two tests at once under xdist; a failing one shows where the logs are."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink import mavutil

from sim.truthlog import read
from sitl.harness import last_row

ROOT = Path(__file__).resolve().parent.parent
FAILING = '''

def test_fails_on_purpose(hauv_sitl):
    hauv_sitl.vehicle.takeoff(1.0)
    assert hauv_sitl.truth().up_m > 5.0, "on purpose"
'''


def docs_example() -> str:
    """The first python block of docs/testing.md, the page's example test."""
    text = (ROOT / "docs" / "testing.md").read_text()
    return re.search(r"```python\n(.*?)```", text, re.S).group(1)


def span_s(tlog: Path) -> tuple[float, float]:
    """The first and last arrival times in a tlog (s since 1970)."""
    m = mavutil.mavlink_connection(str(tlog), dialect="development")
    first = last = None
    while (msg := m.recv_match()) is not None:
        first = first or msg._timestamp
        last = msg._timestamp
    m.close()
    assert first is not None, f"{tlog}: empty"
    return first, last


@pytest.mark.sitl
def test_docs_example_passes_in_parallel_and_a_failure_shows_the_logs(tmp_path):
    (tmp_path / "test_example.py").write_text(docs_example() + FAILING)
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    base = tmp_path / "base"
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "2", "-p",
                          "no:cacheprovider", f"--basetemp={base}"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    out = run.stdout + run.stderr
    assert "1 failed, 1 passed" in out, out
    # the failure's report names the logs, and they are there
    section = out.split("hauv-sitl ---", 1)[1]
    paths = [Path(p) for p in re.findall(r"^(?:tlog|truth|autopilot log|sim log):\s+(\S+)",
                                         section, re.M)]
    assert len(paths) == 4 and all(p.is_file() for p in paths), section
    assert "last lines of sitl-autopilot.log" in section and "Armed" in section
    # two SITLs, each on ports of its own, flying at the same time
    tlogs = sorted(base.rglob("sitl.tlog"))
    assert len(tlogs) == 2, tlogs
    listens = {re.search(r"simulator on (\S+);", (t.parent / "sitl-autopilot.log").read_text())
               .group(1) for t in tlogs}
    assert len(listens) == 2, listens
    (a0, a1), (b0, b1) = (span_s(t) for t in tlogs)
    assert max(a0, b0) < min(a1, b1), "the two tests did not run at the same time"
    # the example went under and came back to stand on the pad (its truth's last row can
    # still say armed: the SITL ends as soon as the ground station has seen the disarm)
    example = next(t for t in tlogs if "dive_and_back" in str(t))
    row = last_row(example.parent / "sitl-truth.csv")
    assert row is not None and abs(row["up_m"] - 0.23) < 0.05, row
    assert min(read(example.parent / "sitl-truth.csv")["up_m"]) < -0.7


def test_marker_options_merge_nearest_last_and_refuse_unknown_names(pytester):
    pytester.makepyfile("""
        import pytest
        from sitl.pytest_plugin import options

        @pytest.mark.hauv_sitl(seed=1, speedup=1)
        class TestMerge:
            @pytest.mark.hauv_sitl(seed=2)
            def test_nearest(self, request):
                assert options(request.node) == {"seed": 2, "speedup": 1}

        @pytest.mark.hauv_sitl(sede=3)
        def test_typo(request):
            options(request.node)

        def test_uses_fixture(hauv_sitl):
            pass

        def test_plain():
            pass
    """)
    r = pytester.runpytest("-p", "no:cacheprovider", "-k", "not uses_fixture")
    r.assert_outcomes(passed=2, failed=1)
    r.stdout.fnmatch_lines(["*unknown sede; the options are speedup, seed, params, world, "
                            "mission*"])
    r = pytester.runpytest("-p", "no:cacheprovider", "-m", "not hauv_sitl", "--collect-only",
                           "-q")
    out = r.stdout.str()
    assert "test_plain" in out and "test_uses_fixture" not in out, out
