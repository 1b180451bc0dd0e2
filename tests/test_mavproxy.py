"""MAVProxy 1.8.75, headless on a pipe, against `hauv-sitl` (both processes, real time), as a
user drives it: it connects, fetches every parameter, sets one (kept in --state-dir), loads a
QGC WPL mission with underwater waypoints, lists it and saves it back equal, switches modes by
name (the water modes too, with our MAVProxy module), arms and disarms, and hears a refusal's
reason. And with --identity px4, by pymavlink's PX4 mode names (POSCTL, LOITER, MISSION...),
which MAVProxy 1.8.75 can send only with our module, and PX4's parameter names."""

import importlib.util
import time

import pytest
import yaml

import missions
from autopilot import paramtable
from autopilot.loop import load_values
from hauv import mission as msn
from hauv import missionfile as mf
from tests.helpers.sitlproc import Child, Sitl, mavproxy

pytestmark = [pytest.mark.sitl, pytest.mark.clients, pytest.mark.skipif(
    importlib.util.find_spec("MAVProxy") is None,
    reason="MAVProxy is not installed: pip install --no-deps MAVProxy pyserial")]


def wpl_rows(text: str) -> list[list[float]]:
    return [[float(x) for x in line.split("\t")] for line in text.splitlines()[1:] if line]


