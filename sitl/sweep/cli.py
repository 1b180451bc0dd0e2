"""hauv-sitl sweep: a seeded Monte Carlo campaign of one mission, on a Dask cluster.

Each run is seeded and flown in one process (sitl.sweep.campaign), its simulator and autopilot both
built from --vehicle (a shipped vehicle or a vehicle file; the naviator by default), on a local
cluster with one worker process per core, or on an existing one (`--scheduler
tcp://HOST:8786`, started with `dask scheduler` and `dask worker`). Same (mission, vehicle,
seed, runs, vary): the same runs.csv, but for wall_s, whatever the cluster. A run that
raises or reaches its sim-time limit is a failed row with its reason (the latter with where
the truth has the vehicle since when); Ctrl-C ends the workers started here and keeps the rows
finished so far (a second Ctrl-C, while they are written, waits for them and skips the plot).

Writes DIR/campaign.json before the first run (what the campaign is: a DIR that cannot be
written, or holds another campaign, or this one without --resume, is refused then, before
anything flies), then DIR/runs.csv, DIR/summary.json and DIR/summary.png (default DIR:
./hauv-sweeps/<timestamp>/) and prints the summary and the paths. `--rerun K` flies run K
alone in this process and writes its truth log and plot; `--bench` measures the runs per wall
second with one worker and with W, side by side.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import math
import os
import shlex
import signal
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from sitl.sweep.campaign import FILES, RunRow, RunSpec, Vary
from sitl.sweep.draws import DRAWS, FLIGHT

if TYPE_CHECKING:
    from sitl.sweep.out import Campaign
    from vehicles import Vehicle


class UsageError(ValueError):
    """Bad input: exit 2 with the message."""


def declarations(vehicle: Vehicle | None = None) -> dict[str, tuple[str, object]]:
    """Every declared parameter: name -> (params/ file, declaration), the vehicle
    declarations with the vehicle's values (default: the default vehicle's)."""
    import params
    out = {n: (f, d) for f in FILES for n, d in params.load(f).items()}
    if vehicle is not None:
        out.update((n, (FILES[0], d)) for n, d in vehicle.decls.items())
    return out


def load_vehicle(spec: str | None) -> tuple[str, Vehicle]:
    """--vehicle NAME|FILE as the runs get it (a shipped vehicle by name, a file by its
    absolute path, so that a worker started elsewhere finds it) and the vehicle; UsageError
    in one line (the file's line and the reason) if it cannot be flown."""
    import vehicles
    name = spec if spec is not None else vehicles.DEFAULT
    try:
        v = vehicles.load(name)
    except vehicles.VehicleError as exc:
        raise UsageError(f"--vehicle {exc}") from None
    if name not in vehicles.names():
        name = str(Path(name).resolve())
    return name, v


def vehicle_sha256(v: Vehicle) -> str:
    """Of the text of the files the vehicle was resolved from, base first."""
    h = hashlib.sha256()
    for f in v.files:
        h.update(Path(f).read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def parse_vary(texts: list[str], vehicle: Vehicle | None = None) -> tuple[Vary, ...]:
    """--vary NAME=LO:HI, each checked against its declaration (a vehicle declaration with
    the vehicle's value); UsageError naming the declared bounds."""
    decls = declarations(vehicle)
    out: list[Vary] = []
    for text in texts:
        name, eq, rng = text.partition("=")
        lo_s, colon, hi_s = rng.partition(":")
        if not eq or not colon or not name:
            raise UsageError(f"--vary {text}: expected NAME=LO:HI")
        if name in DRAWS:  # where and how the mission is flown (sitl.sweep.draws)
            fd = DRAWS[name]
            try:
                lo, hi = float(lo_s), float(hi_s)
            except ValueError:
                raise UsageError(f"--vary {text}: LO and HI must be numbers") from None
            if not (math.isfinite(lo) and math.isfinite(hi) and fd.lo <= lo <= hi <= fd.hi):
                raise UsageError(f"--vary {text}: need {fd.lo:g} <= LO <= HI <= {fd.hi:g} "
                                 f"{fd.unit} ({name}: {fd.doc})")
            if any(v.name == name for v in out):
                raise UsageError(f"--vary {name}: given twice")
            out.append(Vary(name, lo, hi, FLIGHT))
            continue
        if name not in decls:
            import params
            raise UsageError(f"--vary {name}: not a declared parameter of params/ "
                             f"({', '.join(f + '.yaml' for f in FILES)}) nor one of "
                             f"{', '.join(DRAWS)}" + params.did_you_mean(name, [*decls, *DRAWS]))
        file, d = decls[name]
        try:
            lo, hi = float(lo_s), float(hi_s)
        except ValueError:
            raise UsageError(f"--vary {text}: LO and HI must be numbers") from None
        value = (f"value {d.value:g}" if file != FILES[0] or vehicle is None
                 else f"value {d.value:g} in {vehicle.name}")
        bounds = (f"{name} is declared in params/{file}.yaml with bounds "
                  f"[{d.min:g}, {d.max:g}] {d.unit} ({value})")
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise UsageError(f"--vary {text}: need finite LO <= HI; {bounds}")
        if lo < d.min or hi > d.max:
            raise UsageError(f"--vary {text}: outside the declared bounds: {bounds}")
        if d.is_int and (lo != int(lo) or hi != int(hi)):
            raise UsageError(f"--vary {text}: {name} is a whole number; {bounds}")
        if any(v.name == name for v in out):
            raise UsageError(f"--vary {name}: given twice")
        out.append(Vary(name, lo, hi, file, d.is_int))
    return tuple(out)


def check_mission(path: str) -> str:
    """The mission file's text, once it reads and validates against the declared home, as
    hauv-gcs reads and checks a file before an upload (its errors: file:line: reason)."""
    import params
    from hauv import mission as msn
    from hauv import missionfile as mf
    p = Path(path)
    if not p.is_file():
        raise UsageError(f"{path}: no such file")
    values = {n: d.value for n, d in params.load("world").items()}
    site = msn.site_from_values(values)
    try:
        mf.check(mf.read_wire(path, site), site, path)
    except mf.MissionFileError as exc:
        raise UsageError(str(exc)) from None
    return p.read_text()


def declared_values(vehicle: Vehicle | None = None) -> dict[str, dict[str, float]]:
    """params/ file -> name -> value: what a run starts from but what it draws (the vehicle's
    values of the vehicle declarations and its autopilot: defaults over the declared ones)."""
    import params
    out = {f: {n: d.value for n, d in params.load(f).items()} for f in FILES}
    if vehicle is not None:
        out[FILES[0]] = dict(vehicle.values)
        out[FILES[2]].update(vehicle.autopilot)
    return out


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hauv-sitl sweep", description=__doc__.splitlines()[0])
    ap.add_argument("mission", metavar="MISSION", help="a mission file (YAML, WPL or .plan)")
    ap.add_argument("--runs", type=int, default=None, metavar="N",
                    help="runs (default 100; --bench: 4 per worker)")
    ap.add_argument("--seed", type=int, default=0, metavar="S",
                    help="the campaign's seed: with the run index it seeds each run's draws")
    ap.add_argument("--vary", action="append", default=[], metavar="NAME=LO:HI",
                    help="draw this declared parameter (params/ vehicle, world: the sim; "
                         "autopilot: the autopilot) uniformly per run (repeatable); or where "
                         "the mission is flown: mission_depth_m (every target under water at "
                         "it), mission_bearing_deg (the mission turned about home), "
                         "start_yaw_deg (the heading on the pad); LO = HI sets a value")
    ap.add_argument("--vehicle", default=None, metavar="NAME|FILE",
                    help="what the runs fly, the sim and the autopilot both built from it: a "
                         "shipped vehicle (`hauv-sitl vehicle list`) or a vehicle file "
                         "(default: naviator); --vary of a vehicle value draws the simulated "
                         "one, the autopilot keeps the file's")
    ap.add_argument("--workers", type=int, default=None, metavar="W",
                    help="local worker processes (default: one per core)")
    ap.add_argument("--scheduler", default=None, metavar="ADDRESS",
                    help="an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    ap.add_argument("--out", default=None, metavar="DIR",
                    help="where runs.csv, summary.json and summary.png go "
                         "(default ./hauv-sweeps/<timestamp>/)")
    ap.add_argument("--sim-limit", type=float, default=300.0, metavar="S",
                    help="a run still flying after this much sim time fails (default 300)")
    ap.add_argument("--rerun", type=int, default=None, metavar="K",
                    help="fly run K of this campaign alone, here, and write its truth log "
                         "and plot to DIR")
    ap.add_argument("--bench", action="store_true",
                    help="runs per wall second with 1 worker and with W, side by side")
    ap.add_argument("--resume", action="store_true",
                    help="go on with the stopped campaign in --out DIR (same arguments): keep "
                         "its rows, fly the runs missing")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--no-plot", action="store_true", help="no summary.png")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        vehicle_spec, vehicle = load_vehicle(args.vehicle)
        vary = parse_vary(args.vary, vehicle)
        text = check_mission(args.mission)
        workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
        if (args.runs is not None and args.runs < 1) or workers < 1:
            raise UsageError("--runs and --workers must be at least 1")
        if not (math.isfinite(args.sim_limit) and args.sim_limit > 0):
            raise UsageError("--sim-limit must be a positive number of seconds")
        if args.rerun is not None and args.rerun < 0:
            raise UsageError("--rerun must be a run index, 0 or more")
        if args.resume and not args.out:
            raise UsageError("--resume needs --out DIR, the stopped campaign's")
    except UsageError as exc:
        print(f"hauv-sitl sweep: {exc}", file=sys.stderr)
        return 2
    from sitl.sweep import out as so
    name = Path(args.mission).name
    if args.runs is None:
        args.runs = 4 * workers if args.bench else 100
    specs = [RunSpec(text, name, args.seed, k, vary, args.sim_limit, vehicle_spec)
             for k in range(args.runs)]
    out = Path(args.out or Path("hauv-sweeps") / time.strftime("%Y%m%d-%H%M%S"))
    if args.bench:
        from sitl.sweep.tools import bench
        return bench(specs, workers)
    command = shlex.join(["hauv-sitl", "sweep", *(sys.argv[1:] if argv is None else argv)])
    c = so.Campaign(name, len(specs), args.seed, vary, args.sim_limit, command,
                    hashlib.sha256(text.encode()).hexdigest(), declared_values(vehicle),
                    vehicle_spec, vehicle_sha256(vehicle))
    done: tuple[list[RunRow], float] = ([], 0.0)
    try:  # before anything flies: a bad --out or another campaign's folder costs no run
        if args.rerun is not None:
            so.make_folder(out)
        else:
            done = so.prepare(out, c, args.resume)
            older = so.missing_columns(out) if done[0] else []
            if older:
                print(f"hauv-sitl sweep: the {len(done[0])} rows kept were written before the "
                      f"columns {', '.join(older)}: those are blank for them (a figure's n "
                      "in the summary counts the rows that have it)", file=sys.stderr)
    except ValueError as exc:
        print(f"hauv-sitl sweep: {exc}", file=sys.stderr)
        return 2
    if args.rerun is not None:
        from sitl.sweep.tools import rerun
        return rerun(RunSpec(text, name, args.seed, args.rerun, vary, args.sim_limit,
                             vehicle_spec), out)

    def terminate(*_: object) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)
    return campaign(specs, c, workers, args.scheduler, out, not args.no_progress,
                    not args.no_plot, done)


def campaign(specs: list[RunSpec], c: Campaign, workers: int, scheduler: str | None,
             out: Path, progress: bool = True, plot: bool = True,
             done: tuple[list[RunRow], float] = ([], 0.0)) -> int:
    """Fly the runs (but those in `done`: a stopped campaign's rows and wall s), write the
    outputs (also after Ctrl-C: the rows finished), print the summary; 0 when every run was
    flown (completed or failed), 1 if the cluster failed, 130 on Ctrl-C."""
    from sitl.sweep.engine import Engine, Progress
    rows: list[RunRow] = list(done[0])
    have = {r.run for r in rows}
    todo = [s for s in specs if s.run not in have]
    interrupted = False
    t0 = time.monotonic() - done[1]
    try:
        engine = Engine(workers, scheduler)
    except (OSError, TimeoutError) as exc:
        where = f"no Dask scheduler at {scheduler}" if scheduler else "no local cluster"
        print(f"hauv-sitl sweep: {where}: {exc}", file=sys.stderr)
        return 1
    label = engine.label
    try:
        bar = Progress(len(todo), f"{c.flown()}, {label}") if progress else None

        def take(row: RunRow) -> None:
            rows.append(row)
            if bar is not None:
                bar(row)
        with contextlib.nullcontext() if bar is None else bar:
            engine.run(todo, take)
    except KeyboardInterrupt:
        interrupted = True
        print(f"hauv-sitl sweep: stopped; {len(rows)} runs finished are kept", file=sys.stderr)
    finally:
        with held_signals(f"hauv-sitl sweep: ending the workers, then writing the {len(rows)} "
                          "rows: a stop now waits for them") as late:
            engine.close()
    return write_outputs(rows, c, time.monotonic() - t0, label, interrupted or bool(late), out,
                         plot and not late)  # stopped twice: no plot


def write_outputs(rows: list[RunRow], c: Campaign, wall_s: float, label: str,
                  interrupted: bool, out: Path, plot: bool = True) -> int:
    """runs.csv and summary.json in out (a Ctrl-C or SIGTERM meanwhile waits until they are
    written, then skips the plot), summary.png (a Ctrl-C while it is drawn skips it), and
    the summary printed: 130 if the campaign or the writing was stopped, else 0."""
    from sitl.sweep import out as so
    out.mkdir(parents=True, exist_ok=True)
    with held_signals(f"hauv-sitl sweep: writing the {len(rows)} rows first") as late:
        doc = so.summary(rows, c, wall_s, label, interrupted)
        so.write_csv(out / "runs.csv", rows, c.vary)
        so.write_json(out / "summary.json", doc)
    stopped = interrupted or bool(late)
    png: Path | None = None
    if plot and not late:
        try:
            from sitl.sweep.plot import plot as draw_png
            draw_png(rows, c.vary, out / "summary.png", c.title())
            png = out / "summary.png"
        except ImportError:
            print('hauv-sitl sweep: no plot without matplotlib: pip install -e ".[plot]"',
                  file=sys.stderr)
        except KeyboardInterrupt:
            stopped = True
            print("hauv-sitl sweep: stopped while drawing summary.png: not drawn (runs.csv "
                  "and summary.json are written)", file=sys.stderr)
    print(so.text(doc))
    print(f"runs:    {out / 'runs.csv'}\nsummary: {out / 'summary.json'}"
          + (f"\nplot:    {png}" if png else ""))
    return 130 if stopped else 0


@contextlib.contextmanager
def held_signals(note: str) -> Iterator[list[int]]:
    """SIGINT and SIGTERM held while the body runs (note said on the first): the list of
    those that came, for the caller to stop after. Outside the main thread: nothing held."""
    import threading
    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return

    def hold(signum: int, _frame: object) -> None:
        if not got:
            print(note, file=sys.stderr, flush=True)
        got.append(signum)
    old = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
