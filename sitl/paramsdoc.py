"""`hauv-sitl params`: the declared parameters; `--markdown` writes the reference pages.

The pages are made from the declarations alone (params/*.yaml through params' loader, the
vehicle file's fields from vehicles, the MAVLink tables from autopilot.link: sitl.mavlinkdoc)
and the fixed prose here, so that no page can say what the code does not: docs/parameters.md,
docs/vehicle-file.md and docs/mavlink.md. `--check` writes nothing and exits 1 naming each
page that differs from what it would write (for CI and pre-commit), as PX4 generates its
parameter reference from its module.yaml files.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from importlib import resources
from pathlib import Path

import params
import vehicles
from sitl.docmd import GENERATED, cell, number, slug

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
FILES = ("autopilot", "vehicle", "world", "px4")  # params/NAME.yaml, in the page's order

# who reads each file and how a user sets its values (check each flag in its --help)
SET_BY = {
    "autopilot": (
        "The autopilot's own parameters: gains, limits, failsafes, the schedule. A ground "
        "station sees and sets these (MAVLink PARAM_SET, e.g. `hauv-gcs param set RATE_KP "
        "10`; QGroundControl's parameter list, MAVProxy's `param set`); `--state-dir DIR` "
        "keeps what it set across runs. A `--params FILE` sets them at the start, a vehicle "
        "file's `autopilot:` block gives a vehicle its own defaults, and `hauv-sitl sweep "
        "--vary NAME=LO:HI` draws one per run."),
    "vehicle": (
        "The vehicle: Table I of the paper and the assumptions beside it. A vehicle file "
        "(`--vehicle NAME|FILE`, [vehicle-file.md](vehicle-file.md)) sets them for both "
        "processes; a `--world FILE` may set them too (both processes), a `--params FILE` for "
        "the autopilot only; `hauv-sitl sweep --vary NAME=LO:HI` draws the simulated one (the "
        "autopilot keeps the file's). A ground station does not see them."),
    "world": (
        "The world both processes agree on: home, the water, the floor, waves and current, "
        "the acoustic base. A `--world FILE` sets them for both processes; `hauv-sitl sweep "
        "--vary NAME=LO:HI` draws one per run. A ground station does not see them."),
    "px4": (
        "PX4's names, served after ours only under the px4 identity (`--identity px4`, "
        "MAV_IDENTITY 1) for QGroundControl's PX4 plugin and MAVSDK's PX4 path. An alias is "
        "another name for one of ours (its unit, bounds and value are ours); the declared "
        "ones are read-only and say what is true of this vehicle."),
}


def _comments(stem: str) -> tuple[list[str], dict[str, list[str]]]:
    """A packaged file's opening comment lines, and each top-level group's leading ones."""
    text = resources.files(params).joinpath(f"{stem}.yaml").read_text(encoding="utf-8")
    head: list[str] = []
    groups: dict[str, list[str]] = {}
    group: str | None = None
    lines = text.splitlines()
    k = 0
    while k < len(lines) and lines[k].startswith("#"):
        head.append(lines[k].lstrip("#").strip())
        k += 1
    leading = False
    for line in lines[k:]:
        text = line.strip()
        if line and not line[0].isspace() and not line.startswith("#"):
            group, leading = line.split(":", 1)[0].strip(), True
            groups[group] = []
        elif group is not None and leading and text.startswith("#"):
            groups[group].append(text.lstrip("#").strip())
        elif text:
            leading = False  # only the comments before a group's first entry
    return head, groups


def _prose(lines: list[str]) -> str:
    """Comment lines as one paragraph (a blank comment line starts another)."""
    paras, cur = [], []
    for line in lines:
        if not line:
            if cur:
                paras.append(" ".join(cur))
            cur = []
        else:
            cur.append(line)
    if cur:
        paras.append(" ".join(cur))
    return "\n\n".join(paras)


def _groups(stem: str) -> dict[str, list[params.Declaration]]:
    out: dict[str, list[params.Declaration]] = {}
    for d in params.load(stem).values():  # declaration order: the file's
        out.setdefault(d.group, []).append(d)
    return out


def parameters_page() -> str:
    """docs/parameters.md: every declared parameter, grouped as its file groups them."""
    total = sum(len(params.load(s)) for s in FILES)
    out = ["# Parameter reference", "", GENERATED, "",
           f"Every constant the simulator and the autopilot read is declared once, in "
           f"`params/` ({total} declarations): its default, unit, bounds (min..max), source "
           "(Table I for the paper's values, assumption where the paper is silent, or the "
           "autopilot it follows) and what it means. This page is made from those files.",
           "",
           "## Setting a value", "",
           "- A parameter file (YAML, `NAME: value` or `NAME: {value: ...}`, flat or grouped "
           "as below): `hauv-sitl --params FILE` (also `hauv-autopilot --params FILE`) for the "
           "autopilot, `hauv-sitl --world FILE` for both processes. A name not declared, or a "
           "value out of its bounds, is refused with `FILE:LINE: reason` before anything "
           "starts.",
           "- A vehicle file: `hauv-sitl --vehicle NAME|FILE` sets the vehicle's values and "
           "may set defaults of the autopilot's ([vehicle-file.md](vehicle-file.md)).",
           "- A ground station, while it flies: MAVLink PARAM_SET of the autopilot's names "
           "(`hauv-gcs param set NAME VALUE`, `hauv-gcs param load FILE`); `hauv-sitl "
           "--state-dir DIR` keeps them for the next run. Names are at most 16 characters, "
           "as MAVLink's param_id.",
           "- A campaign: `hauv-sitl sweep MISSION --vary NAME=LO:HI` draws a declared "
           "parameter uniformly per run (LO = HI sets it).",
           "",
           "## Files", ""]
    for stem in FILES:
        parts = (["aliases"] if params.load_aliases(stem) else []) + list(_groups(stem)) \
            + params.table_names(stem)
        out.append(f"- [params/{stem}.yaml](#{slug(f'params/{stem}.yaml')}): "
                   + ", ".join(f"[{g}](#{slug(f'{stem}: {g}')})" for g in parts))
    for stem in FILES:
        head, notes = _comments(stem)
        out += ["", f"## params/{stem}.yaml", "", SET_BY[stem], "",
                f"From the file ([../params/{stem}.yaml](../params/{stem}.yaml)):", "",
                "> " + _prose(head).replace("\n\n", "\n>\n> ")]
        aliases = params.load_aliases(stem)
        if aliases:
            out += ["", f"### {stem}: aliases", "",
                    "| Name | Stands for | A set of it |", "|---|---|---|"]
            ours = {n: d for f in FILES if f != stem for n, d in params.load(f).items()}
            where = {n: f for f in FILES if f != stem for n in params.load(f)}
            for a in aliases.values():
                d = ours[a.target]
                to = f"[`{a.target}`](#{slug(f'{where[a.target]}: {d.group}')})"
                settable = a.settable and where[a.target] == "autopilot"  # a GCS's to set
                out.append(f"| `{a.name}` | {to} | "
                           + ("sets it" if settable else "refused: read-only") + " |")
        for group, decls in _groups(stem).items():
            out += ["", f"### {stem}: {group}", ""]
            if notes.get(group):
                out += [cell(_prose(notes[group]).replace("\n\n", " ")), ""]
            out += ["| Name | Default | Unit | Range | Source | Description |",
                    "|---|---|---|---|---|---|"]
            for d in decls:
                out.append(f"| `{d.name}` | {number(d.value)} | {cell(d.unit)} | "
                           f"{number(d.min, d.is_int)}..{number(d.max, d.is_int)} | "
                           f"{cell(d.source)} | {cell(d.doc)} |")
        tables = params.table_names(stem)
        for name in tables:
            rows = params.load_table(stem, name)
            out += ["", f"### {stem}: {name}", "",
                    f"A table, not a parameter: `{name}` = "
                    + cell(", ".join(number(x) if isinstance(x, int | float) else str(x)
                                     for x in rows)), ""]
    return "\n".join(out).rstrip() + "\n"


# --- the vehicle file ---------------------------------------------------------------------

TOP_FIELDS = {  # vehicles' top-level fields (vehicles._TOP), what each holds
    "base": "a shipped vehicle's name, or a .yaml path relative to this file: start from it "
            "and change only what differs",
    "doc": "one line saying what the vehicle is (`hauv-sitl vehicle list` shows it)",
    "rotor_types": "named rotor types besides `main`, each setting some of the rotor fields "
                   "below and inheriting the rest from `main`",
    "rotors": "the rotor table, in motor order (1 to 16 rows): replaces the base's whole",
    "autopilot": "defaults of the autopilot's own parameters (params/autopilot.yaml), as "
                 "PX4's airframe files set them; a user's `--params` still overrides them",
}
ROW_FIELDS = {  # a rotor row's fields: (unit, meaning)
    "x_m": ("m", "hub position, body FRD x (forward) from the CG"),
    "y_m": ("m", "hub position, body FRD y (right) from the CG"),
    "z_m": ("m", "hub position, body FRD z (down) from the CG: negative is above it"),
    "arm_deg": ("deg", "instead of x_m, y_m, z_m: the hub at arm_length_m along this "
                "direction, from body x towards body y (45: front right)"),
    "layer": ("-", "with arm_deg: `upper` (column_gap_m / 2 above the arm plane, arm_z_m), "
              "`lower` (below it), or absent (in the arm plane)"),
    "spin": ("-", "`cw` or `ccw`, seen from above (from the side the thrust points to); "
             "required"),
    "type": ("-", "a rotor type: `main` (the default, the declared rotor) or one of "
             "`rotor_types`"),
    "axis": ("-", "the thrust direction [x, y, z], body FRD, normalised (default "
             "[0, 0, -1]: body up)"),
}
MINIMAL = """\
doc: "the naviator, 10 % heavier, with a softer rate loop"
base: naviator
mass_kg: 2.2
autopilot:
  RATE_KP: 10.0
