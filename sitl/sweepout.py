"""A campaign's outputs: runs.csv (one row per run, in run order), summary.json (completion
rate, percentiles of each figure, every failure) and the summary printed at the end."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from sitl.campaign import RunRow, Vary

FIGURES = ("dive_crossing_s", "breach_crossing_s", "dive_tilt_deg", "breach_tilt_deg",
           "max_depth_m", "peak_current_a", "dive_reversal_m", "breach_reversal_m",
           "rotor_limit_ratio", "est_err_m", "dry_held_s")
COLUMNS = ("run", "seed", "completed", "reason", *FIGURES, "sim_s", "wall_s")
DECIMALS = {"dive_crossing_s": 4, "breach_crossing_s": 4, "dive_tilt_deg": 3,
            "breach_tilt_deg": 3, "max_depth_m": 4, "peak_current_a": 3, "sim_s": 4,
            "dive_reversal_m": 4, "breach_reversal_m": 4, "rotor_limit_ratio": 3,
            "est_err_m": 3, "dry_held_s": 4,
            "wall_s": 3}
PERCENTILES = (50, 90, 99)


@dataclass(frozen=True)
class Campaign:
    """What a campaign was asked for, as the summary records it."""

    mission: str
    runs: int
    seed: int
    vary: tuple[Vary, ...]
    sim_limit_s: float
    command: str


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
            w.writerow([r.run, r.seed, int(r.completed), r.reason,
                        *(cell(n, figure(r, n)) for n in FIGURES), cell("sim_s", r.sim_s),
                        cell("wall_s", r.wall_s),
                        *(repr(values[v.name]) if v.name in values else "" for v in vary)])


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def read_rows(out: Path, c: Campaign) -> tuple[list[RunRow], float]:
    """The rows of a stopped campaign in out and the wall seconds it took, to go on with it
    (--resume); ValueError if out holds another campaign (mission, seed, runs, ranges or
    sim-time limit)."""
    from sitl.truthtrack import Figures
    try:
        doc = json.loads((out / "summary.json").read_text())
        table = read_csv(out / "runs.csv")
    except (OSError, ValueError) as exc:
        raise ValueError(f"{out}: no campaign to resume ({exc})") from None
    mine = {"mission": c.mission, "campaign_seed": c.seed, "runs_asked": c.runs,
            "sim_limit_s": c.sim_limit_s,
            "vary": {v.name: [v.lo, v.hi, v.file] for v in c.vary}}
    theirs = {k: doc.get(k) for k in mine}
    if theirs != mine:
        raise ValueError(f"{out} holds another campaign: {theirs}, not {mine}")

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
    """n, min, the PERCENTILES, max (the worst of a duration or a tilt) and the mean."""
    if not xs:
        return {"n": 0}
    out: dict[str, float | int] = {"n": len(xs), "min": min(xs)}
    out.update({f"p{q}": percentile(xs, q) for q in PERCENTILES})
    out.update({"max": max(xs), "mean": sum(xs) / len(xs)})
    return out


def code_version() -> dict[str, object]:
    """The commit the campaign ran on and how many files differed from it (git, read only),
    so that a campaign can be flown again on the same code."""
    import subprocess
    root = Path(__file__).resolve().parents[1]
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
        "mission": c.mission, "command": c.command, "campaign_seed": c.seed,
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
    """The printed summary: completion, each figure's median, p99 and worst, the failures."""
    lines = [f"{doc['mission']}: {doc['completed']}/{doc['runs']} runs completed "
             f"({doc['completion_rate'] * 100:.1f}%)"
             + (f", stopped after {doc['runs']} of {doc['runs_asked']}"
                if doc["interrupted"] else "")
             + f" in {doc['wall_s']:.0f} s of wall time ({doc['workers']})"]
    lines.append(f"  {'figure':<18} {'n':>4} {'median':>9} {'p99':>9} {'worst':>9}")
    for name, s in doc["figures"].items():
        if s["n"]:
            lines.append(f"  {name:<18} {s['n']:>4} {s['p50']:>9.3f} {s['p99']:>9.3f} "
                         f"{s['max']:>9.3f}")
        else:
            lines.append(f"  {name:<18} {0:>4} {'-':>9} {'-':>9} {'-':>9}")
    fails = doc["failures"]
    if fails:
        lines.append(f"  failed runs ({len(fails)}):")
        lines += [f"    run {f['run']} (seed {f['seed']}): {f['reason']}" for f in fails[:20]]
        if len(fails) > 20:
            lines.append(f"    ... and {len(fails) - 20} more in summary.json")
    return "\n".join(lines)
