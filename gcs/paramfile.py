"""Parameter files: ArduPilot's `.parm` (`NAME,VALUE` or `NAME VALUE`, `#` comments) and
QGroundControl's `.params` (tab-separated `sysid compid name value type`, `#` header). Read by
content, written by extension. Errors name the line.
"""

from __future__ import annotations

import math
from pathlib import Path

QGC_REAL32 = 9  # MAV_PARAM_TYPE_REAL32


class ParamFileError(ValueError):
    """A line that is not a parameter; the message names the file and line."""


def parse(text: str, name: str = "<params>") -> dict[str, float]:
    """Name -> value, in file order; a name given twice is an error."""
    out: dict[str, float] = {}
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = line.split("\t") if "\t" in line else line.replace(",", " ").split()
        fields = [f.strip() for f in fields if f.strip()]
        if len(fields) == 5:  # QGC: sysid compid name value type
            key, value = fields[2], fields[3]
        elif len(fields) == 2:
            key, value = fields
        else:
            raise ParamFileError(f"{name}:{no}: expected NAME,VALUE or QGC's 5 tab-separated "
                                 f"fields, found {len(fields)}")
        try:
            x = float(value)
        except ValueError:
            raise ParamFileError(f"{name}:{no}: {key}: {value!r} is not a number") from None
        if not math.isfinite(x):
            raise ParamFileError(f"{name}:{no}: {key}: not a finite number")
        if len(key) > 16:
            raise ParamFileError(f"{name}:{no}: {key}: longer than 16 characters")
        if key in out:
            raise ParamFileError(f"{name}:{no}: {key} given twice")
        out[key] = x
    return out


def read(path: str | Path) -> dict[str, float]:
    p = Path(path)
    try:
        return parse(p.read_text(), str(p))
    except OSError as exc:
        raise ParamFileError(f"{p}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ParamFileError(f"{p}: not a text file") from None


def format_for(path: str | Path, values: dict[str, float]) -> str:
    """The text of a parameter file in the format its extension names (.parm or .params)."""
    ext = Path(path).suffix.lower()
    if ext == ".params":
        rows = ["# Onboard parameters for Vehicle 1", "#",
                "# Stack: hauv-sitl", "#", "# Vehicle-Id Component-Id Name Value Type"]
        rows += [f"1\t1\t{k}\t{v:.9g}\t{QGC_REAL32}" for k, v in values.items()]
    elif ext in (".parm", ".param"):
        rows = [f"{k},{v:.9g}" for k, v in values.items()]
    else:
        raise ParamFileError(f"{path}: unknown extension {ext or '(none)'!r}; use .parm "
                             "(ArduPilot) or .params (QGroundControl)")
    return "\n".join(rows) + "\n"


def out_of_range(values: dict[str, float]) -> list[str]:
    """Each value outside its declared range (params/autopilot.yaml), as `NAME X outside
    MIN..MAX`: a file is checked whole before anything is sent."""
    import params
    decls = params.load("autopilot")
    bad = []
    for name, x in values.items():
        d = decls.get(name)
        if d is not None and not (math.isfinite(x) and d.min <= x <= d.max):
            bad.append(f"{name} {x:g} outside {d.min:g}..{d.max:g}")
    return bad