"""


def _row_fields() -> set[str]:
    return (vehicles._ROW_XYZ | vehicles._ROW_ARM | vehicles._ROW_LAYER | vehicles._ROW_ANY)


def vehicle_page() -> str:
    """docs/vehicle-file.md: what a vehicle file holds, from vehicles' declarations."""
    if set(TOP_FIELDS) != vehicles._TOP or set(ROW_FIELDS) != _row_fields():
        raise RuntimeError("sitl/paramsdoc.py: TOP_FIELDS or ROW_FIELDS no longer name "
                           "vehicles' fields: update them")
    decls = params.load("vehicle")
    out = ["# Vehicle files", "", GENERATED, "",
           "A vehicle file (YAML) is one vehicle that the simulator and the autopilot both "
           "build from: `hauv-sitl --vehicle NAME|FILE` (also `hauv-sim`, `hauv-autopilot`, "
           "`hauv-sitl sweep` and `hauv-sitl bench`). `hauv-sitl vehicle list` names the "
           "shipped ones, `hauv-sitl vehicle show NAME|FILE` prints one as both processes "
           "will build it. A file that cannot be flown as written is refused with "
           "`FILE:LINE: reason` before anything starts.",
           "", "## Top-level fields", "", "| Field | Holds |", "|---|---|"]
    for k in sorted(TOP_FIELDS):
        out.append(f"| `{k}` | {cell(TOP_FIELDS[k])} |")
    out += ["", "Any other top-level key is a vehicle declaration of "
            "[params/vehicle.yaml](parameters.md#paramsvehicleyaml), as `name: value` or "
            "`name: {value, unit, source, doc}` (unit, if given, must be the declared one), "
            "flat or under its group's name. A file with neither `base` nor `rotors` sets "
            "values over the default vehicle, "
            f"{vehicles.DEFAULT}.",
            "", "## The rotor table", "",
            f"`rotors:` lists the rotors in motor order (1 to {vehicles.MAX_ROTORS} rows; "
            "actuator output k drives row k). Each row gives its hub as `x_m, y_m, z_m` or as "
            "`arm_deg` (and `layer`), never both.", "",
            "| Column | Unit | Meaning |", "|---|---|---|"]
    for k, (unit, what) in ROW_FIELDS.items():
        out.append(f"| `{k}` | {unit} | {cell(what)} |")
    out += ["", "## Rotor types", "",
            "`main` is the rotor the vehicle declarations describe; an entry of "
            "`rotor_types:` (a name, then any of these fields, and `doc`) is another, "
            "inheriting the fields it does not set from `main`. A water thruster is a type "
            "like any other.", "",
            "| Field | Default (main) | Unit | Range | Meaning |", "|---|---|---|---|---|"]
    for k in vehicles.ROTOR_FIELDS:
        d = decls[k]
        out.append(f"| `{k}` | {number(d.value)} | {cell(d.unit)} | "
                   f"{number(d.min, d.is_int)}..{number(d.max, d.is_int)} | {cell(d.doc)} |")
    out += ["", "## Values a file may set", "",
            "Every declaration of params/vehicle.yaml, by group "
            "([parameters.md](parameters.md#paramsvehicleyaml) gives each one's unit, bounds "
            "and meaning), and under `autopilot:` any of "
            "[params/autopilot.yaml](parameters.md#paramsautopilotyaml)'s.", ""]
    for group, ds in _groups("vehicle").items():
        out.append(f"- [{group}](parameters.md#{slug(f'vehicle: {group}')}): "
                   + ", ".join(f"`{d.name}`" for d in ds))
    out += ["", "## Shipped vehicles", "", "| Name | Rotors | Base | What it is |",
            "|---|---|---|---|"]
    for name in vehicles.names():
        v = vehicles.load(name)
        base = " <- ".join(Path(f).stem for f in v.files[:-1]) or "-"
        out.append(f"| [{name}](../vehicles/{name}.yaml) | {v.n_rotors} | {base} | "
                   f"{cell(v.doc)} |")
    shipped = vehicles.path(vehicles.DEFAULT).read_text(encoding="utf-8")
    out += ["", "## Examples", "",
            f"The default vehicle, vehicles/{vehicles.DEFAULT}.yaml, as shipped:", "",
            "```yaml", shipped.rstrip(), "```", "",
            "A file of a few values over a shipped vehicle "
            "(`hauv-sitl vehicle show heavy.yaml`):", "",
            "```yaml", MINIMAL.rstrip(), "```"]
    return "\n".join(out).rstrip() + "\n"


