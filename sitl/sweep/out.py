"""A campaign's outputs: campaign.json (what the campaign is, written before its first run),
runs.csv (one row per run, in run order), summary.json (completion rate, percentiles of each
figure, every failure) and the summary printed at the end."""

from __future__ import annotations

import csv
import json
import math
import shlex
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from sitl.sweep.campaign import RunRow, Vary

NAV_FIGURES = ("est_drift_m", "under_water_s", "aid_vel_s", "aid_pos_s", "dvl_lock_frac")
FIGURES = ("dive_crossing_s", "breach_crossing_s", "dive_tilt_deg", "breach_tilt_deg",
           "max_depth_m", "peak_current_a", "dive_reversal_m", "breach_reversal_m",
           "rotor_limit_ratio", "est_err_m", "dry_held_s", *NAV_FIGURES)  # Figures' order
# the columns of older sweeps where they were, the figures added since after them
COLUMNS = ("run", "seed", "completed", "reason", *FIGURES[:-len(NAV_FIGURES)], "sim_s",
           "wall_s", *NAV_FIGURES)
DECIMALS = {"dive_crossing_s": 4, "breach_crossing_s": 4, "dive_tilt_deg": 3,
            "breach_tilt_deg": 3, "max_depth_m": 4, "peak_current_a": 3, "sim_s": 4,
            "dive_reversal_m": 4, "breach_reversal_m": 4, "rotor_limit_ratio": 3,
            "est_err_m": 3, "dry_held_s": 4, "est_drift_m": 3, "under_water_s": 3,
            "aid_vel_s": 3, "aid_pos_s": 3, "dvl_lock_frac": 4,
            "wall_s": 3}
PERCENTILES = (50, 90, 99)
LOW_WORST = ("aid_vel_s", "aid_pos_s", "dvl_lock_frac")  # less is worse: their tail is low
RECORD = "campaign.json"  # the campaign's identity, in its folder before its first run
OUTPUTS = ("runs.csv", "summary.json", "summary.png")
IDENTITY_NEEDS = ("mission", "campaign_seed", "runs_asked", "sim_limit_s", "vary")  # summary.json
IDENTITY_MORE = ("mission_sha256", "declared",  # since campaign.json
                 "vehicle", "vehicle_sha256")  # since vehicle files
PRE_VEHICLE = "naviator"  # what a campaign recorded without a vehicle flew (the only one then)


@dataclass(frozen=True)
class Campaign:
    """What a campaign was asked for, as the summary records it. mission_sha256: of the
    mission file's text; declared: params/ file -> name -> the value the runs start from
    (what --vary does not draw: the vehicle's, for the vehicle declarations); vehicle: what
    they fly (a shipped vehicle's name or a vehicle file's absolute path, as the runs get it)
    and vehicle_sha256: of the files it was resolved from (sitl.sweep.cli.vehicle_sha256)."""

    mission: str
    runs: int
    seed: int
    vary: tuple[Vary, ...]
    sim_limit_s: float
    command: str
    mission_sha256: str = ""
    declared: dict[str, dict[str, float]] = field(default_factory=dict)
    vehicle: str = PRE_VEHICLE
    vehicle_sha256: str = ""

    def identity(self) -> dict:
        """What makes two campaigns the same one (their rows the same, but for wall_s):
        campaign.json's content but the command."""
        return {"mission": self.mission, "mission_sha256": self.mission_sha256,
                "vehicle": self.vehicle, "vehicle_sha256": self.vehicle_sha256,
                "campaign_seed": self.seed, "runs_asked": self.runs,
                "sim_limit_s": self.sim_limit_s,
                "vary": {v.name: [v.lo, v.hi, v.file] for v in self.vary},
                "declared": self.declared}

    def vehicle_name(self) -> str:
        """The vehicle as a reader names it: a shipped one's name, a file's name."""
        return vehicle_name(self.vehicle)

    def flown(self) -> str:
        """The mission and what flies it: "naviator.yaml on flatquad"."""
        return f"{self.mission} on {self.vehicle_name()}"

    def title(self) -> str:
        """The mission, the vehicle, the seed and each --vary (a range, or the value set for
        every run)."""
        vary = [f"{v.name} in [{v.lo:g}, {v.hi:g}]" if v.hi > v.lo else f"{v.name} = {v.lo:g}"
                for v in self.vary]
        return ", ".join([self.flown(), f"seed {self.seed}", *vary])


def vehicle_name(spec: str) -> str:
    """A recorded vehicle as a reader names it: a shipped one's name, a file's name."""
    return Path(spec).name if ("/" in spec or spec.endswith((".yaml", ".yml"))) else spec


