"""Parameter declarations: the one place every constant is declared (value, unit, bounds, source).

`load("vehicle")` reads the packaged params/vehicle.yaml; `apply_overrides` checks a user file
(name: value, or name: {value: ...}) against those declarations. Unknown names and values out of
bounds are refused with a ParamError that names them; nothing is half-applied.
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

__all__ = ["Declaration", "ParamError", "apply_overrides", "load", "load_file", "load_table"]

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


def _parse(path: str, doc: dict[str, Any]) -> tuple[dict[str, Declaration], dict[str, list]]:
    decls: dict[str, Declaration] = {}
    tables: dict[str, list] = {}
    for group, body in doc.items():
        if isinstance(body, list):
            tables[group] = body
            continue
        if not isinstance(body, dict):
            raise ParamError(f"{path}: group {group!r} must be a mapping or a table")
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
    return decls, tables


@functools.cache
def _packaged(name: str) -> tuple[dict[str, Declaration], dict[str, list]]:
    """A packaged file, read and checked once per process (the files do not change)."""
    text = resources.files(__name__).joinpath(f"{name}.yaml").read_text(encoding="utf-8")
    return _parse(f"params/{name}.yaml", _read_yaml(name, text))


def load(name: str) -> dict[str, Declaration]:
    """Declarations of a packaged file, e.g. load("vehicle") -> params/vehicle.yaml."""
    return dict(_packaged(name)[0])  # the Declarations are frozen; the mapping is the caller's


def load_table(name: str, table: str) -> list[dict[str, Any]]:
    """A table (list of rows) of a packaged file, e.g. load_table("vehicle", "rotors")."""
    return copy.deepcopy(_packaged(name)[1][table])


def load_file(path: Path | str) -> dict[str, Any]:
    """Read an override file: a flat or grouped mapping of name -> value or {value: ...}."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ParamError(f"{path}: cannot read: {exc.strerror}") from None
    doc = _read_yaml(path, text)
    flat: dict[str, Any] = {}
    for key, body in doc.items():
        if isinstance(body, dict) and "value" not in body:
            items = body.items()  # a group
        else:
            items = [(key, body)]
        for name, val in items:
            if isinstance(val, dict):
                if "value" not in val:
                    raise ParamError(f"{path}: {name}: give a number or {{value: number}}")
                val = val["value"]
            if name in flat:
                raise ParamError(f"{path}: {name} is set twice")
            flat[name] = val
    return flat


def apply_overrides(decls: dict[str, Declaration], values: dict[str, Any],
                    origin: str = "override") -> dict[str, Declaration]:
    """Return new declarations with `values` applied; raise ParamError naming every bad one."""
    errors = []
    out = dict(decls)
    for name, val in values.items():
        d = decls.get(name)
        if d is None:
            errors.append(f"{name}: not a declared parameter")
            continue
        try:
            out[name] = replace(d, value=d.checked(val), source=origin)
        except ParamError as exc:
            errors.append(str(exc))
    if errors:
        raise ParamError("; ".join(errors))
    return out
