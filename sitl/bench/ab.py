"""hauv-sitl bench --against DIR: this checkout's speed against another checkout's (a git worktree
of main, a `git archive` copy of a release), measured alternately in one session so that the
machine's drift and its other loads meet both sides alike.

Each run is one `python -m sitl.cli bench --repeats 1 --skip ...` of one side, in its own
process with PYTHONPATH and the working folder that side's: every import, the lockstep children
the launcher starts (which inherit both) included, comes from that side. The sides take turns
A B B A A B ..., `--repeats` runs each. Each run's text is parsed (an older bench has no
machine-readable output), and per side the medians over its runs are printed with the ratio
this/DIR: (1) the floor, (2) the full stack's frames/s on the mission with a dive and on the
air-only one, their ratio to the session's floor (the median of every floor run of both sides:
the same pymavlink code on both), each process's CPU a frame where the side's bench reports it,
(3) the per-tick stages in us a frame, (7) the allocator's median and p99 us a call.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

COMPARED = ("1", "2", "3", "7")  # the speed parts; 4 (paced), 5 (crossings), 6 (upload) are not
ALL_PARTS = ("1", "2", "3", "4", "5", "6", "7")
PACKAGES = ("params", "hauv", "missions", "vehicles", "sim", "autopilot", "gcs", "sitl")
# the bench: sitl/bench/cli.py, or sitl/bench.py in a checkout from before it moved
MARKERS = (("sitl/bench/cli.py", "sitl/bench.py"), ("sitl/cli.py",), ("sitl/launcher.py",),
           ("autopilot/cli.py",), ("sim/cli.py",))
RUN_TIMEOUT_S = 1800.0  # one side's one run of every part compared, on a loaded machine
PROBE_TIMEOUT_S = 60.0


class AgainstError(ValueError):
    """A DIR or a flag the comparison cannot run with (exit 2); the message says why."""


@dataclass
class Side:
    """One checkout: its root, how it is named in the output, the long options its bench
    takes, and every run's parsed numbers and notes."""

    name: str  # "this" or "DIR"
    root: Path
    label: str = ""  # the root and its git commit
    flags: frozenset[str] = frozenset()
    runs: list[dict[str, float]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    machine: str = ""

    def median(self, key: str) -> float | None:
        xs = [r[key] for r in self.runs if key in r]
        return statistics.median(xs) if xs else None


# --- reading a run's text -----------------------------------------------------------------------
_NUM = r"(\d+(?:\.\d+)?)"
_LINES = {  # a whole line's pattern, the keys of its numbers
    "floor": (rf"^1\. floor \(bare pymavlink HIL echo\): +{_NUM} round trips/s", ("floor",)),
    "stack": (rf"^2\. full stack, lockstep at 400 Hz: +{_NUM} frames/s = {_NUM}x",
              ("stack fps", "stack rtf")),
    "air": (rf"^   air only \([^)]*\): +{_NUM}x real time(?:, {_NUM} frames/s)?",
            ("air rtf", "air fps")),
    "stack cpu": (rf"^   CPU a frame[^:]*: hauv-autopilot {_NUM} us, hauv-sim {_NUM} us",
                  ("stack autopilot cpu us", "stack sim cpu us")),
    "air cpu": (rf"^   air only, CPU a frame[^:]*: hauv-autopilot {_NUM} us, hauv-sim {_NUM} us",
                ("air autopilot cpu us", "air sim cpu us")),
    "alloc": (rf"^7\. allocation over the corpus .*: median {_NUM} us, p99 {_NUM} us a call",
              ("alloc median us", "alloc p99 us")),
}
_FAILED = (r"^2\. full stack: (.+)$", r"^   air only: (.+)$", r"^7\. allocation over the corpus: "
           r"(skipped.*)$")


def parse(text: str) -> tuple[dict[str, float], list[str]]:
    """The numbers of one `hauv-sitl bench --repeats 1` run's output (any version since parts
    1-7: the lines it lacks give no key) and the parts' own words where one measured nothing.
    Keys: floor, stack fps/rtf, air fps/rtf (fps from the real-time factor where the line has
    none), stack|air autopilot|sim cpu us, tick STAGE and tick total, alloc median|p99 us."""
    got: dict[str, float] = {}
    for pattern, keys in _LINES.values():
        m = re.search(pattern, text, re.M)
        if m:
            got.update({k: float(v) for k, v in zip(keys, m.groups()) if v is not None})
    if "air rtf" in got and "air fps" not in got:
        got["air fps"] = got["air rtf"] * 400.0
    notes = [m.group(1) for p in _FAILED for m in re.finditer(p, text, re.M)]
    m = re.search(r"^3\. per tick.*\n((?:   .*\n?)+)", text, re.M)
    for line in (m.group(1).splitlines() if m else []):
        row = re.match(rf"^   (\S.*?) +{_NUM}(?:   \(.*)?$", line)
        if row:
            got[f"tick {row.group(1)}"] = float(row.group(2))
    return got, notes


# --- the sides ----------------------------------------------------------------------------------
def this_root() -> Path:
    return Path(__file__).resolve().parents[2]


def side_env(root: Path) -> dict[str, str]:
    """The environment of a side's processes: PYTHONPATH that side's root and nothing else (an
    inherited PYTHONPATH could bring the other side's packages)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(root)
    return env


def git_label(root: Path) -> str:
    """The root with its commit (and whether its tracked files differ from it), if it is the
    top of a git work tree."""
    def git(*args: str) -> str:
        r = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                           timeout=PROBE_TIMEOUT_S)
        return r.stdout.strip() if r.returncode == 0 else ""
    try:
        top = git("rev-parse", "--show-toplevel")
        if not top or Path(top).resolve() != root:
            return f"{root} (not a git work tree)"
        rev = git("rev-parse", "--short", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.TimeoutExpired):
        return f"{root} (git not run)"
    return f"{root} (git {rev}" + (", with uncommitted changes)" if dirty else ")")


_PROBE = """import importlib, pathlib, sys
for name in sys.argv[1:]:
    m = importlib.import_module(name)
    print(name, pathlib.Path(m.__file__).resolve() if m.__file__ else list(m.__path__))
"""


def probe(side: Side) -> None:
    """Fill in the side's label and its bench's flags; AgainstError if it is no checkout of
    this project, if a package of it would be imported from elsewhere, or if its bench does not
    run."""
    root = side.root
    if not root.is_dir():
        raise AgainstError(f"--against {root}: no such folder")
    missing = [" or ".join(alts) for alts in MARKERS
               if not any((root / f).is_file() for f in alts)]
    if missing:
        raise AgainstError(f"--against {root}: not a checkout of hauv-sitl (no "
                           f"{', '.join(missing)} there)")
    env = side_env(root)
    names = [p for p in PACKAGES if (root / p / "__init__.py").is_file()]
    r = subprocess.run([sys.executable, "-c", _PROBE, *names], cwd=root, env=env,
                       capture_output=True, text=True, timeout=PROBE_TIMEOUT_S)
    if r.returncode != 0:
        raise AgainstError(f"{side.name} {root}: its packages do not import: "
                           f"{(r.stderr.strip().splitlines() or ['?'])[-1]}")
    for line in r.stdout.splitlines():
        name, _, where = line.partition(" ")
        if str(root / name) not in where:
            raise AgainstError(f"{side.name} {root}: `import {name}` comes from {where}, not "
                               "from that checkout")
    r = subprocess.run([sys.executable, "-m", "sitl.cli", "bench", "--help"], cwd=root, env=env,
                       capture_output=True, text=True, timeout=PROBE_TIMEOUT_S)
    if r.returncode != 0:
        raise AgainstError(f"{side.name} {root}: `hauv-sitl bench --help` failed: "
                           f"{(r.stderr.strip().splitlines() or ['?'])[-1]}")
    side.flags = frozenset(re.findall(r"--[a-z][a-z0-9-]*", r.stdout))
    side.label = git_label(root)


def run_command(args: argparse.Namespace, parts: tuple[str, ...], keep: Path | None
                ) -> list[str]:
    """One run of a side's bench: one repeat of the compared parts, the rest skipped, with only
    flags every version since parts 1-7 takes (and --vehicle, --no-pin, --keep if asked)."""
    cmd = [sys.executable, "-m", "sitl.cli", "bench", "--repeats", "1", "--skip",
           ",".join(p for p in ALL_PARTS if p not in parts)]
    if "3" in parts:
        cmd += ["--tick-seconds", f"{args.tick_seconds:g}"]
    if args.no_pin:
        cmd.append("--no-pin")
    if args.vehicle is not None:
        v = Path(args.vehicle)
        cmd += ["--vehicle", str(v.resolve()) if v.exists() else args.vehicle]
    if keep is not None:
        cmd += ["--keep", str(keep)]
    return cmd


def needed_flags(cmd: list[str]) -> set[str]:
    return {c for c in cmd if c.startswith("--")}


def run_once(side: Side, cmd: list[str]) -> str:
    """A side's run: its stdout; RuntimeError with its last words if it failed. Ended by PID
    (SIGTERM, which the bench turns into the ending of its own children, then SIGKILL) on a
    timeout or an interrupt."""
    proc = subprocess.Popen(cmd, cwd=side.root, env=side_env(side.root), text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        out, err = proc.communicate(timeout=RUN_TIMEOUT_S)
    except BaseException:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGTERM)
            try:
                proc.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()
        raise
    if proc.returncode != 0:
        last = (err.strip() or out.strip() or "(no output)").splitlines()[-3:]
        raise RuntimeError(f"the {side.name} side's bench exited {proc.returncode}: "
                           + " | ".join(last))
    return out


# --- the report ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Row:
    key: str
    label: str
    fmt: str  # the numbers' format


def rows(this: Side, other: Side) -> list[Row]:
    """The table's rows, in the parts' order; every tick stage either side reports."""
    out = [Row("floor", "1. floor, round trips/s", ".0f"),
           Row("stack fps", "2. full stack (a dive), frames/s", ".0f"),
           Row("stack ratio", "   ratio to the session's floor", ".3f"),
           Row("stack autopilot cpu us", "   CPU a frame, hauv-autopilot, us", ".1f"),
           Row("stack sim cpu us", "   CPU a frame, hauv-sim, us", ".1f"),
           Row("air fps", "   air only, frames/s", ".0f"),
           Row("air ratio", "   air only, ratio to the session's floor", ".3f"),
           Row("air autopilot cpu us", "   air only, CPU a frame, hauv-autopilot, us", ".1f"),
           Row("air sim cpu us", "   air only, CPU a frame, hauv-sim, us", ".1f")]
    stages: list[str] = []
    for s in (this, other):
        for r in s.runs:
            stages += [k for k in r if k.startswith("tick ") and k != "tick total"
                       and k not in stages]
    for k in [*stages, "tick total"]:
        label = k[5:] if k != "tick total" else "total"
        out.append(Row(k, ("3. per tick, us a frame: " if not out[-1].key.startswith("tick")
                           else "   ") + label, ".1f"))
    out += [Row("alloc median us", "7. allocation, median us a call", ".1f"),
            Row("alloc p99 us", "   allocation, p99 us a call", ".1f")]
    return out


def with_ratios(s: Side, floor: float | None) -> dict[str, float]:
    """The side's medians, with the full stack's frames/s over the session's floor."""
    med = {k: v for k in {k for r in s.runs for k in r} if (v := s.median(k)) is not None}
    for name in ("stack", "air"):
        if floor and f"{name} fps" in med:
            med[f"{name} ratio"] = med[f"{name} fps"] / floor
    return med


def _fmt(x: float | None, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def table(this: Side, other: Side, a: dict[str, float], b: dict[str, float]) -> list[str]:
    lines = [f"{'':<46}{'this':>10}{'DIR':>10}{'this/DIR':>10}   runs: this | DIR"]
    for row in rows(this, other):
        x, y = a.get(row.key), b.get(row.key)
        if x is None and y is None:
            continue
        ratio = f"{x / y:.3f}" if x is not None and y else "-"
        runs = " | ".join(" ".join(format(r[row.key], row.fmt) for r in s.runs if row.key in r)
                          or "-" for s in (this, other))
        lines.append(f"{row.label:<46}{_fmt(x, row.fmt):>10}{_fmt(y, row.fmt):>10}{ratio:>10}"
                     f"   {runs if 'ratio' not in row.key else ''}".rstrip())
    return lines


NOISY = 1.25  # the floor's largest run over its smallest: the machine was busy


def summary(a: dict[str, float], b: dict[str, float], floors: list[float]) -> list[str]:
    """The ratios a user comparing a change looks at first; floors: every floor run of the
    session (the same code on both sides: how much the machine itself moved)."""
    def r(key: str, label: str) -> str:
        return f"{label} {a[key] / b[key]:.3f}" if key in a and b.get(key) else ""

    def joined(*said: str) -> str:
        return ", ".join(x for x in said if x)
    out = ["summary, this / DIR (frames/s above 1, us below 1: this checkout is faster):"]
    if fps := joined(r("stack fps", "full stack (the dive)"), r("air fps", "air only")):
        out.append(f"  frames/s: {fps}")
    if us := joined(r("tick total", "per tick"), r("alloc median us", "allocation median"),
                    r("stack autopilot cpu us", "CPU a frame of hauv-autopilot (the dive)"),
                    r("stack sim cpu us", "of hauv-sim")):
        out.append(f"  us: {us}")
    if "stack ratio" in a and "stack ratio" in b:
        out.append(f"  share of the session's floor (the dive): this {a['stack ratio']:.3f}, DIR "
                   f"{b['stack ratio']:.3f}")
    if floor := r("floor", "floor"):
        out.append(f"  {floor} (the same pymavlink code on both sides: how far the machine moved "
                   "between their runs)")
    if len(floors) > 1 and max(floors) > NOISY * min(floors):
        out.append(f"  the machine was busy: the floor ran {min(floors):.0f} to {max(floors):.0f} "
                   f"round trips/s across the runs ({max(floors) / min(floors):.2f}x); ratios "
                   "inside that spread say little (more --repeats, a quieter machine)")
    return out


# --- the command --------------------------------------------------------------------------------
def compare(args: argparse.Namespace) -> int:
    skip = {s.strip() for s in args.skip.split(",") if s.strip()}
    parts = tuple(p for p in COMPARED if p not in skip)
    if not parts:
        raise AgainstError(f"--against compares parts {', '.join(COMPARED)}: all skipped")
    if args.repeats < 1:
        raise AgainstError("--repeats must be at least 1")
    this = Side("this", this_root())
    other = Side("DIR", Path(args.against).expanduser().resolve())
    for s in (other, this):
        probe(s)
    keep = Path(args.keep).resolve() if args.keep else None
    for s in (this, other):
        lacks = needed_flags(run_command(args, parts, keep)) - s.flags
        if lacks:
            raise AgainstError(f"{s.name} {s.root}: its hauv-sitl bench has no "
                               f"{', '.join(sorted(lacks))}: compare without")
    not_compared = [p for p in ALL_PARTS if p not in COMPARED and p not in skip]
    print("hauv-sitl bench --against: this checkout and DIR alternately, in one session")
    print(f"  this: {this.label}\n  DIR:  {other.label}")
    if this.root == other.root:
        print("  (DIR is this checkout: the ratios are the session's noise)")
    order = [s for k in range(args.repeats) for s in ((this, other) if k % 2 == 0
                                                      else (other, this))]
    print(f"parts {', '.join(parts)}; {args.repeats} run(s) a side, in the order "
          + " ".join("A" if s is this else "B" for s in order) + " (A this, B DIR); medians")
    print("each run: python " + " ".join(run_command(args, parts, None)[1:])
          + "   (PYTHONPATH and working folder: the side's root)")
    if not_compared:
        print(f"not compared: part(s) {', '.join(not_compared)} (not speed; `hauv-sitl bench` "
              "on each side measures them)")
    print(flush=True)
    for k, s in enumerate(order, 1):
        n = sum(1 for x in order[:k] if x is s)
        run_keep = keep / f"{s.name}-{n}" if keep else None
        t0 = time.monotonic()
        out = run_once(s, run_command(args, parts, run_keep))
        if run_keep is not None:
            run_keep.mkdir(parents=True, exist_ok=True)
            (run_keep / "bench.txt").write_text(out)
        got, notes = parse(out)
        s.runs.append(got)
        s.notes += [f"run {n}: {x}" for x in notes]
        m = re.search(r"^machine: (.+)$", out, re.M)
        s.machine = s.machine or (m.group(1) if m else "")
        said = ", ".join(x for x in (
            f"floor {got['floor']:.0f}/s" if "floor" in got else "",
            f"dive {got['stack fps']:.0f} frames/s" if "stack fps" in got else "",
            f"air {got['air fps']:.0f} frames/s" if "air fps" in got else "",
            f"per tick {got['tick total']:.1f} us" if "tick total" in got else "",
            f"allocation {got['alloc median us']:.1f} us" if "alloc median us" in got else "")
            if x)
        print(f"run {k}/{len(order)} {s.name:<4} {time.monotonic() - t0:5.0f} s: "
              + (said or "nothing measured") + "".join(f"; {x}" for x in notes), flush=True)
    floors = [r["floor"] for s in (this, other) for r in s.runs if "floor" in r]
    floor = statistics.median(floors) if floors else None
    a, b = with_ratios(this, floor), with_ratios(other, floor)
    print()
    print("machine: " + (this.machine if this.machine == other.machine
                         else f"this {this.machine}; DIR {other.machine}"))
    print(*table(this, other, a, b), sep="\n")
    for s in (this, other):
        for note in s.notes:
            print(f"{s.name}: {note}")
    if "2" in parts and "stack autopilot cpu us" in a and "stack autopilot cpu us" not in b:
        print("DIR: its bench does not report the CPU a frame (-)")
    print()
    print(*summary(a, b, floors), sep="\n")
    if args.json:
        doc = {"machine": this.machine, "order": [s.name for s in order], "parts": parts,
               "session_floor": floor,
               **{s.name: {"root": str(s.root), "label": s.label, "runs": s.runs,
                           "medians": m, "notes": s.notes}
                  for s, m in ((this, a), (other, b))},
               "ratios": {k: a[k] / b[k] for k in a if b.get(k)}}
        Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
        print(f"json: {args.json}")
    return 0


def main(args: argparse.Namespace) -> int:
    """hauv-sitl bench's flags, --against DIR given: 0, 2 (a DIR or flag it cannot compare
    with), 1 (a side's run failed), 130 (interrupted)."""
    def terminate(*_: object) -> None:
        raise KeyboardInterrupt  # run_once ends the side's run by its PID

    signal.signal(signal.SIGTERM, terminate)
    try:
        return compare(args)
    except AgainstError as exc:
        print(f"hauv-sitl bench: {exc}", file=sys.stderr)
        return 2
    except (RuntimeError, OSError, subprocess.SubprocessError) as exc:
        print(f"hauv-sitl bench --against: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("hauv-sitl bench --against: stopped", file=sys.stderr)
        return 130
