"""The component metadata files a ground station downloads over MAVLink FTP, made from the
parameter declarations (params/*.yaml) of the table the parameter service serves.

Three files, built once at start (a table's names are fixed for its life; only values change,
and no file holds a value in force):

- `metadata/parameters.json`: QGroundControl's parameter metadata (`"version": 1`, as
  QGroundControl checks, src/Vehicle/ComponentInformation/CompInfoParam.cc), one entry per
  parameter the parameter service serves, in its order: name, type "Float" (every PARAM_VALUE
  goes out as REAL32), shortDesc (the declaration's doc up to its first clause), longDesc (the
  whole doc), units (none for "1"), min, max, default (the vehicle's: params/ with the vehicle
  file's values and its `autopilot:` block, never a set one), group (the YAML section),
  decimalPlaces, increment 1 for a whole-number parameter. The declarations carry no value
  lists or bitmasks, so no entry has `values` or `bitmask`.
- `metadata/parameters.json.xz`: the same bytes, xz-compressed; the one the general file names
  (QGroundControl and MAVSDK inflate a `.xz` by its name).
- `metadata/general.json`: `"version": 1` and `metadataTypes` with the parameter file's type
  (COMP_METADATA_TYPE_PARAMETER, 1), `mftp://` URI and `fileCrc` (QGroundControl skips an entry
  without one, src/Vehicle/ComponentInformation/CompInfoGeneral.cc).

Every CRC is MAVLink's CRC32 (https://mavlink.io/en/guide/crc.html: the reflected 0xEDB88320
table from 0, no final inversion), the one PX4 puts in its general file
(src/lib/component_information/generate_component_general.py) and MAVLink FTP's CalcFileCRC32
answers; QGroundControl keys its metadata cache by it (ComponentInformationManager.cc).

`python -m autopilot.link.metadata [--vehicle NAME|FILE] [--general]` prints a file as served.
Pure: bytes in memory.
"""

from __future__ import annotations

import argparse
import json
import lzma
import re
import sys
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import params
from autopilot import paramtable
from autopilot.paramtable import ParamTable

DIR = "metadata"
GENERAL = f"{DIR}/general.json"
PARAMETERS = f"{DIR}/parameters.json"
PARAMETERS_XZ = f"{PARAMETERS}.xz"
SCHEME = "mftp://"  # QGroundControl and MAVSDK: the path follows, relative to the FTP root
COMP_METADATA_TYPE_PARAMETER = 1
SHORT_MAX = 100  # characters of a shortDesc (QGroundControl shows it in the parameter list)
DIMENSIONLESS = "1"
_PARENTHETICAL = re.compile(r"\s*\([^()]*\)")  # innermost first: a nested one goes in turns
_XZ_FILTERS = [{"id": lzma.FILTER_LZMA2, "preset": 6, "dict_size": 1 << 20}]  # small, quick


def mavlink_crc32(data: bytes) -> int:
    """MAVLink's CRC32 of data: zlib's table, started at 0 and not inverted at the end (zlib
    starts at 0xFFFFFFFF and inverts; seeding it with 0xFFFFFFFF and inverting undoes both)."""
    return zlib.crc32(data, 0xFFFFFFFF) ^ 0xFFFFFFFF


@dataclass(frozen=True)
class MetadataFiles:
    """The files by path (relative to the FTP root) and what COMPONENT_METADATA says of the
    general one."""

    files: Mapping[str, bytes]
    general_uri: str
    general_crc: int


def short_description(doc: str) -> str:
    """The doc without its parenthetical remarks, up to its first clause (a "; " or ". " ends
    it), at most SHORT_MAX characters (cut at a word, with an ellipsis), its first letter
    capitalised."""
    text = " ".join(doc.split())
    while (bare := _PARENTHETICAL.sub("", text)) != text:
        text = bare
    cut = len(text)
    for mark in ("; ", ". ", " ("):
        i = text.find(mark)
        if 0 < i < cut:
            cut = i
    short = text[:cut].rstrip(" .,;:")
    if len(short) > SHORT_MAX:
        short = short[:SHORT_MAX].rsplit(" ", 1)[0].rstrip(" .,;:") + "\u2026"
    return short[:1].upper() + short[1:]


