"""hauv-sitl: the whole SITL in one command, as ArduPilot's sim_vehicle.py.

`hauv-sitl` starts hauv-autopilot and hauv-sim as separate processes (sitl.launcher) and runs
until Ctrl-C or SIGTERM, which end both: connect QGroundControl or MAVProxy to udp 14550 and
MAVSDK to 14540 (plus 10 per --instance). `--mission FILE --auto` uploads the mission over
MAVLink as a ground station does, starts it, waits for the landing, prints a summary and exits
0 only if the mission completed. `--demo` does that with the paper's five-stage mission
(missions/naviator.yaml), headless and as fast as lockstep allows, and also writes a PNG like
the paper's Figs 6-7. Every run records the ground-station traffic as a tlog (readable by
pymavlink's mavlogdump.py) and the sim's truth log.
"""

from __future__ import annotations

import argparse
import math
import re
import signal
import socket
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import missions
import params
from hauv.modes import IDENTITIES
from hauv.ports import MAX_INSTANCE, Ports
from sitl.launcher import LaunchError, Options, Sitl, free_udp_port

if TYPE_CHECKING:
    from sitl.flight import Outcome

# The ground station's modules (pymavlink's mavutil, numpy) load only when a mission is flown:
# a plain SITL and a refused flag start in a tenth of the time.


def summary(truth_csv: Path, wall_s: float | None = None, world: str | None = None,
            vehicle: str | None = None, floor_x: float | None = None) -> str:
    """What the truth log says of a flight; with wall_s, also its real-time factor (and with
    floor_x, the machine's bare MAVLink floor as a real-time factor, and the fraction of it the
    flight ran at). world, vehicle: the --world and --vehicle it was flown with (the pad's
    reach: a wave over the deck is no crossing). Crossings as
    a sweep's runs.csv counts them (sitl.sweep.truthtrack: a wave's touch merged into its
    crossing)."""
    from sim.model import load_config
    from sim.truthlog import pad_reach_m, read
    from sitl.sweep.truthtrack import from_log
    log = read(truth_csv)
    t, up = log["t_s"], log["up_m"]
    nose = [-p for p in log["pitch_deg"]]
    spans = from_log(log, pad_reach_m(load_config(world, vehicle).model)).crossings  # as a sweep's
    under = [k for k, u in enumerate(up) if u < 0.0]
    cruise = [k for k, p in enumerate(nose) if p >= 65.0]
    lines = [f"flight: {t[-1]:.1f} s of sim time; crossings: "
             + (", ".join(f"{c.kind} {c.end_s - c.start_s:.2f} s at {c.start_s:.1f} s (tilt "
                          f"{c.tilt_deg:.1f} deg)" for c in spans) or "none")]
    if under:
        lines.append(f"under water {len(under) * (t[1] - t[0]):.1f} s, deepest "
                     f"{-min(up):.2f} m")
    if cruise:
        k0, k1 = cruise[0], cruise[-1]
        dist = abs(log["n_m"][k1] - log["n_m"][k0]) + abs(log["e_m"][k1] - log["e_m"][k0])
        speed = dist / max(1e-9, t[k1] - t[k0])
        lines.append(f"horizontal mode: pitch {min(nose[k0:k1 + 1]):.1f}-"
                     f"{max(nose[k0:k1 + 1]):.1f} deg for {t[k1] - t[k0]:.1f} s, "
                     f"{speed:.2f} m/s")
    lines.append(f"end: N,E,U = {log['n_m'][-1]:.2f}, {log['e_m'][-1]:.2f}, {up[-1]:.3f} m")
    if wall_s:
        lines.append(f"speed: {t[-1]:.1f} s of sim time in {wall_s:.1f} s of wall time, "
                     f"{t[-1] / wall_s:.1f}x real time (both processes started, booted, "
                     "flown and ended)"
                     + (f"; the machine's bare MAVLink floor {floor_x:.1f}x: "
                        f"{t[-1] / wall_s / floor_x:.2f} of it" if floor_x else ""))
    return "\n".join(lines)


FLOOR_ROUND_TRIPS = 6000  # about a second of the bare ping-pong


