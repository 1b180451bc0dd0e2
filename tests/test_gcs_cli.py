"""hauv-gcs as a user runs it, against hauv-sitl (both processes, lockstep as fast as it goes):
every subcommand, each with a failure path and its exit code and message; a WPL, a .plan and
a YAML mission each uploaded, downloaded back equal and flown in AUTO to the landing; params
set, got, saved and loaded; the recorded tlog summarised and plotted."""

import contextlib
import io
import subprocess
import sys
import time

import pytest

from autopilot import paramtable
from gcs import cli as gcs_cli
from hauv import mission as msn
from hauv import missionfile as mf
from tests.helpers.gcsmain import fails, gcs_main
from tests.helpers.sitlproc import Sitl

pytestmark = [pytest.mark.sitl,  # one worker flies the module's SITL for all its tests
              pytest.mark.xdist_group("test_gcs_cli")]

MISSION = """mission:
  - takeoff: {alt: 1.2}
  - waypoint: {north: 4, east: 0, alt: 1.0}
  - waypoint: {north: 4, east: 0, alt: -0.8}
  - speed: {m_s: 1.5}
  - waypoint: {north: 4, east: 0.5, alt: 1.2}
  - rtl: {}
"""


@pytest.fixture(scope="module")
def sitl(tmp_path_factory):
    s = Sitl(tmp_path_factory.mktemp("gcs_cli"), speedup=0)
    try:
        ready(s)
        yield s
    finally:
        s.close()


def ready(s: Sitl) -> None:
    """Wait, as a user would, until SYS_STATUS says the vehicle would arm."""
    from tests.helpers.udpgcs import Gcs
    g = Gcs(s.ports.gcs)
    try:
        g.wait_armable()
    finally:
        g.conn.close()


def gcs_process(sitl, *args: str, timeout_s: float = 180.0) -> subprocess.CompletedProcess:
    """hauv-gcs as its own process, as the console script runs it."""
    return subprocess.run([sys.executable, "-m", "gcs.cli", "--connect",
                           f"udpin:127.0.0.1:{sitl.ports.gcs}", *args],
                          capture_output=True, text=True, timeout=timeout_s)


def gcs(sitl, *args: str) -> subprocess.CompletedProcess:
    """hauv-gcs's main() in this process (the code the console script calls, without a
    Python start for each of the many commands here); its exit code, stdout and stderr.
    Every wait in it is bounded by its own --timeout or --wait."""
    return gcs_main("--connect", f"udpin:127.0.0.1:{sitl.ports.gcs}", *args)


