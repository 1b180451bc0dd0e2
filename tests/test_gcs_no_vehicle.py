"""hauv-gcs with no vehicle to talk to (no SITL: these run apart from test_gcs_cli's, whose
vehicle would otherwise idle through their timeouts): a wait that ends when the vehicle
leaves its mode, and every command timing out with its reason when nothing answers."""

from types import SimpleNamespace

import pytest

from gcs import actions as act
from gcs.client import GcsError
from sitl.launcher import free_udp_port
from tests.helpers.gcsmain import fails, gcs_main


def test_a_wait_ends_when_the_vehicle_leaves_the_mode_it_was_flying():
    """takeoff/goto/dive --wait: a failsafe's RTL is not the climb asked for (it printed
    `at 1.55 m` and exit 0 while an RTL flew through 1.5 m)."""
    hb = SimpleNamespace(custom_mode=6)
    v = SimpleNamespace(last={"HEARTBEAT": hb}, texts=["Failsafe: depth fence: RTL"],
                        mode_name=lambda n: {4: "GUIDED", 6: "RTL"}[n])
    with pytest.raises(GcsError, match=r"^the vehicle left GUIDED for RTL \(Failsafe: depth "
                                       r"fence: RTL\)$") as e:
        act.still_in(v, "GUIDED")
    assert e.value.code == 1
    hb.custom_mode = 4
    assert act.still_in(v, "GUIDED")


def test_surface_wait_ends_when_at_the_surface_or_out_of_surface():
    """surface --wait: done where SURFACE holds (SURFACE_DEPTH_M deep, within the tolerance
    a dive's wait allows), exit 1 if the vehicle leaves SURFACE first."""
    hb = SimpleNamespace(custom_mode=32)
    pos = SimpleNamespace(z=0.32)
    v = SimpleNamespace(last={"HEARTBEAT": hb, "LOCAL_POSITION_NED": pos}, texts=[],
                        mode_name=lambda n: {32: "SURFACE", 6: "RTL"}[n],
                        param_get=lambda name: {"SURFACE_DEPTH_M": 0.3}[name])

    def wait(cond, what, timeout_s):  # one look: what a wait's first pass sees
        if not cond():
            raise GcsError(f"timed out waiting for {what}", 3)
    v.wait = wait
    assert act.wait_surfaced(v, 5.0) == 0.3
    pos.z = 1.0  # still rising
    with pytest.raises(GcsError, match="the vehicle at -0.3 m") as e:
        act.wait_surfaced(v, 5.0)
    assert e.value.code == 3
    hb.custom_mode = 6
    with pytest.raises(GcsError, match=r"^the vehicle left SURFACE for RTL$") as e:
        act.wait_surfaced(v, 5.0)
    assert e.value.code == 1


@pytest.mark.parametrize("args", [["status"], ["watch"], ["mission", "show"],
                                  ["mission", "clear"], ["param", "list"]])
def test_no_vehicle_times_out_with_a_reason(args):
    port = free_udp_port()  # off the instances' plan: no SITL instance sends there
    r = gcs_main("--connect", f"udpin:127.0.0.1:{port}", "--timeout", "1", *args)
    fails(r, 3, f"timed out waiting for a heartbeat from a vehicle on udpin:127.0.0.1:{port}")