def machine_floor_x() -> float | None:
    """The machine's bare pymavlink floor now (sitl.bench.sim's HIL ping-pong between two fresh
    processes, about a second, unpinned as the demo's processes are) as a real-time factor at
    400 Hz; None if it could not be measured."""
    import subprocess

    from sitl.bench.sim import echo_floor
    try:
        return echo_floor(FLOOR_ROUND_TRIPS, None) / 400.0
    except (RuntimeError, OSError, ValueError, IndexError, subprocess.SubprocessError):
        return None


SEED_MAX = 2 ** 32 - 1  # hauv-sim's: numpy's generators take no negative seed


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """A bad flag in one line that names it (argparse's says `argument --seed: ...`)."""
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="hauv-sitl", description=__doc__.splitlines()[0],
                                 epilog="`hauv-sitl bench --help`: the benchmarks; "
                                        "`hauv-sitl sweep --help`: Monte Carlo campaigns; "
                                        "`hauv-sitl vehicle show NAME|FILE`: a vehicle; "
                                        "`hauv-sitl params --markdown`: the reference pages")
    ap.add_argument("--demo", action="store_true",
                    help="fly the paper's five-stage mission as fast as lockstep allows and "
                         "write the log, plot and summary")
    ap.add_argument("--mission", default=None, metavar="FILE",
                    help="a mission (YAML, QGC WPL 110 or QGC .plan); with --auto it is "
                         "uploaded over MAVLink and flown, else only uploaded")
    ap.add_argument("--auto", action="store_true",
                    help="with --mission: fly it in AUTO, wait for the landing, print a summary "
                         "and exit (0 only if it completed)")
    ap.add_argument("--instance", type=int, default=0, metavar="N",
                    help="vehicle N of several: the sim and GCS ports plus 10*N, the API port "
                         "as hauv/ports.py plans it (default 0)")
    ap.add_argument("--sysid", type=int, default=None, metavar="ID",
                    help="the vehicle's MAVLink system id (default: instance + 1, as PX4's "
                         "-i N)")
    ap.add_argument("--identity", choices=IDENTITIES, default=None,
                    help="what the vehicle presents itself as: generic (the default: "
                         "MAV_AUTOPILOT_GENERIC, ArduCopter's mode numbers, which MAVProxy "
                         "decodes) or px4 (MAV_AUTOPILOT_PX4, PX4's modes and parameter names: "
                         "QGroundControl's PX4 plugin and MAVSDK's PX4 path fly it); passed to "
                         "hauv-autopilot, over a --params file's or a kept MAV_IDENTITY")
    ap.add_argument("--speedup", type=float, default=None, metavar="S",
                    help="sim time per wall time: 1 real time (default), 0 as fast as "
                         "lockstep allows (the --demo default)")
    ap.add_argument("--idle-speedup", type=float, default=0.0, metavar="S",
                    help="while disarmed, at most S x real time (default 0: as --speedup); "
                         "a lockstep SITL waiting on the pad then spares the CPU")
    ap.add_argument("--out", action="append", default=[], metavar="URL",
                    help="also send to this ground station, udp:HOST:PORT (repeatable)")
    ap.add_argument("--world", default=None, metavar="FILE",
                    help="YAML overrides of params/world.yaml, for both processes")
    ap.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="the vehicle both processes build: a shipped one (`hauv-sitl vehicle "
                         "list`) or a vehicle file (default: naviator)")
    ap.add_argument("--params", default=None, metavar="FILE",
                    help="YAML overrides of any declared parameter, for the autopilot")
    ap.add_argument("--state-dir", default=None, metavar="DIR",
                    help="keep the parameters set and the mission accepted from a ground "
                         "station here, across runs")
    ap.add_argument("--signing-key", default=None, metavar="FILE",
                    help="MAVLink 2 signing: the autopilot signs with the key from the "
                         "passphrase on FILE's first line and refuses unsigned commands and "
                         "writes; the --mission upload is signed too (MAVProxy: `signing "
                         "setup PASSPHRASE`)")
    ap.add_argument("--log-dir", default="hauv-logs", metavar="DIR",
                    help="where the tlog, truth log, process logs and plot go "
                         "(default ./hauv-logs)")
    ap.add_argument("--seed", type=int, default=0, metavar="N",
                    help=f"the sim's noise seed, 0 to {SEED_MAX} (default 0)")
    ap.add_argument("--duration", type=float, default=None, metavar="S",
                    help="stop after this much sim time (default: run until stopped)")
    ap.add_argument("--timeout", type=float, default=600.0, metavar="S",
                    help="--auto, --demo: give up after this many seconds of wall time")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:
        from sitl.bench.cli import main as bench
        return bench(argv[1:])
    if argv[:1] == ["sweep"]:
        from sitl.sweep.cli import main as sweep
        return sweep(argv[1:])
    if argv[:1] == ["vehicle"]:
        from sitl.vehicleshow import main as vehicle
        return vehicle(argv[1:])
    if argv[:1] == ["params"]:
        from sitl.paramsdoc import main as params_doc
        return params_doc(argv[1:])
    args = parser().parse_args(argv)
    auto = args.auto or args.demo
    speedup = args.speedup if args.speedup is not None else (0.0 if args.demo else 1.0)
    if args.demo:
        args.mission = str(missions.path("naviator"))
    try:  # every flag, before anything starts: one line naming it, exit 2
        key = refused(args, speedup)
    except UsageError as exc:
        print(f"hauv-sitl: {exc}", file=sys.stderr)
        return 2
    errors: tuple[type[Exception], ...] = (LaunchError,)
    if args.mission:
        from gcs.client import GcsError
        errors = (LaunchError, GcsError)
    stamp = time.strftime("%Y%m%d-%H%M%S")
    name = "demo" if args.demo else (Path(args.mission).stem if auto else "sitl")
    name += f"-{stamp}" + (f"-i{args.instance}" if args.instance else "")
    # a run that flies itself sends only where --out asks (and to its own ground station)
    opt = Options(Path(args.log_dir), name, instance=args.instance,
                  speedup=speedup, idle_speedup=args.idle_speedup, seed=args.seed,
                  outs=list(args.out),
                  state_dir=args.state_dir, params=args.params, world=args.world,
                  vehicle=args.vehicle,
                  duration_s=args.duration, signing_key=args.signing_key,
                  default_outs=not auto, sysid=args.sysid, identity=args.identity)
    gcs = None
    if args.mission:  # our own ground station, for the upload and the flight
        from sitl.flight import ground_station
        gcs, gcs_port = ground_station(key)
        opt.outs.append(f"udp:127.0.0.1:{gcs_port}")
    if auto:
        opt.stop_on_disarm_s = 1.0
        opt.duration_s = opt.duration_s or 3600.0
        if args.demo:
            opt.sim_port = free_udp_port()  # headless: never in the way of a running SITL

    def terminate(*_: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)
    sitl = Sitl(opt)
    started = time.monotonic()
    try:
        with sitl:
            if not args.demo:
                print(banner(sitl, speedup), flush=True)
            if gcs is not None:
                from sitl.flight import fly
                done = fly(sitl, args.mission, gcs, auto, args.timeout)
                if auto:
                    return report(sitl, done, args.mission, plot=args.demo,
                                  wall_s=time.monotonic() - started, floor=args.demo)
            while not sitl.sim_done:
                sitl.run_for(0.2)
                sitl.check()
    except errors as exc:
        print(f"hauv-sitl: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        closing(sitl, "stopped")
        return 130 if auto else 0
    finally:
        if gcs is not None:
            gcs.close()
    closing(sitl, f"stopped after --duration {args.duration:g} s of sim time" if args.duration
            else "hauv-sim ended")
    return 0


def closing(sitl: Sitl, why: str) -> None:
    """The last lines of a run that ends without a summary (SIGTERM, Ctrl-C, --duration):
    both children have ended (Sitl.stop), and where their logs are."""
    print(f"hauv-sitl: {why}; both processes ended", file=sys.stderr)
    print(f"tlog:  {sitl.tlog}\ntruth: {sitl.truth}\nlogs:  {sitl.ap_log}, {sitl.sim_log}",
          flush=True)


class UsageError(ValueError):
    """A flag hauv-sitl refuses before any child starts; the message names it."""


def refused(args: argparse.Namespace, speedup: float) -> bytes | None:
    """Check every flag as the children would, and more (UsageError naming the first bad
    one); the signing key, if any."""
    sysid = args.instance + 1 if args.sysid is None else args.sysid
    for name, x, lo, hi in (("--instance", args.instance, 0, MAX_INSTANCE),
                            ("--speedup", speedup, 0.0, 1000.0),
                            ("--idle-speedup", args.idle_speedup, 0.0, 1000.0),
                            ("--sysid", sysid, 1, 250),
                            ("--seed", args.seed, 0, SEED_MAX),
                            ("--duration", 1.0 if args.duration is None else args.duration,
                             1e-3, 1e9),
                            ("--timeout", args.timeout, 1e-3, 1e9)):
        if not (math.isfinite(x) and lo <= x <= hi):
            raise UsageError(f"{name} must be {lo:g} to {hi:g}" if isinstance(lo, float)
                             else f"{name} must be {lo} to {hi}")
    if args.auto and not args.mission:
        raise UsageError("--auto needs --mission FILE")
    for url in args.out:
        check_out(url)
    check_files(args)
    if args.mission:  # read and checked before anything starts, against the world's home
        from gcs.actions import read_mission
        from gcs.client import GcsError
        from hauv import mission as msn
        if not Path(args.mission).is_file():
            raise UsageError(f"--mission {args.mission}: no such file")
        try:
            world = {n: d.value for n, d in params.load("world").items()}
            world.update(params.load_file(args.world, ("vehicle", "world")) if args.world
                         else {})
            read_mission(args.mission, msn.site_from_values(world))
        except (GcsError, params.ParamError) as exc:
            raise UsageError(f"--mission {exc}") from None
    from hauv.signing import load_key
    try:
        key = load_key(args.signing_key) if args.signing_key else None
    except ValueError as exc:
        raise UsageError(str(exc)) from None  # it names --signing-key FILE
    for flag, folder in (("--log-dir", args.log_dir), ("--state-dir", args.state_dir)):
        if folder is None:
            continue
        try:  # a folder it can write
            Path(folder).mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryFile(dir=folder):
                pass
        except OSError as exc:
            what = "logs" if flag == "--log-dir" else "the kept state"
            raise UsageError(f"cannot write {what} in {flag} {folder}: {exc.strerror}"
                             ) from None
    return key


def check_out(url: str) -> None:
    """--out udp:HOST:PORT (or udpout:), as the autopilot reads it, to a host that resolves."""
    scheme, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if scheme not in ("udp", "udpout") or not port.isdigit() or not 0 < int(port) < 65536:
        raise UsageError(f"--out {url}: expected udp:HOST:PORT (PORT 1 to 65535)")
    try:
        socket.getaddrinfo(host or "127.0.0.1", int(port), socket.AF_INET, socket.SOCK_DGRAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise UsageError(f"--out {url}: unknown host {host!r} "
                         f"({getattr(exc, 'strerror', None) or exc})") from None


def check_files(args: argparse.Namespace) -> None:
    """--vehicle and --world as hauv-sim reads them (the autopilot reads the same), --params
    and the kept parameters as the autopilot does: `FLAG FILE:LINE: reason`."""
    import vehicles
    flag = "--vehicle"
    try:
        vehicle = vehicles.load(args.vehicle)
        flag = "--world"
        if args.world or args.vehicle:
            from sim.model import load_config
            load_config(args.world, args.vehicle)
        if not (args.params or args.state_dir):
            return
        from autopilot import paramtable
        flag = "--params"
        overrides = params.load_file(args.world, ("vehicle", "world")) if args.world else {}
        overrides.update(params.load_file(args.params, paramtable.FILES) if args.params
                         else {})
        flag = "--state-dir"
        kept = Path(args.state_dir or "") / "params.yaml"
        if args.state_dir and Path(args.state_dir).exists() and not Path(args.state_dir).is_dir():
            raise UsageError(f"--state-dir {args.state_dir}: not a folder")
        saved = (params.load_file(kept, paramtable.FILES[-1:])  # the autopilot's own names
                 if args.state_dir and kept.is_file() else {})
        flag = "--params"
        vehicle = paramtable.load_vehicle(args.vehicle, overrides)  # as the autopilot does
        paramtable.load(overrides, saved, vehicle=vehicle)
    except params.ParamError as exc:
        raise UsageError(f"{flag} {exc}") from None


def banner(sitl: Sitl, speedup: float) -> str:
    p: Ports = sitl.ports
    pace = "as fast as lockstep allows" if speedup == 0 else f"at {speedup:g}x real time"
    idle = sitl.opt.idle_speedup
    if idle > 0 and not 0 < speedup <= idle:
        pace += f" (at most {idle:g}x while disarmed)"
    if sitl.opt.default_outs:
        ports = (f"  ground stations (QGroundControl, MAVProxy): udp 127.0.0.1:{p.gcs}, e.g. "
                 f"mavproxy.py --master=udpin:127.0.0.1:{p.gcs}\n"
                 f"  API (MAVSDK): udp 127.0.0.1:{p.api}, e.g. udpin://127.0.0.1:{p.api}\n")
    else:
        ports = (f"  ground stations: only --out {' '.join(sitl.opt.outs[:-1]) or '(none)'} "
                 "(this run flies itself)\n")
    sysid = p.instance + 1 if sitl.opt.sysid is None else sitl.opt.sysid
    own = re.search(r"ground stations: udp 127\.0\.0\.1:(\d+)", sitl.ap_log.read_text())
    if own:  # the autopilot's own socket: udpout clients (MAVProxy --master=udpout:) talk here
        ports += f"  the autopilot's GCS socket: udp 127.0.0.1:{own.group(1)}\n"
    outs = sitl.opt.outs if sitl.opt.default_outs else []
    if outs:
        ports += f"  also sending to (--out): {', '.join(outs)}\n"
    who = f" as {sitl.opt.identity}" if sitl.opt.identity else ""
    return (f"hauv-sitl: instance {p.instance} (system {sysid}){who} running {pace}; Ctrl-C stops "
            "both processes\n"
            + ports +
            f"  simulator link: udp 127.0.0.1:{sitl.sim_port}; pids: hauv-autopilot "
            f"{sitl.autopilot.pid if sitl.autopilot else '-'}, hauv-sim "
            f"{sitl.sim.pid if sitl.sim else '-'}\n"
            f"  logs: {sitl.tlog}, {sitl.truth}, {sitl.ap_log}, {sitl.sim_log}"
            + (f"\n  signing: key from {sitl.opt.signing_key}; unsigned commands and writes "
               "refused (MAVProxy: --cmd=\"signing key PASSPHRASE\")"
               if sitl.opt.signing_key else ""))


def report(sitl: Sitl, done: Outcome, mission: str, plot: bool, wall_s: float,
           floor: bool = False) -> int:
    """The summary (and the demo's plot) and the paths; 0 only if the mission completed.
    wall_s: from the start of both processes to the end of the flight; floor: also measure the
    machine's bare MAVLink floor (once both have ended) and say the flight's share of it."""
    sitl.stop()  # the truth log is complete once the sim has ended
    floor_x = machine_floor_x() if floor else None
    print(summary(sitl.truth, wall_s, sitl.opt.world, sitl.opt.vehicle, floor_x))
    print(f"mission: {done.progress} items, " + ("completed, landed and disarmed" if done
                                                 else "NOT completed")
          + (f" ({done.why})" if done.why else ""))
    png: Path | None = None
    if plot:
        png = sitl.tlog.with_suffix(".png")
        try:
            from sim.plot import plot as draw
            from sim.truthlog import read
            draw(read(sitl.truth), png, f"{Path(mission).name}: the paper's five stages")
        except ImportError:
            png = None
            print('hauv-sitl: no plot without matplotlib: pip install -e ".[plot]"',
                  file=sys.stderr)
    print(f"tlog:  {sitl.tlog}\ntruth: {sitl.truth}\nlogs:  {sitl.ap_log}, {sitl.sim_log}"
          + (f"\nplot:  {png}" if png else ""))
    return 0 if done else 1


def sim_main(argv: list[str] | None = None) -> int:
    """The hauv-sim command: `hauv-sim bench` times the simulator (sitl.bench.sim, which needs
    the whole stack's tools); anything else is the physics process itself (sim.cli)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["bench"]:
        from sitl.bench.sim import main as bench
        return bench(argv[1:])
    from sim.cli import main as sim_cli
    return sim_cli(argv)


if __name__ == "__main__":
    sys.exit(main())