def write_record(out: Path, c: Campaign) -> None:
    """campaign.json: the campaign's identity and the command that started it."""
    write_json(out / RECORD, {**c.identity(), "command": c.command})


def recorded(out: Path) -> dict | None:
    """The identity of the campaign in out (and its command): campaign.json's, or the fields
    of an older sweep's summary.json; None if out holds none of a campaign's files.
    ValueError naming the file if one is there but cannot be read."""
    for name in (RECORD, "summary.json"):
        path = out / name
        if not path.exists():
            continue
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise ValueError(f"its {name} is not a campaign's record ({exc})") from None
        if not isinstance(doc, dict) or not all(k in doc for k in IDENTITY_NEEDS):
            raise ValueError(f"its {name} is not a campaign's record")
        return {k: doc[k] for k in (*IDENTITY_NEEDS, *IDENTITY_MORE, "command") if k in doc}
    there = [n for n in OUTPUTS if (out / n).exists()]
    if there:
        raise ValueError(f"it holds {', '.join(there)} but no {RECORD} nor summary.json to "
                         "say which campaign they are")
    return None


def differences(theirs: dict, mine: dict) -> list[str]:
    """What differs between a recorded identity and this campaign's, each as "what, theirs
    there, mine here" (only what both record: an older sweep's summary.json has no mission digest
    nor declared values; another vehicle's values are its own, not listed)."""
    out = []
    names = {"mission": "mission", "campaign_seed": "seed", "runs_asked": "runs",
             "sim_limit_s": "sim-limit"}
    for k, what in names.items():
        if k in theirs and theirs[k] != mine[k]:
            out.append(f"{what} {number(theirs[k])} there, {number(mine[k])} here")
    if theirs.get("mission_sha256", mine["mission_sha256"]) != mine["mission_sha256"]:
        out.append(f"{mine['mission']}'s text differs")
    other = vehicle_differences(theirs, mine)
    out += other
    if "vary" in theirs and theirs["vary"] != mine["vary"]:
        def vary(d: dict) -> str:
            return " ".join(f"{n}={number(lo)}:{number(hi)}"
                            for n, (lo, hi, _f) in d.items()) or "none"
        out.append(f"--vary {vary(theirs['vary'])} there, {vary(mine['vary'])} here")
    decl_t, decl_m = theirs.get("declared", mine["declared"]), mine["declared"]
    changed = [f"params/{f}.yaml {n} {number(decl_t.get(f, {}).get(n))} there, "
               f"{number(decl_m.get(f, {}).get(n))} here"
               for f in sorted({*decl_t, *decl_m}) if not (other and f == "vehicle")
               for n in sorted({*decl_t.get(f, {}), *decl_m.get(f, {})})
               if decl_t.get(f, {}).get(n) != decl_m.get(f, {}).get(n)]
    out += changed[:3] + ([f"{len(changed) - 3} more declared values"]
                          if len(changed) > 3 else [])
    return out


def vehicle_differences(theirs: dict, mine: dict) -> list[str]:
    """The vehicle, if it differs: by its files' digest where both record one (the same files
    under another name or path are the same vehicle), else by name (a record of before
    vehicles flew the naviator)."""
    t_spec, m_spec = theirs.get("vehicle", PRE_VEHICLE), mine.get("vehicle", PRE_VEHICLE)
    there, here = vehicle_name(t_spec), vehicle_name(m_spec)
    if theirs.get("vehicle_sha256") and mine.get("vehicle_sha256"):
        if theirs["vehicle_sha256"] == mine["vehicle_sha256"]:
            return []
        if t_spec == m_spec:
            return [f"vehicle {here}'s files differ"]
    elif there == here:
        return []
    if there == here:  # two files of one name
        there, here = t_spec, m_spec
    return [f"vehicle {there} there, {here} here"]


def number(x: object) -> str:
    """A recorded value as it was given: a float exact and short (2, 0.1, 1e-05), else as
    it is (a name; None: not declared)."""
    if isinstance(x, float):
        text = repr(x)
        return text[:-2] if text.endswith(".0") else text
    return str(x)


def resume_command(command: str) -> str:
    """A recorded command with --resume (once)."""
    return command if "--resume" in shlex.split(command) else f"{command} --resume"