def _decimals(x: float) -> int:
    """Digits after the point that x needs as a REAL32 (7 significant digits)."""
    text = f"{x:.7g}"
    mantissa, _, exponent = text.partition("e")
    digits = len(mantissa.partition(".")[2])
    return max(0, digits - int(exponent or 0))


def decimal_places(d: params.Declaration, default: float) -> int:
    """0 for a whole-number parameter; else what the value, default and bounds need, 2 to 6
    (QGroundControl shows a parameter with no decimalPlaces as a whole number)."""
    if d.is_int:
        return 0
    return min(6, max(2, *(_decimals(x) for x in (d.value, default, d.min, d.max))))


def defaults(table: ParamTable) -> dict[str, float | int]:
    """Each served parameter's default: its value in a table of the same vehicle with nothing
    set over it (params/ with the vehicle file's values and its `autopilot:` block); a name
    such a table does not serve keeps its value in force now (at start)."""
    fresh = paramtable.load(vehicle=table.vehicle)
    return {n: (fresh if n in fresh.decls else table).declaration(n).value for n in table.names}


def parameter_entry(d: params.Declaration, default: float | int) -> dict[str, Any]:
    """One parameter as QGroundControl's FactMetaData::createFromJsonObject reads it."""
    short = short_description(d.doc)
    entry: dict[str, Any] = {"name": d.name, "type": "Float", "shortDesc": short}
    long = " ".join(d.doc.split())
    if long and long != short:
        entry["longDesc"] = long
    if d.unit and d.unit != DIMENSIONLESS:
        entry["units"] = d.unit
    number = int if d.is_int else float
    entry.update({"min": number(d.min), "max": number(d.max), "default": default,
                  "group": d.group, "decimalPlaces": decimal_places(d, default)})
    if d.is_int:
        entry["increment"] = 1
    return entry


def parameters_document(table: ParamTable) -> dict[str, Any]:
    """The parameter metadata of every parameter the table serves, in PARAM_VALUE's order."""
    base = defaults(table)
    return {"version": 1,
            "parameters": [parameter_entry(table.declaration(n), base[n]) for n in table.names]}


def encode(doc: Mapping[str, Any]) -> bytes:
    """A document as served: indented UTF-8 JSON with a final newline."""
    return (json.dumps(doc, indent=2, ensure_ascii=False) + "\n").encode("utf-8")


def build(table: ParamTable) -> MetadataFiles:
    """The three files for the table (see the module's docstring)."""
    plain = encode(parameters_document(table))
    packed = lzma.compress(plain, format=lzma.FORMAT_XZ, filters=_XZ_FILTERS)
    general = encode({"version": 1, "metadataTypes": [
        {"type": COMP_METADATA_TYPE_PARAMETER, "uri": SCHEME + PARAMETERS_XZ,
         "fileCrc": mavlink_crc32(packed)}]})
    return MetadataFiles({GENERAL: general, PARAMETERS: plain, PARAMETERS_XZ: packed},
                         SCHEME + GENERAL, mavlink_crc32(general))


def main(argv: list[str] | None = None) -> int:
    """Print the parameter metadata file (or the general file) as the autopilot serves it."""
    ap = argparse.ArgumentParser(
        prog="python -m autopilot.link.metadata",
        description="Print the parameter metadata a ground station downloads over MAVLink FTP "
                    f"({SCHEME}{PARAMETERS_XZ}, here uncompressed).")
    ap.add_argument("--vehicle", help="a shipped vehicle's name or a vehicle file "
                                      "(default: the default vehicle)")
    ap.add_argument("--general", action="store_true",
                    help=f"print {GENERAL} (the file COMPONENT_METADATA names) instead")
    args = ap.parse_args(argv)
    try:
        vehicle = paramtable.load_vehicle(args.vehicle) if args.vehicle else None
        files = build(paramtable.load(vehicle=vehicle))
    except (params.ParamError, OSError, ValueError) as exc:
        print(f"python -m autopilot.link.metadata: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(files.files[GENERAL if args.general else PARAMETERS].decode("utf-8"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
