"""Lossy links: through a loopback proxy that drops 20% of datagrams and duplicates 5% in each
direction, a 30-item mission with depths uploads and downloads exactly, and the whole
parameter list comes down; both ends re-request as the protocols say."""

import re
import struct

import pytest

from autopilot import paramtable
from gcs.client import Vehicle
from hauv import mission as msn
from tests.helpers.lossyproxy import LossyProxy
from tests.helpers.sitlproc import Sitl

pytestmark = pytest.mark.sitl


def f32(x: float) -> float:
    return struct.unpack("<f", struct.pack("<f", x))[0]


def test_mission_and_params_survive_a_lossy_link(tmp_path):
    sitl = Sitl(tmp_path / "logs")
    proxy = v = None
    try:
        port = int(re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)",
                             sitl.log("autopilot")).group(1))
        proxy = LossyProxy(("127.0.0.1", port), drop=0.2, dup=0.05, seed=7)
        v = Vehicle(f"udpout:127.0.0.1:{proxy.port}", timeout_s=30.0)
        v.connect()
        names = [p.name for p in v.params()]
        n = len(paramtable.load())  # the autopilot's and the read-only CA_ROTOR_COUNT
        assert len(names) == n and len(set(names)) == n
        lat, lon, alt = v.origin()
        site = msn.Site(lat, lon, alt)
        items = [msn.MissionItem(msn.NAV_TAKEOFF, alt_m=1.2)]
        for k in range(28):
            la, lo = msn.from_local(3.0 + 0.2 * k, 1.0 + 0.1 * k, site)
            items.append(msn.MissionItem(msn.NAV_WAYPOINT, lat_deg=la, lon_deg=lo,
                                         alt_m=-0.5 - 0.02 * k if k % 2 else 1.0))
        items.append(msn.MissionItem(msn.NAV_RETURN_TO_LAUNCH))
        v.mission_upload(items)
        back = v.mission_download()
        assert len(back) == len(items)
        for a, b in zip(items, back, strict=True):
            assert (a.command, a.frame) == (b.command, b.frame)
            assert (round(a.lat_deg * 1e7), round(a.lon_deg * 1e7)) == \
                (round(b.lat_deg * 1e7), round(b.lon_deg * 1e7))
            assert f32(a.alt_m) == f32(b.alt_m)
        c = proxy.counts
        print(f"through the proxy: {c['in']} datagrams, {c['dropped']} dropped, "
              f"{c['duplicated']} duplicated; 30 items exact both ways, {n} parameters")
        assert c["dropped"] > 0.1 * c["in"] and c["duplicated"] > 0
    finally:
        if v is not None:
            v.close()
        if proxy is not None:
            proxy.close()
        sitl.close()