def make_folder(out: Path) -> None:
    """out made if need be, and written to once (a file made and removed); ValueError, one
    line, if it is a file or cannot be made or written."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: not a folder (a file is there)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot write there: {exc.strerror or exc}") from None


def prepare(out: Path, c: Campaign, resume: bool) -> tuple[list[RunRow], float]:
    """Before the first run: the folder made (or checked) and found writable, refused if it
    holds another campaign, or this one without `resume`; then this campaign's record
    written. The rows and wall s to keep (--resume). ValueError, one line: why, and the way
    out."""
    out_text = f"--out {out}"
    if resume and not out.exists():
        raise ValueError(f"{out_text}: no campaign to resume (no such folder)")
    make_folder(out)
    try:
        theirs = recorded(out)
    except ValueError as exc:
        raise ValueError(f"{out_text}: {exc}; give another --out") from None
    mine = c.identity()
    if theirs is None:
        if resume:
            raise ValueError(f"{out_text}: no campaign to resume (no {RECORD} there)")
        write_record(out, c)
        return [], 0.0
    diff = differences(theirs, mine)
    if diff:
        how = (f"resume it with `{resume_command(theirs['command'])}`"
               if theirs.get("command") else "resume it with its own command and --resume")
        raise ValueError(f"{out_text} holds another campaign ({'; '.join(diff)}): {how}, "
                         "or give another --out")
    done = read_rows(out, c)
    if not resume:
        left = c.runs - len(done[0])
        raise ValueError(f"{out_text} holds this campaign already ({len(done[0])} of {c.runs} "
                         "runs flown): add --resume to keep them and fly "
                         + (f"the {left} left" if left else "none (the summary written again)")
                         + ", or give another --out (or remove the folder) to fly it all again")
    if not (out / RECORD).exists():
        write_record(out, c)  # an older sweep's campaign, resumed
    return done


def figure(row: RunRow, name: str) -> float | None:
    return getattr(row.figures, name)


def cell(name: str, x: float | None) -> str:
    return "" if x is None else f"{x:.{DECIMALS[name]}f}"


def write_csv(path: Path, rows: list[RunRow], vary: tuple[Vary, ...]) -> None:
    """runs.csv: COLUMNS, then one column per varied parameter (its drawn value, exact)."""
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow([*COLUMNS, *(v.name for v in vary)])
        for r in sorted(rows, key=lambda r: r.run):
            values = dict(r.values)
            fixed = {"run": r.run, "seed": r.seed, "completed": int(r.completed),
                     "reason": r.reason, "sim_s": cell("sim_s", r.sim_s),
                     "wall_s": cell("wall_s", r.wall_s)}
            w.writerow([fixed[n] if n in fixed else cell(n, figure(r, n)) for n in COLUMNS]
                       + [repr(values[v.name]) if v.name in values else "" for v in vary])


def missing_columns(out: Path) -> list[str]:
    """The figures a campaign's runs.csv in out has no column for (written by an older sweep:
    its rows read back without them, blank in the runs.csv written again); [] if there is no
    runs.csv."""
    path = out / "runs.csv"
    if not path.exists():
        return []
    with path.open(newline="") as f:
        header = next(csv.reader(f), [])
    return [n for n in FIGURES if n not in header]


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def read_rows(out: Path, c: Campaign) -> tuple[list[RunRow], float]:
    """The rows of a stopped campaign in out and the wall seconds it took, to go on with it
    (--resume): none if it was stopped before writing any; ValueError if out holds another
    campaign (see Campaign.identity) or none."""
    from sitl.sweep.truthtrack import Figures
    try:
        theirs = recorded(out)
    except ValueError as exc:
        raise ValueError(f"{out}: {exc}") from None
    if theirs is None:
        raise ValueError(f"{out}: no campaign to resume")
    diff = differences(theirs, c.identity())
    if diff:
        raise ValueError(f"{out} holds another campaign: {'; '.join(diff)}")
    if not (out / "runs.csv").exists():
        return [], 0.0  # recorded, then stopped before any row was written
    try:
        table = read_csv(out / "runs.csv")
        doc = json.loads((out / "summary.json").read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{out}: no campaign to resume ({exc})") from None

    def num(r: dict[str, str], k: str) -> float | None:
        return float(r[k]) if r[k] != "" else None
    rows = []
    for r in table:
        f = Figures(*(num(r, n) for n in FIGURES[:4]), float(r["max_depth_m"]),
                    num(r, "peak_current_a"), (),
                    *(num(r, n) if n in r else None for n in FIGURES[6:]))
        rows.append(RunRow(int(r["run"]), int(r["seed"]), r["completed"] == "1", r["reason"],
                           f, float(r["sim_s"]), float(r["wall_s"]),
                           tuple((v.name, float(r[v.name])) for v in c.vary)))
    return rows, float(doc.get("wall_s", 0.0))


def percentile(xs: list[float], q: float) -> float:
    """The q-th percentile (linear between order statistics, as numpy's default)."""
    s = sorted(xs)
    k = (len(s) - 1) * q / 100.0
    lo = math.floor(k)
    hi = min(lo + 1, len(s) - 1)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def stats(xs: list[float]) -> dict[str, float | int]:
    """n, min, p1 (the tail of a figure of which less is worse), the PERCENTILES, max (the
    worst of a duration or a tilt) and the mean."""
    if not xs:
        return {"n": 0}
    out: dict[str, float | int] = {"n": len(xs), "min": min(xs), "p1": percentile(xs, 1)}
    out.update({f"p{q}": percentile(xs, q) for q in PERCENTILES})
    out.update({"max": max(xs), "mean": sum(xs) / len(xs)})
    return out


def code_version() -> dict[str, object]:
    """The commit the campaign ran on and how many files differed from it (git, read only),
    so that a campaign can be flown again on the same code."""
    import subprocess
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                              text=True, timeout=10)
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                cwd=root, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return {"commit": None}
    if head.returncode != 0:
        return {"commit": None}
    return {"commit": head.stdout.strip(), "modified_files": len(status.stdout.splitlines())}


