"""Parameter declarations: the one place every constant is declared (value, unit, bounds, source).

`load("vehicle")` reads the packaged params/vehicle.yaml; `apply_overrides` checks a user file
(name: value, or name: {value: ...}) against those declarations. Unknown names and values out of
bounds are refused with a ParamError that names them; nothing is half-applied.

A packaged file may also name aliases, other names for parameters declared elsewhere
(`load_aliases`: params/px4.yaml's PX4 names): in an `aliases` group `NAME: OURS` (a set of
NAME sets OURS) and in a `shown` group the same, read-only. An alias declares nothing itself:
its unit, bounds and value are those of OURS (autopilot.paramtable serves them).
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

__all__ = ["Alias", "Declaration", "ParamError", "apply_overrides", "did_you_mean", "load",
           "load_aliases", "load_file", "load_table"]

_FIELDS = {"value", "unit", "min", "max", "source", "doc"}


class ParamError(ValueError):
    """A parameter file or value that does not match its declaration."""


@dataclass(frozen=True, slots=True)
class Declaration:
    """One declared scalar: value within [min, max], in `unit`."""

    name: str
    value: float | int
    unit: str
    min: float
    max: float
    source: str
    doc: str
    group: str

    @property
    def is_int(self) -> bool:
        return isinstance(self.value, int)

    def checked(self, value: Any) -> float | int:
        """Return `value` coerced to this declaration's type, or raise ParamError."""
        if isinstance(value, str):  # YAML 1.1 reads 6e-5 (no dot) as a string
            try:
                value = float(value)
            except ValueError:
                raise ParamError(f"{self.name}: {value!r} is not a number") from None
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParamError(f"{self.name}: {value!r} is not a number")
        if not math.isfinite(value):
            raise ParamError(f"{self.name}: {value!r} is not finite")
        if self.is_int:
            if float(value) != int(value):
                raise ParamError(f"{self.name}: {value!r} is not a whole number")
            value = int(value)
        else:
            value = float(value)
        if not self.min <= value <= self.max:
            raise ParamError(
                f"{self.name}: {value} {self.unit} is outside [{self.min}, {self.max}]"
            )
        return value


@dataclass(frozen=True, slots=True)
class Alias:
    """Another name for a parameter declared elsewhere: one value, OURS's."""

    name: str
    target: str
    settable: bool  # a set of the alias sets the target (if the target may be set at all)


ALIAS_GROUPS = {"aliases": True, "shown": False}  # group -> settable
NAME_MAX = 16  # MAVLink's param_id


_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's, where PyYAML has it:
# the same safe constructor and resolver, ten times faster (a process reads four files at start)


def yaml_error(name: str, exc: yaml.YAMLError) -> str:
    """PyYAML's complaint in one line: `NAME:LINE:COLUMN: not valid YAML: what`."""
    mark = getattr(exc, "problem_mark", None)
    where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
    what = " ".join(str(getattr(exc, "problem", None) or exc).split())
    return f"{name}{where}: not valid YAML: {what}"


def _read_yaml(path: Path | str, text: str) -> dict[str, Any]:
    try:
        doc = yaml.load(text, Loader=_LOADER)  # noqa: S506 - a safe loader
    except yaml.YAMLError as exc:
        raise ParamError(yaml_error(str(path), exc)) from None
    if doc is None:
        return {}
    if not isinstance(doc, dict):
        raise ParamError(f"{path}: expected a mapping at the top level")
    return doc


Parsed = tuple[dict[str, Declaration], dict[str, list], dict[str, Alias]]


def _parse(path: str, doc: dict[str, Any]) -> Parsed:
    decls: dict[str, Declaration] = {}
    tables: dict[str, list] = {}
    aliases: dict[str, Alias] = {}
    for group, body in doc.items():
        if isinstance(body, list):
            tables[group] = body
            continue
        if not isinstance(body, dict):
            raise ParamError(f"{path}: group {group!r} must be a mapping or a table")
        if group in ALIAS_GROUPS:
            for name, target in body.items():
                if not (isinstance(name, str) and isinstance(target, str)
                        and len(name) <= NAME_MAX):
                    raise ParamError(f"{path}: {name}: an alias is NAME (at most {NAME_MAX} "
                                     "characters): THE_NAME_IT_STANDS_FOR")
                if name in aliases:
                    raise ParamError(f"{path}: {name} is declared twice")
                aliases[name] = Alias(name, target, ALIAS_GROUPS[group])
            continue
        for name, spec in body.items():
            if not isinstance(spec, dict) or set(spec) != _FIELDS:
                raise ParamError(f"{path}: {name} must declare exactly {sorted(_FIELDS)}")
            if name in decls:
                raise ParamError(f"{path}: {name} is declared twice")
            lo, hi, value = spec["min"], spec["max"], spec["value"]
            d = Declaration(name, value, str(spec["unit"]), float(lo), float(hi),
                            str(spec["source"]), str(spec["doc"]), group)
            d.checked(value)
            decls[name] = d
    if twice := set(decls) & set(aliases):
        raise ParamError(f"{path}: {', '.join(sorted(twice))} declared and an alias")
    return decls, tables, aliases


@functools.cache
def _packaged(name: str) -> Parsed:
    """A packaged file, read and checked once per process (the files do not change)."""
    text = resources.files(__name__).joinpath(f"{name}.yaml").read_text(encoding="utf-8")
    return _parse(f"params/{name}.yaml", _read_yaml(name, text))


def load(name: str) -> dict[str, Declaration]:
    """Declarations of a packaged file, e.g. load("vehicle") -> params/vehicle.yaml."""
    return dict(_packaged(name)[0])  # the Declarations are frozen; the mapping is the caller's