def pages() -> dict[str, str]:
    """Every generated page: file name (in docs/) -> its text."""
    from sitl.mavlinkdoc import mavlink_page
    makers: dict[str, Callable[[], str]] = {"parameters.md": parameters_page,
                                            "vehicle-file.md": vehicle_page,
                                            "mavlink.md": mavlink_page}
    return {name: make() for name, make in makers.items()}


def stale(folder: Path, made: dict[str, str] | None = None) -> list[str]:
    """The pages in folder that differ from what would be written (or are missing)."""
    made = pages() if made is None else made
    out = []
    for name, text in made.items():
        p = folder / name
        if not p.is_file() or p.read_text(encoding="utf-8") != text:
            out.append(name)
    return out


def listing() -> str:
    """Every declaration, one a line: file, name, default, unit, range."""
    lines = []
    for stem in FILES:
        for d in params.load(stem).values():
            lines.append(f"{stem:<9} {d.name:<24} {number(d.value):>12} {d.unit:<12} "
                         f"{number(d.min, d.is_int)}..{number(d.max, d.is_int)}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="hauv-sitl params", description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true",
                    help="write docs/parameters.md, docs/vehicle-file.md and docs/mavlink.md "
                         "from the declarations")
    ap.add_argument("--out", default=None, metavar="DIR",
                    help="with --markdown: where the pages go (default: the checkout's docs/)")
    ap.add_argument("--check", action="store_true",
                    help="with --markdown: write nothing; exit 1 naming each page that "
                         "differs from what would be written")
    args = ap.parse_args(argv)
    if not args.markdown:
        if args.check or args.out:
            ap.error("--out and --check go with --markdown")
        print(listing())
        return 0
    folder = Path(args.out) if args.out else DOCS
    made = pages()
    if args.check:
        old = stale(folder, made)
        for name in old:
            print(f"hauv-sitl params: {folder / name} is stale: run `hauv-sitl params "
                  "--markdown`", file=sys.stderr)
        return 1 if old else 0
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in made.items():
        (folder / name).write_text(text, encoding="utf-8")
        print(folder / name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
