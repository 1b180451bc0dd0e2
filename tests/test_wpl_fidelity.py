"""A QGC WPL file is one mission on the vehicle whichever client uploads it: MAVProxy's
`wp load` and hauv-gcs's `mission upload` both send it as written (its home line as seq 0,
flagged current; DO_JUMP targets counting that line; param4 0), through links that lose 10 %
(MAVProxy's) and 20 % (hauv-gcs's) of datagrams and repeat 5 % each way, and the vehicle keeps
the same list from both; a
download (hauv-gcs `mission download`) gives the file back field by
field (MAVProxy's `wp save` of it: tests/test_mavproxy.py, on a clean link)."""

import dataclasses
import importlib.util
import math
import re
import sys

import pytest

from autopilot.loop import load_values
from gcs import actions as act
from gcs.client import Vehicle
from hauv import mission as msn
from hauv import missionfile as mf
from tests.helpers.lossyproxy import LossyProxy
from tests.helpers.sitlproc import Child, Sitl

pytestmark = [pytest.mark.sitl, pytest.mark.clients, pytest.mark.skipif(
    importlib.util.find_spec("MAVProxy") is None,
    reason="MAVProxy is not installed: pip install --no-deps MAVProxy pyserial")]


def planner_file(site: msn.Site) -> str:
    """A WPL file as MAVProxy or Mission Planner writes one: home first (current), param4 0 for
    "no heading" and one real heading, a depth, a DO_JUMP numbered from home."""
    def at(n: float, e: float) -> str:
        la, lo = msn.from_local(n, e, site)
        return f"{la:.8f}\t{lo:.8f}"
    rows = [f"0\t1\t0\t16\t0\t0\t0\t0\t{site.home_lat_deg:.8f}\t{site.home_lon_deg:.8f}\t"
            f"{site.surface_alt_amsl_m:.6f}\t1",
            "1\t0\t3\t22\t0\t0\t0\t0\t0.00000000\t0.00000000\t1.200000\t1",
            f"2\t0\t3\t16\t0\t0\t0\t0\t{at(4.0, 0.0)}\t1.000000\t1",
            f"3\t0\t3\t16\t0\t0\t0\t90\t{at(4.0, 0.0)}\t-1.350000\t1",
            f"4\t0\t3\t16\t2\t0\t0\t0\t{at(8.0, 1.0)}\t-1.000000\t1",
            "5\t0\t2\t177\t2\t1\t0\t0\t0.00000000\t0.00000000\t0.000000\t1",
            "6\t0\t3\t20\t0\t0\t0\t0\t0.00000000\t0.00000000\t0.000000\t1"]
    return "QGC WPL 110\n" + "\n".join(rows) + "\n"


def rows(text: str) -> list[list[float]]:
    return [[float(x) for x in line.split()] for line in text.splitlines()[1:] if line.strip()]


def same_rows(a: list[list[float]], b: list[list[float]]) -> None:
    """Row for row, field for field, to the wire's resolution (float32, degE7)."""
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x[0] == y[0] and x[2:4] == y[2:4] and x[11] == y[11], (x, y)
        assert x[4:8] == pytest.approx(y[4:8], abs=1e-6), (x, y)  # float32 on the wire
        assert x[8:10] == pytest.approx(y[8:10], abs=1.01e-7), (x, y)
        assert x[10] == pytest.approx(y[10], abs=1e-3), (x, y)


def as_rows(items: list[msn.MissionItem]) -> list[list[float]]:
    """The wire list as WPL rows (current flags aside: the vehicle's own say where it is)."""
    return [[k, 0, it.frame, it.command, it.param1, it.param2, it.param3, it.param4,
             it.lat_deg, it.lon_deg, it.alt_m, int(it.autocontinue)]
            for k, it in enumerate(items)]


def test_mavproxy_and_hauv_gcs_put_one_wpl_file_on_the_vehicle_through_a_lossy_link(tmp_path):
    site = msn.site_from_values(load_values())
    plan = tmp_path / "planner.waypoints"
    plan.write_text(planner_file(site))
    want = rows(plan.read_text())
    sitl = Sitl(tmp_path / "logs")
    to_mavproxy = to_ours = mp = v = None
    try:
        # the autopilot's own GCS socket, which answers whoever sends to it (udpout clients)
        gcs = ("127.0.0.1", int(re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)",
                                          sitl.log("autopilot")).group(1)))
        # MAVProxy answers no request once it has sent the last item, so a lost last item
        # cancels its upload: its link loses 10 %, ours 20 %
        to_mavproxy = LossyProxy(gcs, drop=0.1, dup=0.05, seed=3)
        to_ours = LossyProxy(gcs, drop=0.2, dup=0.05, seed=4)
        mp = Child([sys.executable, "-m", "MAVProxy.mavproxy", "--nowait",
                    f"--master=udpout:127.0.0.1:{to_mavproxy.port}",
                    f"--state-basedir={tmp_path}"], cwd=tmp_path)
        mp.expect(r"Detected vehicle 1:1", 30)
        for attempt in range(8):  # MAVProxy sends MISSION_COUNT once: lost, it waits for
            mp.send(f"wp load {plan}")  # ever (and the vehicle's one ACK may be lost), so a
            try:  # user loads again
                mp.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 4)
                break
            except AssertionError:
                assert attempt < 7, "MAVProxy's wp load never got an ACCEPTED through the link"
        v = Vehicle(f"udpout:127.0.0.1:{to_ours.port}", timeout_s=30.0)
        v.connect()
        by_mavproxy = v.mission_download()
        same_rows(as_rows(by_mavproxy), want)

        assert act.upload(v, str(plan)) == len(want) - 1  # the same file, by hauv-gcs
        by_us = v.mission_download()
        assert len(by_us) == len(by_mavproxy)
        for a, b in zip(by_us, by_mavproxy, strict=True):  # the same wire list: every field
            assert a.param4 == b.param4 or math.isnan(a.param4) and math.isnan(b.param4)
            assert dataclasses.replace(a, lat_deg=0.0, lon_deg=0.0, param4=0.0) == \
                dataclasses.replace(b, lat_deg=0.0, lon_deg=0.0, param4=0.0), (a, b)
            # degE7: MAVProxy truncates (int(x * 1e7)), hauv-gcs rounds to the nearest, as
            # MAVSDK does: a file's 8th decimal can put them one unit (1.1 cm) apart
            assert abs(a.lat_deg - b.lat_deg) <= 1.01e-7 and abs(a.lon_deg - b.lon_deg) <= 1.01e-7
        assert math.isnan(msn.MissionItem(16).param4) and by_us[2].param4 == 0.0  # as written

        back = tmp_path / "back.waypoints"  # hauv-gcs mission download: the file again
        back.write_text(mf.dumps(mf.split_home(by_us, site)[0], back, site))
        same_rows(rows(back.read_text()), want)
        c = to_mavproxy.counts
        assert c["dropped"] > 0 and to_ours.counts["dropped"] > 0
    finally:
        for x in (v, to_mavproxy, to_ours, mp):
            if x is not None:
                x.close()
        sitl.close()
