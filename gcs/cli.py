"""hauv-gcs: a small ground station on the command line (`hauv-gcs --help`).

Each command connects, does one thing and exits: 0 on success; 1 with the MAV_RESULT or
MAV_MISSION_RESULT by name and the vehicle's reason when refused; 2 for bad input (a file, a
name, a value); 3 when the vehicle does not answer in time. One line on stderr says why.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass

from gcs.client import GcsError, Vehicle
from gcs.commands import (
    cmd_arm,
    cmd_disarm,
    cmd_dive,
    cmd_goto,
    cmd_home,
    cmd_land,
    cmd_log,
    cmd_mission,
    cmd_mode,
    cmd_param,
    cmd_reboot,
    cmd_rtl,
    cmd_status,
    cmd_surface,
    cmd_takeoff,
    cmd_watch,
    mode_number,
    status_text,  # noqa: F401  (importable from here too)
)
from gcs.link import SERIAL_BAUD
from hauv.ports import HOST, MAX_INSTANCE, Ports
from hauv.signing import load_key

DEFAULT_URL = f"udpin:{HOST}:{Ports(0).gcs}"  # instance 0's ground-station port


# argparse takes an argument starting with '-' for an option unless it looks like -1 or -.5:
# -1e3, -inf and -nan are numbers here too (so a non-finite one meets NUMBERS' one line)
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[-+]?\d+)?$|^-(inf|infinity|nan)$", re.I)


def _negatives(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    p._negative_number_matcher = NEGATIVE_NUMBER  # argparse has no option for it
    return p


def parser() -> argparse.ArgumentParser:
    ap = _negatives(argparse.ArgumentParser(prog="hauv-gcs",
                                            description=__doc__.splitlines()[0]))
    ap.add_argument("--connect", default=None, metavar="URL",
                    help=f"the vehicle's link (default {DEFAULT_URL}, where the autopilot "
                         "sends; udpout:HOST:PORT talks to its GCS port instead; also tcp:, "
                         "tcpin:, or a serial device, /dev/ttyUSB0[,BAUD], BAUD default "
                         f"{SERIAL_BAUD}, with pyserial)")
    ap.add_argument("--instance", type=int, default=None, metavar="N",
                    help="SITL instance N: --connect its ground-station port (14550 + 10 N) "
                         "and talk to its system (N + 1) unless --sysid says otherwise")
    ap.add_argument("--sysid", type=int, default=None, metavar="ID",
                    help="the vehicle's system id, where several send to one port (default: "
                         "the first autopilot heard)")
    ap.add_argument("--timeout", type=float, default=10.0, metavar="S",
                    help="give up on an answer after S seconds (default 10)")
    ap.add_argument("--signing-key", default=None, metavar="FILE",
                    help="sign every message with the key from the passphrase on FILE's first "
                         "line (the vehicle's --signing-key FILE; MAVProxy's `signing setup "
                         "PASSPHRASE`) and take only signed ones")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, fn: Callable, text: str, wait: bool = False) -> argparse.ArgumentParser:
        p = _negatives(sub.add_parser(name, help=text, description=text))
        p.set_defaults(fn=fn)
        if wait:
            p.add_argument("--wait", type=float, default=None, metavar="S", nargs="?",
                           const=120.0, help="wait until it is done (at most S s, default 120)")
        return p

    add("status", cmd_status, "one look at the vehicle")
    p = add("watch", cmd_watch, "a live view (Ctrl-C ends it)")
    p.add_argument("--every", type=float, default=0.5, metavar="S")
    p.add_argument("--seconds", type=float, default=None, metavar="S",
                   help="stop after S s (from the first block; default: until Ctrl-C)")
    add("arm", cmd_arm, "arm the motors")
    p = add("disarm", cmd_disarm, "disarm (only on the ground, unless --force)")
    p.add_argument("--force", action="store_true", help="stop the rotors in flight")
    p = add("mode", cmd_mode, "switch mode by name or custom_mode number (both come from "
                              "the vehicle)")
    p.add_argument("name")
    p = add("takeoff", cmd_takeoff, "GUIDED, arm, and climb to ALT m above the surface", True)
    p.add_argument("alt", type=float)
    add("land", cmd_land, "land where it is", True)
    add("rtl", cmd_rtl, "return home and land (on the pad, unless `home` moved it)", True)
    p = add("goto", cmd_goto, "fly to N E U (m from the pad; U < 0 is a depth) or --lat "
                              "--lon --alt, in GUIDED", True)
    p.add_argument("local", nargs="*", type=float, metavar="N E U")
    p.add_argument("--lat", type=float)
    p.add_argument("--lon", type=float)
    p.add_argument("--alt", type=float, help="m above the surface (< 0: depth)")
    p = add("dive", cmd_dive, "dive here to DEPTH m below the surface, in GUIDED", True)
    p.add_argument("depth", type=float)
    add("surface", cmd_surface, "rise to the surface (SURFACE mode)", True)
    p = add("home", cmd_home, "show home (where RTL lands), or move it: here, N E (m from "
                              "the pad) or --lat --lon; the pad stays the origin of N E")
    p.add_argument("where", nargs="*", metavar="here | N E")
    p.add_argument("--lat", type=float)
    p.add_argument("--lon", type=float)
    add("reboot", cmd_reboot, "reboot the autopilot (disarmed only): it boots again, keeping "
                              "its parameters and mission", True)
    p = add("mission", cmd_mission, "upload FILE, download FILE, show, clear, start, set "
                                    "SEQ (the item to fly next by its wire seq, 0-based: "
                                    "item K is seq K - 1)", True)
    p.add_argument("action", choices=["upload", "download", "show", "clear", "start", "set"])
    p.add_argument("file", nargs="?", help="the FILE, or for set the item's seq")
    p = add("param", cmd_param, "list [PATTERN], get NAME, set NAME VALUE, save FILE, "
                                "load FILE")
    p.add_argument("action", choices=["list", "get", "set", "save", "load"])
    p.add_argument("name", nargs="?")
    p.add_argument("value", nargs="?", type=float)
    p = sub.add_parser("log", help="plot TLOG [-o PNG], summary TLOG: a recorded tlog")
    p.set_defaults(fn=None)
    p.add_argument("action", choices=["plot", "summary"])
    p.add_argument("tlog")
    p.add_argument("-o", "--output", default=None, metavar="PNG")
    return ap


NEEDS_ARG = {("mission", "upload"), ("mission", "download"), ("mission", "set"),
             ("param", "get"),
             ("param", "set"), ("param", "save"), ("param", "load")}
SEQ_MAX = 2 ** 16 - 1  # a mission item's seq is a uint16


@dataclass(frozen=True)
class Number:
    """A numeric argument and its range, checked before anything is sent: `label` as the
    user gives it (a positional with its command's name), `dest` its argparse destination
    (`index`: an element of a list), for `command` only (None: any command that has it);
    finite, at least `lo` (more than it if `above`), at most `hi`."""

    command: str | None
    label: str
    dest: str
    kind: str  # what it is, for the refusal: "a number of seconds"
    lo: float = -math.inf
    hi: float = math.inf
    above: bool = False
    index: int | None = None

    def refusal(self, x: float) -> str | None:
        """Why x is not one, or None."""
        if math.isfinite(x) and (x > self.lo if self.above else x >= self.lo) and x <= self.hi:
            return None
        if math.isfinite(self.lo) and math.isfinite(self.hi):
            span = f", {self.lo:g} to {self.hi:g}"
        elif math.isfinite(self.lo):
            span = f", {'more than' if self.above else 'at least'} {self.lo:g}"
        else:
            span = ""
        return f"{self.label} must be {self.kind}{span}, not {x:g}"


SECONDS = "a number of seconds"
METRES = "a number of metres"
NUMBERS: tuple[Number, ...] = (
    Number(None, "--timeout", "timeout", SECONDS, lo=0.001),
    Number(None, "--sysid", "sysid", "a system id", 1, 255),
    Number(None, "--instance", "instance", "an instance number", 0, MAX_INSTANCE),
    Number(None, "--wait", "wait", SECONDS, lo=0.05),  # every command that can wait
    Number("watch", "--every", "every", SECONDS, lo=0.05),
    Number("watch", "--seconds", "seconds", SECONDS, lo=0.05),
    Number("takeoff", "takeoff ALT", "alt", "metres above the surface", lo=0.0, above=True),
    Number("goto", "goto N", "local", METRES, index=0),
    Number("goto", "goto E", "local", METRES, index=1),
    Number("goto", "goto U", "local", "metres above the surface (< 0: a depth)", index=2),
    Number("goto", "--lat", "lat", "degrees of latitude", -90.0, 90.0),
    Number("goto", "--lon", "lon", "degrees of longitude", -180.0, 180.0),
    Number("goto", "--alt", "alt", "metres above the surface (< 0: a depth)"),
    Number("dive", "dive DEPTH", "depth", "metres below the surface", lo=0.0, above=True),
    Number("home", "home N", "north_east", "metres north of the pad", index=0),
    Number("home", "home E", "north_east", "metres east of the pad", index=1),
    Number("home", "--lat", "lat", "degrees of latitude", -90.0, 90.0),
    Number("home", "--lon", "lon", "degrees of longitude", -180.0, 180.0),
    Number("mission", "mission set SEQ", "seq", "an item's wire seq (0: item 1)", 0, SEQ_MAX),
    Number("param", "param set VALUE", "value", "a finite number"),
)


def check(args) -> None:
    """Every argument checked before anything is sent (GcsError exit 2): the shapes of
    goto's and home's, the numbers against NUMBERS. Fills args.seq (mission set) and
    args.north_east (home N E)."""
    command, action = args.command, getattr(args, "action", None)
    key = (command, action)
    if key in NEEDS_ARG and not (getattr(args, "file", None) or getattr(args, "name", None)):
        what = ("NAME" if key in (("param", "get"), ("param", "set"))
                else "SEQ" if key == ("mission", "set") else "FILE")
        raise GcsError(f"{' '.join(key)}: needs a {what}", 2)
    if key == ("param", "set") and args.value is None:
        raise GcsError("param set NAME VALUE", 2)
    args.seq = None
    if key == ("mission", "set"):
        try:
            args.seq = int(args.file)
        except ValueError:
            raise GcsError(f"mission set: {args.file!r} is not an item number", 2) from None
    if command == "mode":
        mode_number(args.name)
    if command == "goto":
        if args.lat is not None or args.lon is not None or args.alt is not None:
            if args.local or args.lat is None or args.lon is None or args.alt is None:
                raise GcsError("goto: give N E U, or all of --lat --lon --alt", 2)
        elif len(args.local or []) != 3:
            raise GcsError("goto: give N E U (metres from the pad; U < 0 is a depth)", 2)
    if command == "home":
        args.north_east = None
        if args.lat is not None or args.lon is not None:
            if args.where or args.lat is None or args.lon is None:
                raise GcsError("home: give here, N E, or both --lat and --lon", 2)
        elif args.where and args.where != ["here"]:
            try:
                args.north_east = [float(x) for x in args.where]
            except ValueError:
                args.north_east = []
            if len(args.north_east) != 2:
                raise GcsError("home: give here, N E (m from the pad), or --lat --lon", 2)
    for number in NUMBERS:
        if number.command not in (None, command):
            continue
        x = getattr(args, number.dest, None)
        if x is not None and number.index is not None:
            x = x[number.index] if len(x) > number.index else None
        why = None if x is None else number.refusal(x)
        if why is not None:
            raise GcsError(why, 2)


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        if args.command == "log":
            cmd_log(args)
            return 0
        check(args)
        try:
            key = load_key(args.signing_key) if args.signing_key else None
        except ValueError as exc:
            raise GcsError(str(exc), 2) from None
        if args.instance is not None and args.sysid is None:
            args.sysid = args.instance + 1
        if args.connect is None:
            args.connect = f"udpin:{HOST}:{Ports(args.instance or 0).gcs}"
        v = Vehicle(args.connect, args.timeout, key, sysid=args.sysid)
        try:
            v.connect()
            args.fn(v, args)
        finally:
            v.close()
    except GcsError as exc:
        print(f"hauv-gcs: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print("hauv-gcs: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (`hauv-gcs param list | head`): done
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a file it was told to write (download, save, plot)
        where = exc.filename if exc.filename else "the output"
        print(f"hauv-gcs: cannot write {where}: {exc.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
