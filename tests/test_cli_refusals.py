"""Bad flags and parameter files are refused by hauv-sitl, hauv-sim and hauv-autopilot before
anything starts: exit 2, one line naming the flag (a file's problem as FILE:LINE: reason, an
unknown name with the close declared ones), no traceback. The commands run in this process
with the step that would start something replaced by one that fails the test. And
hauv-autopilot's wait for its simulator: said after 2 s and again now and then, and with
--height or --auto bounded in wall time (exit 1 with one line)."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import pytest

import params
from sitl.launcher import free_udp_port
from tests.test_vehicles import BAD as BAD_VEHICLES

BAD_FILES = {  # name: (text, what the line says after FILE:LINE:)
    "broken": ("water_depth_m: 5\nHGT_KP: [1\n", r":3:1: not valid YAML"),
    "binary": ("water_depth_m: 5\n\udcff\udcfe\n", r":2: not a YAML text file"),
    "list": ("- 1\n- 2\n", r":1: expected a mapping"),
    "unknown": ("water_depth_m: 5\nwave_hs: 0.2\n", r":2: wave_hs: not a declared parameter"
                                                    r".*did you mean wave_hs_m"),
    "bounds": ("site:\n  water_depth_m: -4\n", r":2: water_depth_m: -4.0 m is outside"),
    "type": ("mass_kg: heavy\n", r":1: mass_kg: 'heavy' is not a number"),
    "twice": ("mass_kg: 2\nmass_kg: 2.1\n", r":2: mass_kg is set twice \(first on line 1\)"),
}


def _write(tmp_path, kind: str):
    text, said = BAD_FILES[kind]
    f = tmp_path / f"{kind}.yaml"
    f.write_bytes(text.encode("utf-8", "surrogateescape"))
    return f, re.escape(str(f)) + said


def _one_line(code: int, err: str, needle: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert re.search(needle, err), (needle, err)


def _run(main, argv: list[str], capsys) -> tuple[int, str]:
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's refusals
        code = exc.code
    return code, capsys.readouterr().err


class StartedError(AssertionError):
    """A command went on to start something although a flag was bad."""


def _never(*_a, **_k):
    raise StartedError("started although a flag was bad")


@pytest.fixture
def keep_signals():
    handlers = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    yield
    for s, h in handlers.items():
        signal.signal(s, h)


SITL_FLAGS = [  # (flags, what the one line says)
    (["--instance", "100"], r"--instance must be 0 to 99"),
    (["--sysid", "0"], r"--sysid must be 1 to 250"),
    (["--speedup", "-1"], r"--speedup must be 0 to 1000"),
    (["--speedup", "nan"], r"--speedup must be"),
    (["--idle-speedup", "-2"], r"--idle-speedup must be"),
    (["--out", "tcp:1.2.3.4"], r"--out tcp:1\.2\.3\.4: expected udp:HOST:PORT"),
    (["--out", "udp:127.0.0.1:0"], r"--out udp:127\.0\.0\.1:0: expected udp:HOST:PORT"),
    (["--out", "udp:127.0.0.1"], r"--out udp:127\.0\.0\.1: expected"),
    (["--seed", "-3"], r"--seed must be 0 to 4294967295"),
    (["--seed", "x"], r"argument --seed: invalid int value"),
    (["--duration", "-1"], r"--duration must be"),
    (["--timeout", "0"], r"--timeout must be"),
    (["--auto"], r"--auto needs --mission FILE"),
    (["--mission", "{tmp}/nope.yaml"], r"--mission \S+nope\.yaml: no such file"),
    (["--mission", "{tmp}/junk.txt"], r"--mission \S+junk\.txt: expected a top-level"),
    (["--signing-key", "{tmp}/no-key"], r"--signing-key \S+no-key: No such file"),
    (["--log-dir", "{tmp}/a-file"], r"cannot write logs in --log-dir \S+a-file"),
    (["--state-dir", "{tmp}/a-file"], r"--state-dir \S+a-file: not a folder"),
    (["--state-dir", "{tmp}/kept"], r"--state-dir \S+kept/params\.yaml:1: HGT_KP: 'x' is not"),
    (["--world", "{tmp}/ap.yaml"], r"--world \S+ap\.yaml:1: HGT_KP: not a declared parameter "
                                   r"of params/vehicle\.yaml or params/world\.yaml"),
    (["--no-such-flag"], r"unrecognized arguments: --no-such-flag"),
]


@pytest.mark.parametrize("flags, said", SITL_FLAGS, ids=lambda x: " ".join(x)[:40]
                         if isinstance(x, list) else None)
def test_hauv_sitl_refuses_each_bad_flag_before_any_child_starts(
        tmp_path, monkeypatch, capsys, keep_signals, flags, said):
    from sitl import cli
    monkeypatch.setattr(cli, "Sitl", _never)
    (tmp_path / "a-file").write_text("")
    (tmp_path / "junk.txt").write_text("not a mission\n")
    (tmp_path / "kept").mkdir()
    (tmp_path / "kept" / "params.yaml").write_text("HGT_KP: x\n")
    (tmp_path / "ap.yaml").write_text("HGT_KP: 1.0\n")  # the autopilot's: --params, not --world
    argv = [f.replace("{tmp}", str(tmp_path)) for f in flags]
    code, err = _run(cli.main, ["--instance", "47", "--log-dir", str(tmp_path / "logs"), *argv],
                     capsys)  # the last of a flag given twice counts
    _one_line(code, err, said)


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
@pytest.mark.parametrize("flag", ["--world", "--params"])
def test_parameter_files_are_refused_at_their_line_by_each_command(
        tmp_path, monkeypatch, capsys, keep_signals, kind, flag):
    from autopilot import cli as ap_cli
    from autopilot.link import sim_link
    from sim import cli as sim_cli
    from sim import server
    from sitl import cli as sitl_cli
    f, said = _write(tmp_path, kind)
    monkeypatch.setattr(sitl_cli, "Sitl", _never)
    code, err = _run(sitl_cli.main, [flag, str(f), "--instance", "47", "--log-dir",
                                     str(tmp_path / "logs")], capsys)
    _one_line(code, err, f"^hauv-sitl: {flag} " + said)
    monkeypatch.setattr(sim_link, "SimLink", _never)
    port = free_udp_port()  # never bound: refused first
    code, err = _run(ap_cli.main, ["--no-default-outs", "--sim", f"udpin:127.0.0.1:{port}",
                                   flag, str(f)], capsys)
    _one_line(code, err, "^hauv-autopilot: " + said)
    if flag == "--world":
        monkeypatch.setattr(server, "SimServer", _never)
        code, err = _run(sim_cli.main, ["--autopilot", f"127.0.0.1:{port}", "--world", str(f)],
                         capsys)
        _one_line(code, err, "^hauv-sim: " + said)


AUTOPILOT_FLAGS = [
    (["--height", "500"], r"--height 500: 500\.0 m high, not inside FENCE_ALT_M 10 m"),
    (["--height", "-40"], r"--height -40: 40\.00 m deep, not inside FENCE_DEPTH_M"),
    (["--height", "nan"], r"--height must be finite"),
    (["--out", "tcp:1.2.3.4"], r"--out: expected udp:HOST:PORT, got 'tcp:1\.2\.3\.4'"),
    (["--log-out", "udp:127.0.0.1"], r"--log-out: expected udp:HOST:PORT"),
    (["--gcs-bind", "udp:127.0.0.1:0"], r"--gcs-bind: expected udpin:HOST:PORT"),
    (["--sim-timeout", "-1"], r"--sim-timeout must be"),
    (["--sysid", "251"], r"--sysid must be 1 to 250"),
    (["--world", "{tmp}/ap.yaml"], r"\S+ap\.yaml:1: HGT_KP: not a declared parameter"),
    (["--state-dir", "{tmp}/a-file"], r"--state-dir \S+a-file: cannot use"),
    (["--instance", "x"], r"argument --instance: invalid int value"),
]


@pytest.mark.parametrize("flags, said", AUTOPILOT_FLAGS, ids=lambda x: " ".join(x)[:40]
                         if isinstance(x, list) else None)
def test_hauv_autopilot_refuses_each_bad_flag_before_it_waits(
        tmp_path, monkeypatch, capsys, keep_signals, flags, said):
    from autopilot import cli
    from autopilot.link import sim_link
    monkeypatch.setattr(sim_link, "SimLink", _never)  # listening for the simulator: too late
    (tmp_path / "a-file").write_text("")
    (tmp_path / "ap.yaml").write_text("HGT_KP: 1.0\n")
    argv = [f.replace("{tmp}", str(tmp_path)) for f in flags]
    code, err = _run(cli.main, ["--no-default-outs", "--sim",
                                f"udpin:127.0.0.1:{free_udp_port()}", *argv], capsys)
    _one_line(code, err, "^hauv-autopilot: " + said)


@pytest.mark.parametrize("flags, said", [
    (["--seed", "-3"], r"argument --seed: must be 0 to 4294967295, got -3"),
    (["--seed", "1.5"], r"argument --seed: '1\.5' is not a whole number"),
    (["--speedup", "-1"], r"argument --speedup: speedup must be in"),
    (["--vehicle", "{tmp}/ap.yaml"], r"\S+ap\.yaml:1: HGT_KP: not a declared parameter"),
])
def test_hauv_sim_refuses_each_bad_flag_before_it_binds(tmp_path, monkeypatch, capsys,
                                                        flags, said):
    from sim import cli, server
    monkeypatch.setattr(server, "SimServer", _never)
    (tmp_path / "ap.yaml").write_text("HGT_KP: 1.0\n")
    argv = [f.replace("{tmp}", str(tmp_path)) for f in flags]
    code, err = _run(cli.main, ["--autopilot", f"127.0.0.1:{free_udp_port()}", *argv], capsys)
    _one_line(code, err, "^hauv-sim: " + said)


def test_an_unknown_name_gets_the_sweeps_hint():
    assert params.did_you_mean("wave_hs", params.load("world")).startswith(
        "; did you mean wave_hs_m")
    assert params.did_you_mean("zzzzzz", params.load("world")) == ""


def test_the_wait_for_the_simulator_is_said_then_repeated_then_bounded():
    from autopilot.cli import SimWait
    url = "udpin:127.0.0.1:4560"
    w = SimWait(url, 0.0, 100.0)  # no limit: as PX4's and ArduPilot's SITL, for ever
    said = [(t, w(100.0 + t, False)) for t in (0.5, 1.9, 2.0, 3.0, 11.9, 12.0, 13.0, 600.0)]
    assert [t for t, x in said if x] == [2.0, 12.0, 600.0]
    assert said[2][1] == f"no HIL_SENSOR for 2 s: waiting for the simulator on {url}"
    assert not w.gave_up and w(1000.0, True) is None  # heard: nothing more to say
    w = SimWait(url, 20.0, 0.0, "--height needs one")
    assert w(19.9, False) is not None and not w.gave_up  # the 2 s line
    line = w(20.0, False)
    assert w.gave_up and line == (f"no simulator on {url} within 20 s (--sim-timeout); "
                                  "--height needs one: start hauv-sim, or give --sim-timeout "
                                  "0 to wait for ever")
    assert w(25.0, False) is None


class _Reply:
    def __init__(self, ok: bool, reason: str = "") -> None:
        self.ok, self.reason = ok, reason


class _Commander:
    ready = False  # an estimator that never converges (a sim that knocks the vehicle)

    def __init__(self) -> None:
        self.listeners: list = []
        self.armed_at: list[float] = []

    def prearm_failures(self) -> list[str]:
        return ["estimator not converged"]

    def arm(self, st) -> _Reply:
        self.armed_at.append(st.time_s)
        return _Reply(False, "Arm: estimator not converged")


class _State:
    time_s = 0.0


class _Ap:
    def __init__(self) -> None:
        self.commander, self.state = _Commander(), _State()


def test_height_waits_for_the_checks_20_s_of_wall_time_at_most(capsys):
    """A slow simulator (sim time behind wall time) or checks that never pass: --height is
    tried, and refused with the reason, WAIT_S of wall time after the first frame."""
    from autopilot.cli import StartUp
    wall = [50.0]
    ap = _Ap()
    s = StartUp(ap, 1.5, False, clock=lambda: wall[0])
    for k in range(3000):  # 0.2 s of sim time per 1 s of wall time
        wall[0] = 50.0 + k * 0.01
        ap.state.time_s = k * 0.002
        s(None)
        if s.done:
            break
    assert s.done and ap.commander.armed_at and 70.0 <= wall[0] < 70.2
    assert "hauv-autopilot: Arm: estimator not converged" in capsys.readouterr().err


@pytest.mark.sitl
def test_height_with_no_simulator_says_it_waits_then_gives_up_in_wall_time(tmp_path):
    port = free_udp_port()  # nobody sends there
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "autopilot.cli", "--no-default-outs",
                        "--gcs-bind", "udpin:127.0.0.1:0", "--sim", f"udpin:127.0.0.1:{port}",
                        "--height", "1.5", "--sim-timeout", "2.5"],
                       capture_output=True, text=True, timeout=60)  # killed by PID if over
    took = time.monotonic() - t0
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 1, r.stderr
    assert f"hauv-autopilot: no HIL_SENSOR for 2 s: waiting for the simulator on udpin:" \
           f"127.0.0.1:{port}" in lines, r.stderr
    assert lines[-1] == (f"hauv-autopilot: no simulator on udpin:127.0.0.1:{port} within "
                         "2.5 s (--sim-timeout); --height needs one: start hauv-sim, or give "
                         "--sim-timeout 0 to wait for ever"), r.stderr
    assert took < 30.0


@pytest.mark.parametrize("kind", sorted(BAD_VEHICLES))
def test_a_bad_vehicle_file_is_refused_by_each_command_before_anything_starts(
        tmp_path, monkeypatch, capsys, keep_signals, kind):
    """Every kind of bad vehicle file (tests/test_vehicles.py: not YAML, unknown fields and
    names, bounds, units, rows, spins, types, axes, bases, and a table that cannot command
    yaw): one line naming the file, exit 2, nothing started, by hauv-sitl (its two children
    never start), hauv-sim and hauv-autopilot (no socket bound)."""
    from autopilot import cli as ap_cli
    from autopilot.link import sim_link
    from sim import cli as sim_cli
    from sim import server
    from sitl import cli as sitl_cli
    text, says, _line = BAD_VEHICLES[kind]
    f = tmp_path / "loop.yaml"  # the base loop's own name
    f.write_text(text)
    monkeypatch.setattr(sitl_cli, "Sitl", _never)
    monkeypatch.setattr(sim_link, "SimLink", _never)
    monkeypatch.setattr(server, "SimServer", _never)
    where = re.escape(str(f))
    code, err = _run(sitl_cli.main, ["--vehicle", str(f), "--instance", "47", "--log-dir",
                                     str(tmp_path / "logs")], capsys)
    _one_line(code, err, f"^hauv-sitl: --vehicle {where}.*{re.escape(says)}")
    port = free_udp_port()  # never bound: refused first
    code, err = _run(sim_cli.main, ["--autopilot", f"127.0.0.1:{port}", "--vehicle", str(f)],
                     capsys)
    _one_line(code, err, f"^hauv-sim: {where}.*{re.escape(says)}")
    code, err = _run(ap_cli.main, ["--no-default-outs", "--sim", f"udpin:127.0.0.1:{port}",
                                   "--vehicle", str(f)], capsys)
    _one_line(code, err, f"^hauv-autopilot: {where}.*{re.escape(says)}")
