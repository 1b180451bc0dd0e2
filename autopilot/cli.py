"""hauv-autopilot: the autopilot process (`hauv-autopilot --help`)."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from collections.abc import Callable
from typing import NoReturn

from autopilot.startup import SimWait, StartUp
from hauv.lifetime import end_with_parent, orphaned
from hauv.modes import IDENTITIES
from hauv.ports import API_BASE, GCS_BASE, HOST, SIM_BASE, STRIDE
from params import ParamError

SIM_GONE_S = 0.2  # --auto, the mission flown: no frame for this long (wall s) ends the run,
# before the simulator-link failsafe (FS_SIM_TIMEOUT_S, 0.3 s) would say the link is lost
SIM_TIMEOUT_S = 20.0  # --height and --auto: no simulator within this much wall time is an error


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """A bad flag in one line that names it (argparse's says `argument --sim: ...`)."""
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="hauv-autopilot",
        description="The hybrid air-water autopilot on PX4's HIL link: air and water modes, "
                    "dives and breaches through the surface with the interface throttle cut, "
                    "missions above and below the surface.")
    ap.add_argument("--sim", default=None, metavar="URL",
                    help=f"where to listen for the simulator (default udpin:{HOST}:{SIM_BASE}, "
                         f"plus {STRIDE} per instance)")
    ap.add_argument("--out", action="append", default=[], metavar="URL",
                    help="also send to this ground station or API, udp:HOST:PORT "
                         f"(repeatable). Always sent to: udp:{HOST}:{GCS_BASE} (GCS) and "
                         f"udp:{HOST}:{API_BASE} (API, as PX4) for instance 0, GCS plus "
                         f"{STRIDE} per instance and the API as hauv/ports.py plans it; "
                         "whoever talks to the GCS port is answered too")
    ap.add_argument("--log-out", default=None, metavar="URL",
                    help="udp:HOST:PORT that gets what --out gets and also a copy of every "
                         "datagram the ground stations send: both directions, for a tlog "
                         "recorder (hauv-sitl's), as MAVProxy's tlog holds both")
    ap.add_argument("--no-default-outs", action="store_true",
                    help="send only to the --out targets, not to the instance's GCS and API "
                         "ports (a headless run: nothing lands on a ground station it did not "
                         "ask for)")
    ap.add_argument("--parent", type=int, default=None, metavar="PID",
                    help="end when process PID (this one's parent) ends: hauv-sitl passes "
                         "its own")
    ap.add_argument("--instance", type=int, default=0, metavar="N",
                    help=f"vehicle N of several: every default port plus {STRIDE}*N "
                         "(ArduPilot's -I)")
    ap.add_argument("--sysid", type=int, default=None, metavar="ID",
                    help="MAVLink system id (default: instance + 1, as PX4's -i N; a "
                         "--params file or a kept set of MAV_SYS_ID overrides it)")
    ap.add_argument("--identity", choices=IDENTITIES, default=None,
                    help="what the vehicle presents itself as (MAV_IDENTITY): generic "
                         "(MAV_AUTOPILOT_GENERIC, ArduCopter's mode numbers: MAVProxy) or px4 "
                         "(MAV_AUTOPILOT_PX4, PX4's modes and parameter names: QGroundControl, "
                         "MAVSDK); over MAV_IDENTITY of a --params file or a kept set "
                         "(default: as they say, else generic)")
    ap.add_argument("--gcs-bind", default="udpin:127.0.0.1:0", metavar="URL",
                    help="the GCS port to listen on (default: any free loopback port; it is "
                         "printed)")
    ap.add_argument("--state-dir", default=None, metavar="DIR",
                    help="keep the parameters set and the mission accepted from a ground "
                         "station here (DIR/params.yaml, DIR/mission.json, written "
                         "atomically) and start from them")
    ap.add_argument("--signing-key", default=None, metavar="FILE",
                    help="MAVLink 2 signing on the ground-station link: the key is sha256 of "
                         "the passphrase on FILE's first line (as MAVProxy's `signing setup "
                         "PASSPHRASE`); every message out is signed, and unsigned or badly "
                         "signed commands, modes, parameter sets, mission writes and pilot "
                         "input are refused (heartbeats, reads and REQUEST_MESSAGE still "
                         "answered)")
    ap.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="the vehicle: a shipped one by name (vehicles/NAME.yaml) or a vehicle "
                         "file, as hauv-sim's --vehicle (default: naviator); its rotor table "
                         "is the mixer's, its values the vehicle parameters', and its "
                         "autopilot: defaults go under --params")
    ap.add_argument("--params", default=None, metavar="FILE",
                    help="YAML overrides of params/autopilot.yaml (or any declared name)")
    ap.add_argument("--world", default=None, metavar="FILE",
                    help="YAML overrides of params/world.yaml (home, water depth, pad, sea), the "
                         "same file as hauv-sim's --world")
    ap.add_argument("--ground-truth", action="store_true",
                    help="fly on the simulator's HIL_STATE_QUATERNION instead of the estimator "
                         "(debugging only; run hauv-sim with --truth-rate equal to its --rate)")
    ap.add_argument("--height", type=float, default=None, metavar="M",
                    help="once booted, arm and fly in GUIDED to this height above the water "
                         "surface, m (negative: a depth, through the surface; default: stay "
                         "disarmed)")
    ap.add_argument("--mission", default=None, metavar="FILE",
                    help="load a mission (YAML or QGC WPL 110, see hauv/missionfile.py)")
    ap.add_argument("--auto", action="store_true",
                    help="with --mission: once booted, arm and fly it in AUTO")
    ap.add_argument("--sim-timeout", type=float, default=None, metavar="S",
                    help="exit 1 if no simulator frame has come within S seconds of wall time "
                         f"(default: {SIM_TIMEOUT_S:g} with --height or --auto, which need one; "
                         "else 0). 0: wait for ever, as PX4's and ArduPilot's SITL wait, saying "
                         "so every 10 s")
    return ap


