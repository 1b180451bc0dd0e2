"""hauv-sim: the physics process (`hauv-sim --help`); `hauv-sim bench` times it."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from pathlib import Path
from typing import NoReturn

import vehicles
from hauv.lifetime import end_with_parent
from hauv.ports import HOST, SIM_BASE
from params import ParamError


def _hostport(text: str) -> tuple[str, int]:
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    return host or "127.0.0.1", int(port)


def _start(text: str) -> tuple[float, float, float]:
    try:
        n, e, u = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N,E,U in metres, got {text!r}") from None
    if not all(math.isfinite(v) for v in (n, e, u)):
        raise argparse.ArgumentTypeError(f"N,E,U must be finite, got {text!r}")
    return n, e, u


def _finite(lo: float, hi: float, name: str):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: {text!r} is not a number") from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(f"{name} must be in [{lo:g}, {hi:g}], got {text}")
        return v
    return parse


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """A bad flag in one line that names it (argparse's says `argument --seed: ...`)."""
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def _seed(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not 0 <= v <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be 0 to {SEED_MAX}, got {text}")
    return v


SEED_MAX = 2 ** 32 - 1  # numpy's generators take no negative seed


def parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="hauv-sim",
        description="Hybrid air-water multirotor physics on PX4's HIL MAVLink link, built "
                    "from a vehicle file (the paper's octo-quad by default). Sends "
                    "HIL_SENSOR, HIL_GPS, HIL_STATE_QUATERNION, DEBUG_FLOAT_ARRAY 'ESC' (rotor "
                    "speed and current) and BATTERY_STATUS to the autopilot; with dvl_enabled: "
                    "1 a DVL's ODOMETRY (body velocity) and DISTANCE_SENSOR (altitude) from "
                    "component 197 while bottom-locked, with usbl_enabled: 1 an acoustic "
                    "position fix's GPS_INPUT from component 221 while under water (both off "
                    "by default; set them in --world or --vehicle files); takes "
                    "HIL_ACTUATOR_CONTROLS (controls[0..n-1] = each rotor's speed over its "
                    "type's full scale, the naviator's 773.1 rad/s, applied while mode has the "
                    "armed flag). 'hauv-sim bench' runs the benchmark.")
    ap.add_argument("--autopilot", type=_hostport, default=(HOST, SIM_BASE), metavar="HOST:PORT",
                    help="where the autopilot listens for HIL messages (default "
                         f"{HOST}:{SIM_BASE})")
    ap.add_argument("--bind", type=_hostport, default=("127.0.0.1", 0), metavar="HOST:PORT",
                    help="the sim's own UDP address (default 127.0.0.1, any free port)")
    ap.add_argument("--speedup", type=_finite(0.0, 1e6, "speedup"), default=1.0, metavar="S",
                    help="sim time per wall time: 1 real time (default), 0 as fast as "
                         "lockstep allows")
    ap.add_argument("--idle-speedup", type=_finite(0.0, 1e6, "idle-speedup"), default=0.0,
                    metavar="S",
                    help="while the autopilot is disarmed, at most S x real time (0, the "
                         "default: as --speedup); a lockstep sim on the pad then spares the CPU")
    ap.add_argument("--start", type=_start, default=None, metavar="N,E,U",
                    help="start position in metres from home, at rest and level; U < 0 is a "
                         "depth (default: standing on the launch pad)")
    ap.add_argument("--yaw", type=_finite(-360.0, 360.0, "yaw"), default=0.0, metavar="DEG",
                    help="start heading (default 0, north)")
    ap.add_argument("--rate", type=_finite(10.0, 10000.0, "rate"), default=400.0, metavar="HZ",
                    help="frame (lockstep) rate: one HIL_SENSOR per frame (default 400)")
    ap.add_argument("--substeps", type=int, choices=range(1, 65), default=1, metavar="N",
                    help="physics steps per frame (default 1); sensors run at the frame rate")
    ap.add_argument("--seed", type=_seed, default=0, metavar="N",
                    help=f"sensor noise seed, 0 to {SEED_MAX} (default 0)")
    ap.add_argument("--world", default=None, metavar="FILE",
                    help="YAML overrides of params/world.yaml (any declared name: value)")
    ap.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="the vehicle: a shipped one (" + ", ".join(vehicles.names())
                         + f"; default {vehicles.DEFAULT}) or a vehicle file (vehicles/: "
                           "declarations and a rotor table over a base, or values of "
                           "params/vehicle.yaml over the default)")
    ap.add_argument("--duration", type=_finite(0.0, 1e9, "duration"), default=None, metavar="S",
                    help="stop after this much sim time (default: run until stopped)")
    ap.add_argument("--truth-rate", type=_finite(0.0, 1e5, "truth-rate"), default=50.0,
                    metavar="HZ",
                    help="rate of the ground truth (HIL_STATE_QUATERNION and the ROTOR_TRU "
                         "array), capped at the frame rate; 0 sends none (default 50)")
    ap.add_argument("--resend", type=_finite(0.001, 60.0, "resend"), default=0.1, metavar="S",
                    help="lockstep: resend the frame after this much wall time without a reply")
    ap.add_argument("--log", default=None, metavar="FILE",
                    help="write the ground-truth log (CSV, see sim/truthlog.py) here; "
                         "`hauv-sim plot FILE` draws it")
    ap.add_argument("--log-rate", type=_finite(1.0, 10000.0, "log-rate"), default=50.0,
                    metavar="HZ", help="rows per second of sim time in --log (peaks kept)")
    ap.add_argument("--stop-on-disarm", type=_finite(0.0, 1e6, "stop-on-disarm"), default=None,
                    metavar="S", help="end the run once the autopilot, having armed, has been "
                                      "disarmed for S seconds of sim time (a finished mission)")
    ap.add_argument("--stats", default=None, metavar="FILE",
                    help="at exit, write the run's counters (frames, resends, stale replies, "
                         "late frames, bad datagrams, wall seconds, final position) to FILE "
                         "as JSON")
    ap.add_argument("--parent", type=int, default=None, metavar="PID",
                    help="end when process PID (this one's parent) ends: hauv-sitl passes "
                         "its own")
    ap.add_argument("--no-lockstep", action="store_true",
                    help="free-run on the wall clock with the latest commands (needs speedup > 0)")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["plot"]:
        from sim.plot import main as plot_main
        return plot_main(argv[1:])
    args = parser().parse_args(argv)
    from sim.model import load_config
    from sim.server import SimServer, log
    from sim.simulator import Simulator

    try:
        cfg = load_config(args.world, args.vehicle)
        start = None if args.start is None else (args.start[0], args.start[1], -args.start[2])
        sim = Simulator(cfg, start_ned_m=start, seed=args.seed, rate_hz=args.rate,
                        substeps=args.substeps, yaw_rad=math.radians(args.yaw),
                        truth_rate_hz=args.truth_rate)
        server = SimServer(sim, args.autopilot, bind=args.bind, speedup=args.speedup,
                           lockstep=not args.no_lockstep, resend_s=args.resend,
                           idle_speedup=args.idle_speedup)
        server.stop_on_disarm_s = args.stop_on_disarm
        truth = None
        if args.log:
            from sim.truthlog import TruthLog
            truth = TruthLog(args.log, len(sim.model.rotors), args.log_rate)
            server.on_step = truth.step
    except (ParamError, ValueError) as exc:
        print(f"hauv-sim: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        what = f"write {exc.filename}" if exc.filename else f"bind {args.bind[0]}:{args.bind[1]}"
        print(f"hauv-sim: cannot {what}: {exc.strerror}", file=sys.stderr)
        return 2

    def _on_signal(_sig: int, _frm: object) -> None:
        server.stop()

    signal.signal(signal.SIGTERM, _on_signal)
    signal.signal(signal.SIGINT, _on_signal)
    if args.parent is not None:
        end_with_parent(args.parent)
    host, port = server.address
    log(f"hauv-sim: {host}:{port} -> autopilot {args.autopilot[0]}:{args.autopilot[1]}, "
        f"{cfg.vehicle.name if cfg.vehicle else '?'} ({len(sim.model.rotors)} rotors), "
        f"{args.rate:g} Hz, speedup {args.speedup:g}, "
        f"{'lockstep' if not args.no_lockstep else 'free-running'}")
    try:
        server.run(duration_s=args.duration)
    finally:
        log(server.summary())
        if args.stats:
            Path(args.stats).write_text(json.dumps(server.counters()) + "\n")
        server.close()
        if truth is not None:
            truth.close()
            log(f"hauv-sim: truth log {args.log}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