def load_table(name: str, table: str) -> list[dict[str, Any]]:
    """A table (list of rows) of a packaged file, e.g. load_table("vehicle",
    "battery_ocv_cell_v")."""
    return copy.deepcopy(_packaged(name)[1][table])


def table_names(name: str) -> list[str]:
    """The tables of a packaged file, in file order, e.g. table_names("vehicle")."""
    return list(_packaged(name)[1])


def load_aliases(name: str) -> dict[str, Alias]:
    """The aliases of a packaged file, e.g. load_aliases("px4")."""
    return dict(_packaged(name)[2])


def did_you_mean(name: str, names: Iterable[str]) -> str:
    """"; did you mean A, B?" with the declared names closest to a mistyped one (difflib's),
    or "" when none is close: the one hint every command gives for an unknown name."""
    near = difflib.get_close_matches(str(name), list(names), n=3)
    return f"; did you mean {', '.join(near)}?" if near else ""


def _packaged_names() -> dict[str, str]:
    """Every declared name -> the packaged file declaring it (params/NAME.yaml)."""
    out: dict[str, str] = {}
    for f in sorted(resources.files(__name__).iterdir(), key=lambda x: x.name):
        if f.name.endswith(".yaml"):
            stem = f.name.removesuffix(".yaml")
            out.update(dict.fromkeys(_packaged(stem)[0], stem))
    return out


def _key_lines(text: str) -> list[list[int]] | None:
    """The line of each key of a mapping document, top level then each value's own keys
    (None where the document is no mapping or cannot be composed)."""
    try:
        root = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError:
        return None
    if not isinstance(root, yaml.MappingNode):
        return None
    return [[k.start_mark.line + 1,
             *([kk.start_mark.line + 1 for kk, _ in v.value] if isinstance(v, yaml.MappingNode)
               else [])] for k, v in root.value]


def _duplicate(path: Path | str, text: str) -> str | None:
    """`FILE:LINE: NAME is set twice (first on line K)` for a key repeated in one mapping
    (PyYAML keeps the last silently), else None."""
    try:
        root = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError:
        return None
    todo = [root] if isinstance(root, yaml.MappingNode) else []
    while todo:
        node = todo.pop()
        seen: dict[str, int] = {}
        for k, v in node.value:
            line = k.start_mark.line + 1
            if getattr(k, "value", None) in seen:
                return (f"{path}:{line}: {k.value} is set twice (first on line "
                        f"{seen[k.value]})")
            seen[getattr(k, "value", "")] = line
            if isinstance(v, yaml.MappingNode):
                todo.append(v)
    return None


def load_file(path: Path | str, files: Iterable[str] | None = None) -> dict[str, Any]:
    """Read an override file: a flat or grouped mapping of name -> value or {value: ...}.

    files: the packaged files (e.g. ("vehicle", "world")) whose declarations every name and
    value is checked against here. A ParamError says where, `FILE:LINE: reason` (every
    problem, one line): not YAML, no mapping, a name set twice, unknown (with the close
    declared names), of the wrong type or out of bounds."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ParamError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise ParamError(f"{path}:{line}: not a YAML text file (not UTF-8 text)") from None
    try:
        doc = _read_yaml(path, text)
    except ParamError as exc:
        if "expected a mapping" not in str(exc):
            raise
        raise ParamError(f"{path}:1: expected a mapping of NAME: value at the top level"
                         ) from None
    if (twice := _duplicate(path, text)) is not None:
        raise ParamError(twice)
    lines = _key_lines(text) or []
    flat: dict[str, Any] = {}
    where: dict[str, str] = {}
    errors: list[str] = []
    for i, (key, body) in enumerate(doc.items()):
        at = lines[i] if i < len(lines) else []
        if isinstance(body, dict) and "value" not in body:
            items = [(name, at[1 + j] if 1 + j < len(at) else None)
                     for j, name in enumerate(body)]  # a group
            values = list(body.values())
        else:
            items, values = [(key, at[0] if at else None)], [body]
        for (name, line), val in zip(items, values, strict=True):
            here = f"{path}:{line}" if line is not None else str(path)
            if isinstance(val, dict):
                if "value" not in val:
                    errors.append(f"{here}: {name}: give a number or {{value: number}}")
                    continue
                val = val["value"]
            if name in flat:
                raise ParamError(f"{here}: {name} is set twice (first at {where[name]})")
            flat[name], where[name] = val, here
    if files is not None:
        files = tuple(files)
        decls = {n: d for f in files for n, d in load(f).items()}
        for name, val in flat.items():
            d = decls.get(name)
            if d is None:
                elsewhere = _packaged_names().get(name)
                errors.append(f"{where[name]}: {name}: not a declared parameter of "
                              + " or ".join(f"params/{f}.yaml" for f in files)
                              + (f" (params/{elsewhere}.yaml declares it: not read here)"
                                 if elsewhere else did_you_mean(name, decls)))
                continue
            try:
                d.checked(val)
            except ParamError as exc:
                errors.append(f"{where[name]}: {exc}")
    if errors:
        raise ParamError("; ".join(errors))
    return flat


def apply_overrides(decls: dict[str, Declaration], values: dict[str, Any],
                    origin: str = "override") -> dict[str, Declaration]:
    """Return new declarations with `values` applied; raise ParamError naming every bad one."""
    errors = []
    out = dict(decls)
    for name, val in values.items():
        d = decls.get(name)
        if d is None:
            errors.append(f"{name}: not a declared parameter{did_you_mean(name, decls)}")
            continue
        try:
            out[name] = replace(d, value=d.checked(val), source=origin)
        except ParamError as exc:
            errors.append(str(exc))
    if errors:
        raise ParamError("; ".join(errors))
    return out