def main(argv: list[str] | None = None) -> int:
    t0_s = time.monotonic()  # the simulator's wait counts from here, imports included
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    import params
    from autopilot import paramtable
    from autopilot.link.gcs_link import GcsLink, parse_udp
    from autopilot.link.sim_link import SimLink, parse_udpin
    from autopilot.loop import Autopilot
    from autopilot.prearm import outside_fences
    from autopilot.statedir import StateDir
    from hauv import missionfile
    from hauv.ports import MAX_INSTANCE, Ports
    from hauv.signing import load_key

    try:
        if args.height is not None and not math.isfinite(args.height):
            raise ValueError("--height must be finite")
        if not 0 <= args.instance <= MAX_INSTANCE:
            raise ValueError(f"--instance must be 0 to {MAX_INSTANCE}")
        ports = Ports(args.instance)
        sim_url = args.sim or f"udpin:{HOST}:{ports.sim}"
        sim_at = _flag("--sim", sim_url, parse_udpin)
        if args.auto and not args.mission:
            raise ValueError("--auto needs --mission FILE")
        sim_timeout_s = (args.sim_timeout if args.sim_timeout is not None
                         else SIM_TIMEOUT_S if args.height is not None or args.auto else 0.0)
        if not (math.isfinite(sim_timeout_s) and 0 <= sim_timeout_s <= 1e6):
            raise ValueError("--sim-timeout must be 0 (for ever) to 1e6 s")
        log_out = None if args.log_out is None else _flag("--log-out", args.log_out, parse_udp)
        outs = [*([] if args.no_default_outs else [(HOST, ports.gcs), (HOST, ports.api)]),
                *(_flag("--out", u, parse_udp) for u in args.out), *([log_out] if log_out else [])]
        gcs_at = _flag("--gcs-bind", args.gcs_bind, lambda u: parse_udpin(u, any_port=True))
        key = load_key(args.signing_key) if args.signing_key else None
        if args.sysid is not None and not 1 <= args.sysid <= 250:
            raise ValueError("--sysid must be 1 to 250")
        overrides: dict = {"MAV_SYS_ID": args.instance + 1 if args.sysid is None else args.sysid}
        # each file checked against what it may set, FILE:LINE: reason (the world: the same
        # names as hauv-sim's --world)
        overrides.update(params.load_file(args.world, ("vehicle", "world")) if args.world
                         else {})
        overrides.update(params.load_file(args.params, paramtable.FILES) if args.params
                         else {})
        vehicle = paramtable.load_vehicle(args.vehicle, overrides)  # FILE:LINE: reason
        try:
            state = StateDir(args.state_dir) if args.state_dir else None
        except OSError as exc:
            raise ValueError(f"--state-dir {args.state_dir}: cannot use: "
                             f"{exc.strerror}") from None
        saved = state.load_params() if state else {}
        if args.identity is not None:  # over a --params file and a kept set (which then
            number = IDENTITIES.index(args.identity)  # keeps this one)
            overrides[paramtable.IDENTITY] = number
            if paramtable.IDENTITY in saved:
                saved = {**saved, paramtable.IDENTITY: number}
        ap = Autopilot(paramtable.load(overrides, saved, vehicle),
                       ground_truth=args.ground_truth)
        if args.height is not None:  # refused now, not after the wait for a simulator
            h = args.height
            why = (outside_fences(h, ap.v)
                   or ("the takeoff climbs 0.3 to 100 m above the surface" if h > 100 else None)
                   or (f"below the pool floor ({ap.commander.site.max_depth_m:g} m deep)"
                       if h < -ap.commander.site.max_depth_m else None))
            if why is not None:
                raise ValueError(f"--height {h:g}: {why}")
        if args.mission:
            r = ap.commander.set_mission(missionfile.load(args.mission, ap.commander.site))
            if not r.ok:
                raise ValueError(f"{args.mission}: {r.reason}")
        elif state is not None:
            from autopilot.statedir import StateError
            try:
                kept = state.load_mission(ap.commander.site)
            except StateError as exc:  # damaged: say so and start without it, keeping the file
                print(f"hauv-autopilot: the kept mission is not used: {exc}", file=sys.stderr)
                kept = None
            r = ap.commander.set_mission(kept) if kept is not None else None
            if r is not None and not r.ok:
                print(f"hauv-autopilot: the kept mission is not used: {r.reason}",
                      file=sys.stderr)
            elif kept is not None:
                print(f"hauv-autopilot: mission of {len(kept)} items from {state.mission_file}",
                      file=sys.stderr)
        try:
            link = SimLink(ap, sim_at)
        except OSError as exc:
            raise ValueError(f"cannot listen for the simulator on {sim_url}: "
                             f"{exc.strerror}") from None
        start = StartUp(ap, args.height, args.auto, on_end=lambda: link.stop())
        link.after_tick.append(start)
        try:
            gcs = GcsLink(ap, outs, gcs_at, state=state, key=key)
        except OSError as exc:
            link.close()
            raise ValueError(f"cannot listen for ground stations on {args.gcs_bind}: "
                             f"{exc.strerror}") from None
        gcs.mirror = log_out
        link.after_tick.append(gcs.after_tick)
    except (ParamError, ValueError) as exc:
        print(f"hauv-autopilot: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        what = f"use {exc.filename}" if exc.filename else "listen (a port in use?)"
        print(f"hauv-autopilot: cannot {what}: {exc.strerror}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: link.stop())
    signal.signal(signal.SIGINT, lambda *_: link.stop())
    if args.parent is not None:
        end_with_parent(args.parent)

    wait = SimWait(sim_url, sim_timeout_s, t0_s,
                   "--height needs one" if args.height is not None
                   else "--auto needs one" if args.auto else "")

    def idle() -> None:
        gcs.wall()
        if orphaned(args.parent):  # where the kernel does not tell (not Linux)
            link.stop()
        if start.disarmed_s is not None and link.last_frame_wall is not None \
                and time.monotonic() - link.last_frame_wall > SIM_GONE_S:
            start.sim_gone()
        if (said := wait(time.monotonic(), link.last_frame_wall is not None)) is not None:
            print(f"hauv-autopilot: {said}", file=sys.stderr, flush=True)
            if wait.gave_up:
                link.stop()
    host, port = gcs.address
    print(f"hauv-autopilot: system {gcs.sysid} ({gcs.identity}); "
          f"listening for the simulator on {sim_url}; "
          "ground stations: "
          f"udp {host}:{port}, sending to "
          f"{', '.join(f'{h}:{p}' for h, p in outs) or 'no one (--no-default-outs)'}"
          + ("; signed (MAVLink 2 signing)" if gcs.signing else ""),
          file=sys.stderr, flush=True)
    try:
        stats = link.run([(gcs.sock, gcs.handle)], idle=idle)
    finally:
        link.close()
        gcs.close()
    if wait.gave_up:  # its line was the last word: nothing was flown
        return 1
    c = ap.commander
    refused = f" signing_refused={gcs.signing.refused}" if gcs.signing else ""
    print(f"hauv-autopilot: frames={stats.frames} gps={stats.gps} "
          f"bad_datagrams={stats.bad_datagrams}{refused} height={link.last_height_m:.3f} m "
          f"mode={c.mode.name} armed={int(c.armed)} "
          f"mission={c.mission_seq}/{len(c.mission)}",
          file=sys.stderr, flush=True)
    if start.ended:  # --auto: 0 only if the mission completed, as hauv-sitl --auto
        return 0 if start.completed else 1
    return 0


def _flag(flag: str, url: str, parse: Callable[[str], tuple[str, int]]) -> tuple[str, int]:
    """A URL flag parsed; ValueError naming the flag."""
    try:
        return parse(url)
    except ValueError as exc:
        raise ValueError(f"{flag}: {exc}") from None


if __name__ == "__main__":
    sys.exit(main())