def ok(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 0, r.stdout + r.stderr
    return r.stdout


def same_missions(a: list[msn.MissionItem], b: list[msn.MissionItem]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert (x.command, round(x.lat_deg * 1e7), round(x.lon_deg * 1e7)) == \
            (y.command, round(y.lat_deg * 1e7), round(y.lon_deg * 1e7))
        assert abs(x.alt_m - y.alt_m) <= 1e-3, (x, y)
        assert (x.alt_m < 0) == (y.alt_m < 0)


@pytest.mark.parametrize("ext", [".waypoints", ".plan", ".yaml"])
def test_a_mission_file_uploads_downloads_equal_and_one_flies(sitl, tmp_path, ext):
    site = msn.Site(40.5215, -74.4613, 20.0)  # world.yaml's home, as the vehicle reports it
    items = mf.parse_yaml(MISSION, site)
    path = tmp_path / f"m{ext}"
    path.write_text(mf.dumps(items, path, site))
    assert "uploaded 6 items" in ok(gcs(sitl, "mission", "upload", str(path)))
    back = tmp_path / f"back{ext}"
    assert "downloaded 6 items" in ok(gcs(sitl, "mission", "download", str(back)))
    same_missions(mf.read_items(path, site), mf.read_items(back, site))
    assert any(it.alt_m < 0 for it in mf.read_items(back, site))
    if ext == ".waypoints":  # the same items whatever the file: one of them is flown
        out = ok(gcs(sitl, "mission", "start", "--wait", "150"))
        assert "mission complete, landed and disarmed" in out
        assert "  reached item 2 (seq 1)\n" in out and "  reached item 3 (seq 2)\n" in out, \
            out  # progress, numbered as status numbers items


def test_flying_commands_and_their_refusals(sitl):
    fails(gcs_process(sitl, "takeoff", "500"), 1, "MAV_RESULT_DENIED: Takeoff: altitude must be")
    out = ok(gcs_process(sitl, "takeoff", "1.5", "--wait", "60"))
    assert "armed" in out and "taking off to 1.5 m" in out
    fails(gcs(sitl, "disarm"), 1, "DENIED: Disarm: flying")
    fails(gcs(sitl, "reboot"), 1, "DENIED: Reboot: disarm first")
    fails(gcs(sitl, "surface"), 1, "SURFACE: not available in the air")
    fails(gcs(sitl, "goto", "1", "2"), 2, "give N E U")
    fails(gcs(sitl, "goto", "0", "0", "-1"), 1, "a dive there would land on the pad")
    assert "there" in ok(gcs(sitl, "goto", "4", "3", "1.2", "--wait", "60"))
    fails(gcs(sitl, "dive", "-1"), 2, "dive DEPTH must be metres below the surface")
    assert "depth" in ok(gcs(sitl, "dive", "0.8", "--wait", "60"))
    status = ok(gcs(sitl, "status"))
    assert "medium water" in status and "wet rotors: 1, 2, 3, 4, 5, 6, 7, 8 (of 8)" in status
    fails(gcs(sitl, "land"), 1, "LAND: not available under water")
    fails(gcs(sitl, "mode", "LOITER"), 2, "no mode 'LOITER'; modes: STABILIZE")
    ok(gcs(sitl, "surface"))
    assert "mode BREACH" in ok(gcs(sitl, "mode", "breach"))
    fails(gcs(sitl, "rtl", "--wait", "0.5"), 3, "timed out waiting for the landing")
    assert "landed and disarmed" in ok(gcs(sitl, "rtl", "--wait", "120"))
    fails(gcs(sitl, "arm"), 1, "Arm: not in RTL")
    ok(gcs(sitl, "mode", "GUIDED"))
    assert "armed" in ok(gcs(sitl, "arm"))
    assert "disarmed" in ok(gcs(sitl, "disarm"))  # on the pad


def test_reboot_mission_set_and_the_instance_flag(sitl, tmp_path):
    # --instance N: its ground-station port (the tests' vehicles are all system 1)
    by_instance = gcs_main("--instance", str(sitl.instance), "--sysid", "1", "status")
    assert by_instance.returncode == 0 and "mode " in by_instance.stdout, by_instance.stderr
    fails(gcs_main("--instance", "100", "status"), 2, "--instance must be an instance number, "
                                                      "0 to 99")
    path = tmp_path / "m.yaml"
    path.write_text(MISSION)
    ok(gcs(sitl, "mission", "upload", str(path)))
    assert ok(gcs(sitl, "mission", "set", "3")).strip() == "next item: 4 (seq 3)"
    fails(gcs(sitl, "mission", "set", "30"), 1, "Mission: item 30 is not (items 0..5)")
    fails(gcs(sitl, "mission", "set", "x"), 2, "mission set: 'x' is not an item number")
    fails(gcs(sitl, "mission", "set"), 2, "mission set: needs a SEQ")
    # home (DO_SET_HOME): moved, refusals keep it, a boot's home is the pad again
    assert ok(gcs(sitl, "home")).startswith("home N 0.00 E 0.00 m from the pad's centre (")
    assert ok(gcs(sitl, "home", "5", "-2")).startswith("home N 5.00 E -2.00 m")
    fails(gcs(sitl, "home", "9000", "0"), 1, "DENIED: Home: 9000 m from the pad, beyond")
    fails(gcs(sitl, "home", "--lat", "95", "--lon", "0"), 2, "--lat must be degrees of latitude")
    for bad in (("x",), ("1",), ("nan", "0"), ("1", "2", "--lat", "40")):
        fails(gcs(sitl, "home", *bad), 2, "home")
    assert ok(gcs(sitl, "home")).startswith("home N 5.00 E -2.00 m")
    out = ok(gcs(sitl, "reboot", "--wait", "30"))  # boots again: calibration, then armable
    assert out.splitlines() == ["rebooting", "booted, ready to arm"]
    assert ok(gcs(sitl, "home")).startswith("home N 0.00 E 0.00 m")
    assert "Rebooting: booting again, disarmed" in sitl.log("autopilot")
    assert "6 items" in ok(gcs(sitl, "mission", "show"))  # the mission kept
    ok(gcs(sitl, "mission", "clear"))


def test_mode_numbers_goto_says_where_and_surface_waits(sitl):
    """`mode 4` (MAVProxy's numbers) was refused; goto answered in degrees only, not the
    metres typed; `surface --wait` was not taken (dive, goto, takeoff and rtl wait)."""
    fails(gcs(sitl, "mode", "5"), 2, "no mode 5; modes: STABILIZE (0), ALT_HOLD (2), AUTO (3), "
                                     "GUIDED (4),")
    assert ok(gcs(sitl, "mode", "4")).strip() == "mode GUIDED (4)"
    ok(gcs(sitl, "takeoff", "1.0", "--wait", "60"))
    out = ok(gcs(sitl, "goto", "2", "-1", "1", "--wait", "60")).splitlines()
    assert out[0].startswith("going to N 2.00 E -1.00 m from the pad at 1 m (40.52"), out
    assert out[1] == "there"
    lat, lon = out[0].split("(")[1].rstrip(")").split(", ")
    out = ok(gcs(sitl, "goto", "--lat", lat, "--lon", lon, "--alt", "-0.6", "--wait", "60"))
    assert out.startswith("going to N 2.00 E -1.00 m from the pad at 0.6 m depth ("), out
    out = ok(gcs(sitl, "surface", "--wait", "60")).splitlines()
    assert out[0] == "surfacing" and out[1].startswith("at the surface, 0.") \
        and out[1].endswith(" m depth (SURFACE holds 0.3 m)"), out
    assert "mode SURFACE" in ok(gcs(sitl, "status"))
    assert "landed and disarmed" in ok(gcs(sitl, "rtl", "--wait", "120"))


def test_land_and_watch(sitl):
    ok(gcs(sitl, "takeoff", "1.0", "--wait", "60"))
    assert "landed and disarmed" in ok(gcs(sitl, "land", "--wait", "60"))
    out = ok(gcs(sitl, "watch", "--seconds", "1", "--every", "0.3"))
    assert out.count("mode ") >= 2 and "disarmed" in out


def test_each_request_is_asked_once(sitl, monkeypatch):
    """A command asks once for what it needs, and the acks of the heartbeat requests the
    connection sent are taken there, not left to pass for the next REQUEST_MESSAGE's (an ack
    names the command only: a refusal of that one would go unseen)."""
    from pymavlink.dialects.v20 import development as mav

    from gcs.client import Vehicle
    v = Vehicle(f"udpin:127.0.0.1:{sitl.ports.gcs}")
    try:
        v.connect()
        v.pump(0.2)
        assert "COMMAND_ACK" not in v.last, v.last["COMMAND_ACK"]
    finally:
        v.close()
    sent = []
    send = mav.MAVLink.command_long_send

    def counted(self, *args, **kw):
        sent.append((args[2], args[4]))  # command, param1
        return send(self, *args, **kw)
    monkeypatch.setattr(mav.MAVLink, "command_long_send", counted)
    ok(gcs(sitl, "mode", "GUIDED"))
    modes = (mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES)
    assert sent.count(modes) == 1, sent


def test_mission_show_clear_start_and_refusals(sitl, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("mission:\n  - takeoff: {alt: 1}\n  - waypoint: {north: 4, alt: 1, x: 2}\n")
    fails(gcs(sitl, "mission", "upload", str(bad)), 2, "bad.yaml:3: item 1: waypoint has no x")
    deep = tmp_path / "deep.yaml"
    deep.write_text("mission:\n  - takeoff: {alt: 1}\n  - waypoint: {north: 4, alt: -9}\n")
    fails(gcs(sitl, "mission", "upload", str(deep)), 1,
          "mission refused: MAV_MISSION_INVALID_PARAM7")
    fails(gcs(sitl, "mission", "upload", str(tmp_path / "none.yaml")), 2, "No such file")
    good = tmp_path / "good.yaml"
    good.write_text(MISSION)
    ok(gcs(sitl, "mission", "upload", str(good)))
    shown = ok(gcs(sitl, "mission", "show"))
    assert "NAV_WAYPOINT" in shown and "-0.8 m" in shown and "6 items" in shown
    fails(gcs(sitl, "mission", "download", str(tmp_path / "m.xyz")), 2, "unknown extension")
    assert "mission started" in ok(gcs(sitl, "mission", "start"))
    fails(gcs(sitl, "mission", "clear"), 1, "MAV_MISSION_DENIED: Mission: AUTO is flying")
    assert "landed and disarmed" in ok(gcs(sitl, "rtl", "--wait", "120"))
    assert "mission cleared" in ok(gcs(sitl, "mission", "clear"))
    assert "0 items" in ok(gcs(sitl, "mission", "show"))
    fails(gcs(sitl, "mission", "start"), 1, "Mission: none loaded")
    fails(gcs(sitl, "mission", "upload"), 2, "mission upload: needs a FILE")


def test_params_set_get_save_load(sitl, tmp_path):
    assert ok(gcs(sitl, "param", "get", "HGT_KP")).split() == ["HGT_KP", "1.2"]
    assert ok(gcs(sitl, "param", "set", "HGT_KP", "1.35")).split() == ["HGT_KP", "1.35"]
    fails(gcs(sitl, "param", "set", "HGT_KP", "999"), 1,
          "HGT_KP refused (still 1.35): MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE: Param refused")
    fails(gcs(sitl, "param", "get", "NOPE"), 2, "no parameter NOPE")
    t0 = time.monotonic()  # PARAM_ERROR: at once, not after the --timeout
    fails(gcs(sitl, "param", "set", "NOPE", "1"), 2,
          "no parameter NOPE: MAV_PARAM_ERROR_DOES_NOT_EXIST")
    assert time.monotonic() - t0 < 3.0
    listed = ok(gcs(sitl, "param", "list", "CUT_*")).splitlines()
    cut = [name for name in paramtable.load().names if name.startswith("CUT_")]
    assert sorted(x.split()[0] for x in listed) == sorted(cut) and len(cut) >= 6, listed
    for ext in (".parm", ".params"):
        saved = tmp_path / f"p{ext}"
        n = len(paramtable.load())  # the autopilot's and the read-only CA_ROTOR_COUNT
        assert f"saved {n} parameters" in ok(gcs(sitl, "param", "save", str(saved)))
        ok(gcs(sitl, "param", "set", "HGT_KP", "1.2"))
        assert "1 changed" in ok(gcs(sitl, "param", "load", str(saved)))
        assert ok(gcs(sitl, "param", "get", "HGT_KP")).split() == ["HGT_KP", "1.35"]
    other = tmp_path / "quad.parm"  # saved from a flat quad: its rotor count is its own
    other.write_text("CA_ROTOR_COUNT,4\nHGT_KP,1.3\n")
    said = ok(gcs(sitl, "param", "load", str(other)))
    assert "this one has 8 rotors, not set" in said and "1 changed" in said, said
    fails(gcs(sitl, "param", "save", str(tmp_path / "p.txt")), 2, "unknown extension")
    wrong = tmp_path / "wrong.parm"
    wrong.write_text("HGT_KP,1.3\nNOT_OURS,2\n")
    fails(gcs(sitl, "param", "load", str(wrong)), 2, "not parameters of this vehicle: NOT_OURS")
    ok(gcs(sitl, "param", "set", "HGT_KP", "1.2"))


def test_log_plot_and_summary_of_the_recorded_tlog(sitl, tmp_path):
    tlog = next(sitl.log_dir.glob("*.tlog"))
    out = gcs_main("log", "summary", str(tlog))
    assert out.returncode == 0 and "modes: GUIDED" in out.stdout, out.stderr
    png = tmp_path / "flight.png"
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "log", "plot", str(tlog), "-o",
                        str(png)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and png.stat().st_size > 20_000, r.stderr
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"not a tlog at all" * 10)
    for action in ("summary", "plot"):
        fails(gcs_main("log", action, str(junk)), 2, "no MAVLink")


def test_bad_numbers_and_files_are_one_line_and_change_nothing(sitl, tmp_path):
    for args, flag in ((["watch", "--every", "0"], "--every"),  # it printed 32,000 a second
                       (["takeoff", "1", "--wait", "-3"], "--wait"),
                       (["--timeout", "nan", "status"], "--timeout")):
        fails(gcs(sitl, *args), 2, f"{flag} must be a number of seconds")
    bad = tmp_path / "bad.yaml"
    bad.write_text("mission:\n  - takeoff: {alt: 1\n  - rtl: {}\n")  # six lines, it said
    fails(gcs(sitl, "mission", "upload", str(bad)), 2, f"{bad}:3:8: not YAML: expected ','")
    half = tmp_path / "half.parm"  # one good line, one refused: nothing is set
    half.write_text("HGT_KP,1.3\nCUT_BAND_M,999\n")
    fails(gcs(sitl, "param", "load", str(half)), 2,
          "nothing loaded: CUT_BAND_M 999 outside 0..1")
    assert ok(gcs(sitl, "param", "get", "HGT_KP")).split() == ["HGT_KP", "1.2"]
    tlog = next(sitl.log_dir.glob("*.tlog"))
    own = tlog.with_suffix(".png")  # where hauv-sitl's plot of a run goes: left alone
    own.write_bytes(b"hauv-sitl's plot")
    r = gcs_main("log", "plot", str(tlog))
    assert r.returncode == 0 and r.stdout.strip().endswith("-gcs.png"), r.stderr
    assert own.read_bytes() == b"hauv-sitl's plot"
    own.unlink()


class GonePipe(io.StringIO):
    """Standard output whose reader leaves after the first line (`| head -1`)."""

    def write(self, text: str) -> int:
        if "\n" in self.getvalue():
            raise BrokenPipeError(32, "Broken pipe")
        return super().write(text)


def test_bad_outputs_and_addresses_are_one_line_and_an_exit_code(sitl, tmp_path):
    tlog = next(sitl.log_dir.glob("*.tlog"))
    gone = tmp_path / "gone" / "x"  # a folder that does not exist
    fails(gcs(sitl, "mission", "download", f"{gone}.yaml"), 2,
          f"cannot write {gone}.yaml: No such file or directory")
    fails(gcs(sitl, "param", "save", f"{gone}.parm"), 2,
          f"cannot write {gone}.parm: No such file or directory")
    fails(gcs_main("log", "plot", str(tlog), "-o", f"{gone}.png"), 2, "No such file or directory")
    fails(gcs_main("log", "plot", str(tlog), "-o", str(tmp_path / "x.txt")), 2,
          "not supported")
    fails(gcs_main("log", "summary", str(tmp_path / "nope.tlog")), 2,
          f"{tmp_path / 'nope.tlog'}: no such file")
    fails(gcs_main("--connect", "udpin:127.0.0.1:99999", "status"), 2,
          "--connect 'udpin:127.0.0.1:99999': the port must be a number, 0 to 65535")
    from sim.plot import main as sim_plot  # hauv-sim plot, the same rule
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = sim_plot([str(next(sitl.log_dir.glob("*-truth.csv"))), "-o", f"{gone}.png"])
    assert code == 2 and err.getvalue() == (f"hauv-sim plot: cannot write {gone}.png: No such "
                                            "file or directory\n")
    for command in (["param", "list"], ["status"]):  # `| head -1`
        out, err = GonePipe(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = gcs_cli.main(["--connect", f"udpin:127.0.0.1:{sitl.ports.gcs}", *command])
        assert code == 0 and err.getvalue() == "", err.getvalue()
        assert command == ["status"] or len(out.getvalue().splitlines()) == 1
