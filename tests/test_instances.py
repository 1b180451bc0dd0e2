"""Three hauv-sitl instances at once, as PX4's `-i N`: each vehicle is system N + 1 and each
instance's ground-station port hears that one system only; all three also send to one shared
port (`--out`), where a ground station hears the three and commands one by its system id, and
only that one changes."""

from __future__ import annotations

import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import development as mav

from gcs.client import Vehicle
from hauv.ports import Ports
from sitl.launcher import free_udp_port
from tests.helpers.sitlproc import Sitl


def systems_heard(ports: list[int], seconds: float) -> dict[int, set[int]]:
    """The system ids of the autopilot heartbeats arriving on each loopback port, all listened
    to at once for `seconds`."""
    conns = {p: mavutil.mavlink_connection(f"udpin:127.0.0.1:{p}", dialect="development")
             for p in ports}
    heard: dict[int, set[int]] = {p: set() for p in ports}
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            for p, conn in conns.items():
                m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.02)
                if m is not None and m.autopilot != mav.MAV_AUTOPILOT_INVALID:
                    heard[p].add(m.get_srcSystem())
    finally:
        for conn in conns.values():
            conn.close()
    return heard


def test_the_port_plan_gives_every_port_to_one_instance_and_keeps_px4s_first_ten():
    from hauv.ports import MAX_INSTANCE
    owner: dict[int, tuple[int, str]] = {}
    for n in range(MAX_INSTANCE + 1):
        p = Ports(n)
        for kind, port in (("sim", p.sim), ("gcs", p.gcs), ("api", p.api)):
            assert port not in owner, (n, kind, port, owner.get(port))
            assert 1024 <= port <= 65535
            owner[port] = (n, kind)
    assert [Ports(n).api for n in (0, 1, 9)] == [14540, 14541, 14549]  # PX4's MAVSDK ports
    assert [Ports(n).gcs for n in (0, 1)] == [14550, 14560]


@pytest.mark.sitl
def test_three_instances_are_three_systems_and_a_command_moves_only_its_own(tmp_path):
    shared = free_udp_port()
    sitls: list[Sitl] = []
    try:
        for k in range(3):  # all three started at once, then each awaited
            sitls.append(Sitl(tmp_path / f"run{k}", "--out", f"udp:127.0.0.1:{shared}",
                              sysid=None, wait=False))
        for s in sitls:
            s.ready()
        ids = {s.instance: s.instance + 1 for s in sitls}
        heard = systems_heard([shared, *(Ports(s.instance).gcs for s in sitls)], 2.5)
        for s in sitls:
            assert s.sysid == ids[s.instance]  # the banner's
            assert heard[Ports(s.instance).gcs] == {ids[s.instance]}
        assert heard[shared] == set(ids.values())
        # on the shared port, a parameter set addressed to the middle one
        a, b, c = sorted(ids)
        v = Vehicle(f"udpin:127.0.0.1:{shared}", timeout_s=20.0, sysid=ids[b])
        try:
            v.connect()
            assert v.param_set("HGT_KP", 1.35) == pytest.approx(1.35)
        finally:
            v.close()
        for n in (a, b, c):
            own = Vehicle(f"udpin:127.0.0.1:{Ports(n).gcs}", timeout_s=20.0)
            try:
                own.connect()
                assert own.ids[0] == ids[n]
                assert own.param_get("HGT_KP") == pytest.approx(1.35 if n == b else 1.2), n
            finally:
                own.close()
    finally:
        for s in sitls:
            s.close()