def until(mp: Child, command: str, pattern: str, timeout_s: float = 10.0) -> None:
    """Send command every half second until its output matches pattern."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        mp.send(command)
        try:
            mp.expect(pattern, 0.5)
            return
        except AssertionError:
            continue
    raise AssertionError(f"{command!r} never printed {pattern!r}")


def test_mavproxy_params_mission_modes_and_arming(tmp_path):
    site = msn.site_from_values(load_values())
    items = mf.load(missions.path("naviator"), site).items
    assert min(it.alt_m for it in items) < 0.0  # the dive's waypoints are depths
    plan = tmp_path / "naviator.waypoints"
    plan.write_text(mf.format_wpl(items, site))
    sitl = Sitl(tmp_path / "logs", "--state-dir", str(tmp_path / "state"))
    mp = None
    try:
        mp = mavproxy(sitl, tmp_path)
        n = len(paramtable.load())  # the autopilot's and the read-only CA_ROTOR_COUNT
        mp.expect(rf"Received {n} parameters", 30)
        mp.send("param set HGT_KP 1.25")
        until(mp, "param show HGT_KP", r"HGT_KP\s+1\.25\b")  # once the echo has come
        saved = yaml.safe_load((tmp_path / "state" / "params.yaml").read_text())
        assert saved["HGT_KP"] == pytest.approx(1.25)
        mp.send("param set HGT_KP 1000")  # beyond its declared maximum: refused, kept
        mp.expect(r"Param refused: HGT_KP", 10)
        mp.drain(1.0)
        mp.send("param show HGT_KP")
        mp.expect(r"HGT_KP\s+1\.25\b", 10)

        mp.send(f"wp load {plan}")
        mp.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 20)
        mp.send("wp list")
        mp.expect(rf"Requesting {len(items) + 1} waypoints", 10)
        listed = [mp.expect(r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) (-?[\d.]+) p1=", 10)
                  for _ in range(len(items) + 1)]
        for m, it in zip(listed[1:], items, strict=True):  # the wire: degE7 exact, alt float32
            cmd, frame, lat, lon, alt = (float(x) for x in m.groups())
            assert (cmd, frame) == (it.command, it.frame)
            assert round(lat * 1e7) == round(it.lat_deg * 1e7)
            assert round(lon * 1e7) == round(it.lon_deg * 1e7)
            assert alt == pytest.approx(it.alt_m, abs=1e-6)
        back = tmp_path / "back.waypoints"
        mp.send(f"wp save {back}")
        mp.expect(rf"Saved {len(items) + 1} waypoints to {back}", 20)
        sent, got = wpl_rows(plan.read_text()), wpl_rows(back.read_text())
        assert len(sent) == len(got) == len(items) + 1
        for a, b in zip(sent, got, strict=True):
            assert a[:4] == b[:4] and a[11] == b[11]  # seq, current, frame, command, autocontinue
            assert a[4:8] == pytest.approx(b[4:8], abs=1e-6)
            assert a[8:10] == pytest.approx(b[8:10], abs=5e-7)  # MAVProxy saves 6 decimals
            assert a[10] == pytest.approx(b[10], abs=1e-3)
        assert any(row[10] < 0 for row in got)

        mp.send("mode POSHOLD")
        mp.expect(r"COMMAND_ACK: DO_SET_MODE: ACCEPTED", 10)
        mp.expect(r"^POSHOLD>|Mode POSHOLD", 10)
        mp.send("mode GUIDED")
        mp.expect(r"AP: Mode GUIDED", 10)
        mp.send("mode 31")  # CRUISE, a water mode, by number: refused in the air, with why
        mp.expect(r"CRUISE: not available in the air", 10)
        mp.send("module load gcs.mavproxy_hauv")  # our names for the water modes
        mp.expect(r"hauv: modes 30 DEPTH_HOLD, 31 CRUISE, 32 SURFACE, 33 DIVE, 34 BREACH", 10)
        mp.send("mode DIVE")  # now by name; on the pad it is refused, with why
        mp.expect(r"DIVE: over the pad", 10)
        mp.send("arm throttle")
        mp.expect(r"^ARMED", 10)
        mp.send("disarm")
        mp.expect(r"^DISARMED", 10)
        log = sitl.log("autopilot")
        assert "Armed" in log and "Disarmed" in log
    finally:
        if mp is not None:
            mp.close()
        sitl.close()


def test_mavproxy_with_the_px4_identity_uses_px4s_names(tmp_path):
    site = msn.site_from_values(load_values())
    items = mf.load(missions.path("naviator"), site).items
    plan = tmp_path / "naviator.waypoints"
    plan.write_text(mf.format_wpl(items, site))
    sitl = Sitl(tmp_path / "logs", "--identity", "px4", "--state-dir", str(tmp_path / "state"))
    mp = None
    try:
        mp = mavproxy(sitl, tmp_path)
        mp.expect(r"Mode LOITER", 10)  # GUIDED at boot: PX4's Hold, AUTO.LOITER
        n = len(paramtable.load({"MAV_IDENTITY": 1}))  # ours, then PX4's names
        mp.expect(rf"Received {n} parameters", 30)
        mp.send("param set MIS_TAKEOFF_ALT 2.5")  # PX4's name for TKOFF_ALT_M: one value
        until(mp, "param show TKOFF_ALT_M", r"TKOFF_ALT_M\s+2\.5\b")
        saved = yaml.safe_load((tmp_path / "state" / "params.yaml").read_text())
        assert saved == {"TKOFF_ALT_M": 2.5}
        mp.send("param set SYS_AUTOSTART 0")
        mp.expect(r"Param refused: SYS_AUTOSTART: read-only", 10)

        mp.send(f"wp load {plan}")
        mp.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", 20)
        mp.send("mode POSCTL")  # MAVProxy 1.8.75 cannot send a PX4 mode by name on its own
        mp.expect(r"required argument is not a float", 10)
        mp.send("module load gcs.mavproxy_hauv")
        mp.expect(r"hauv: PX4 modes DEPTH_HOLD \(20\), CRUISE \(21\), SURFACE \(22\), "
                  r"DIVE \(23\), BREACH \(24\)", 10)
        for name, ours in (("POSCTL", "POSHOLD"), ("ALTCTL", "ALT_HOLD"),
                           ("STABILIZED", "STABILIZE"), ("MISSION", "AUTO"),
                           ("LOITER", "GUIDED")):
            mp.send(f"mode {name}")
            mp.expect(rf"AP: Mode {ours}\b", 10)
            mp.expect(rf"^{name}>|Mode {name}", 10)
        mp.send("mode DIVE")  # ours, by name too; on the pad it is refused, with why
        mp.expect(r"DIVE: over the pad", 10)
        mp.send("arm throttle")
        mp.expect(r"^ARMED", 10)
        mp.send("disarm")
        mp.expect(r"^DISARMED", 10)
    finally:
        if mp is not None:
            mp.close()
        sitl.close()
