"""hauv-gcs against `hauv-sitl --identity px4` (both processes, lockstep): it reads the mode
names from AVAILABLE_MODES (PX4's) and shows ours beside them, takes a mode by either name,
sends PX4's DO_SET_MODE and an AMSL takeoff altitude, flies takeoff, goto and RTL, and its log
summary decodes the tlog's PX4 heartbeats as our modes."""

from __future__ import annotations

import pytest

from tests.helpers.gcsmain import gcs_main
from tests.helpers.sitlproc import Sitl

pytestmark = pytest.mark.sitl


def test_hauv_gcs_status_modes_and_a_flight_under_px4(tmp_path):
    sitl = Sitl(tmp_path / "logs", "--identity", "px4", speedup=0, idle_speedup=1.0)
    try:
        def gcs(*args: str):
            r = gcs_main("--connect", f"udpin:127.0.0.1:{sitl.ports.gcs}", *args)
            return r.returncode, r.stdout + r.stderr

        code, out = gcs("status")
        assert code == 0 and out.splitlines()[0] == "mode GUIDED (PX4 Hold), disarmed", out
        for asked, shown in (("POSHOLD", "POSHOLD"), ("Altitude", "ALT_HOLD"),
                             ("hold", "GUIDED"), ("position", "POSHOLD")):
            assert gcs("mode", asked) == (0, f"mode {shown}\n"), asked
        code, out = gcs("status")
        assert out.splitlines()[0] == "mode POSHOLD (PX4 Position), disarmed", out
        code, out = gcs("mode", "Depth Hold")  # PX4's name of ours: refused in the air, why
        assert code == 1 and "DEPTH_HOLD: not available in the air" in out, out
        code, out = gcs("mode", "FLY_AWAY")
        assert code == 2 and "Hold (" in out and "Depth Hold (" in out, out
        code, out = gcs("takeoff", "1.5", "--wait", "60")  # AMSL on the wire: surface + 1.5
        assert code == 0 and "taking off to 1.5 m" in out and "at 1." in out, out
        code, out = gcs("goto", "2", "0", "1.5", "--wait", "60")
        assert code == 0 and "there" in out, out
        code, out = gcs("status")
        assert out.splitlines()[0] == "mode GUIDED (PX4 Hold), ARMED", out
        code, out = gcs("rtl", "--wait", "90")
        assert code == 0, out
        tlog = next((tmp_path / "logs").glob("*.tlog"))
    finally:
        sitl.close()
    out = gcs_main("log", "summary", str(tlog)).stdout
    modes = next(line for line in out.splitlines() if line.startswith("modes: "))
    for ours in ("GUIDED", "POSHOLD", "ALT_HOLD", "RTL"):
        assert ours in modes, modes
    assert "Mode(" not in modes, modes