def summary(rows: list[RunRow], c: Campaign, wall_s: float, workers: str,
            interrupted: bool) -> dict:
    """summary.json's content. Each figure's statistics are over every run that has the
    figure, failed ones included (a turned-over breach is the tail a campaign looks for)."""
    rows = sorted(rows, key=lambda r: r.run)
    done = sum(r.completed for r in rows)
    return {
        "mission": c.mission, "vehicle": c.vehicle, "vehicle_sha256": c.vehicle_sha256,
        "command": c.command, "campaign_seed": c.seed,
        "runs_asked": c.runs, "runs": len(rows), "interrupted": interrupted,
        "vary": {v.name: [v.lo, v.hi, v.file] for v in c.vary},
        "sim_limit_s": c.sim_limit_s, "workers": workers, "wall_s": round(wall_s, 2),
        "code": code_version(),
        "completed": done, "completion_rate": done / len(rows) if rows else 0.0,
        "figures": {n: stats([x for r in rows if (x := figure(r, n)) is not None])
                    for n in FIGURES},
        "failures": [{"run": r.run, "seed": r.seed, "reason": r.reason,
                      **{k: v for k, v in r.values}} for r in rows if not r.completed],
    }


def write_json(path: Path, doc: dict) -> None:
    path.write_text(json.dumps(doc, indent=1) + "\n")


def text(doc: dict) -> str:
    """The printed summary: completion, each figure's median, p99 and worst (of a figure of
    which less is worse, LOW_WORST, marked "(low)": p1 and the least), the failures."""
    lines = [f"{doc['mission']} on {vehicle_name(doc.get('vehicle', PRE_VEHICLE))}: "
             f"{doc['completed']}/{doc['runs']} runs completed "
             f"({doc['completion_rate'] * 100:.1f}%)"
             + (f", stopped after {doc['runs']} of {doc['runs_asked']}"
                if doc["interrupted"] else "")
             + f" in {doc['wall_s']:.0f} s of wall time ({doc['workers']})"]
    lines.append(f"  {'figure':<20} {'n':>4} {'median':>9} {'p99':>9} {'worst':>9}")
    for name, s in doc["figures"].items():
        low = name in LOW_WORST
        label = f"{name} (low)" if low else name
        if s["n"]:
            tail, worst = (s.get("p1", s["min"]), s["min"]) if low else (s["p99"], s["max"])
            lines.append(f"  {label:<20} {s['n']:>4} {s['p50']:>9.3f} {tail:>9.3f} "
                         f"{worst:>9.3f}")
        else:
            lines.append(f"  {label:<20} {0:>4} {'-':>9} {'-':>9} {'-':>9}")
    if any(doc["figures"].get(n, {}).get("n") for n in LOW_WORST):
        lines.append("  (low): less is worse; p1 and the least in its p99 and worst columns")
    fails = doc["failures"]
    if fails:
        lines.append(f"  failed runs ({len(fails)}):")
        lines += [f"    run {f['run']} (seed {f['seed']}): {f['reason']}" for f in fails[:20]]
        if len(fails) > 20:
            lines.append(f"    ... and {len(fails) - 20} more in summary.json")
    return "\n".join(lines)
