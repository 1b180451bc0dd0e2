"""Vehicles as data: one file that the simulator and the autopilot both build from.

A vehicle file (YAML) sets values of the vehicle declarations of params/vehicle.yaml (by name,
as `name: value` or `name: {value, source, doc}`, grouped or flat), names rotor types and
gives the rotor table in motor order; `autopilot:` may set defaults of the autopilot's own
parameters (gains, cruise pitch), as PX4's airframe files do, which a user's --params still
override. A file may begin `base: NAME` (a shipped vehicle, or a .yaml path relative to the
file) and then change only what differs; a `rotors` table replaces the base's whole. A file
with neither `base` nor `rotors` sets values over the default vehicle (the naviator).

Rotor rows (motor order, 1 to 16 rows), in either form:
- `{x_m, y_m, z_m, spin}`: the hub in body FRD from the CG (z < 0 is above it);
- `{arm_deg, spin}` and optionally `layer`: an arm, the hub at arm_length_m along arm_deg (from
  body x towards body y), in the arm plane (arm_z_m) or, on a coaxial arm, column_gap_m / 2
  above it (layer: upper) or below it (layer: lower);
and optionally `type` (a rotor type; default `main`, the vehicle's declared rotor) and
`axis: [x, y, z]` (the thrust direction, body FRD; default [0, 0, -1], body up). `spin` is
`cw` or `ccw` seen from above (from the side the thrust points to).

Rotor types: `main` is the rotor the vehicle declarations describe (ROTOR_FIELDS); each entry
of `rotor_types:` names another, setting any of those fields and inheriting the rest from
`main`. A water thruster is a type like any other. `load` checks everything against the
declarations and raises VehicleError with `FILE:LINE: reason` (one line).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

import params

DIR = Path(__file__).parent
DEFAULT = "naviator"
MAX_ROTORS = 16
MAIN = "main"
# a rotor type's fields, each declared in params/vehicle.yaml (its unit and bounds)
ROTOR_FIELDS = ("k_t_m4", "k_q_m5", "rotor_inertia_kg_m2", "rotor_radius_m",
                "motor_ke_v_s_rad", "motor_resistance_ohm", "motor_current_max_a",
                "omega_max_air_rad_s", "omega_max_water_rad_s")
SPINS = {"ccw": -1.0, "cw": 1.0}  # spin_z: the rotor's spin about body z (FRD), CCW from above
_TOP = {"base", "doc", "rotor_types", "rotors", "autopilot"}
_ROW_XYZ = {"x_m", "y_m", "z_m"}
_ROW_ARM = {"arm_deg"}
_ROW_LAYER = {"layer"}
_ROW_ANY = {"spin", "type", "axis"}
_ENTRY = {"value", "unit", "source", "doc"}


class VehicleError(params.ParamError):
    """A vehicle file that cannot be flown as written: `FILE:LINE: reason`."""


@dataclass(frozen=True, slots=True)
class RotorType:
    """A kind of rotor: thrust T = k_t_m4 rho omega^2 (N), torque Q = k_q_m5 rho omega^2
    (N m), its inertia, radius, motor and ESC limits, and its speed limit in each medium."""

    name: str
    k_t_m4: float
    k_q_m5: float
    rotor_inertia_kg_m2: float
    rotor_radius_m: float
    motor_ke_v_s_rad: float
    motor_resistance_ohm: float
    motor_current_max_a: float
    omega_max_air_rad_s: float
    omega_max_water_rad_s: float

    @property
    def full_scale_rad_s(self) -> float:
        """The speed an actuator command of 1.0 means (HIL_ACTUATOR_CONTROLS): the larger of
        the two limits (the naviator's: its air limit, 773.1 rad/s)."""
        return max(self.omega_max_air_rad_s, self.omega_max_water_rad_s)


@dataclass(frozen=True, slots=True)
class Rotor:
    """One rotor of the table: its number (1-based, motor order), hub (body FRD, m, from the
    CG), thrust axis (unit, body FRD), spin_z (-1 CCW from above, +1 CW), type, and the layer
    on its arm ("upper"/"lower": given, or the highest and lowest of the rotors at one x, y;
    "" for a rotor alone on its arm)."""

    number: int
    pos_frd_m: tuple[float, float, float]
    axis_frd: tuple[float, float, float]
    spin_z: float
    type: RotorType
    layer: str = ""


@dataclass(frozen=True, slots=True)
class Vehicle:
    """A resolved vehicle: its declarations (with the file's values and sources), rotor types,
    rotor table, the autopilot defaults it sets, and the files it was read from (base first)."""

    name: str
    decls: dict[str, params.Declaration]
    rotor_types: dict[str, RotorType]
    rotors: tuple[Rotor, ...]
    autopilot: dict[str, Any] = field(default_factory=dict)
    files: tuple[str, ...] = ()
    doc: str = ""

    @property
    def values(self) -> dict[str, Any]:
        return {n: d.value for n, d in self.decls.items()}

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)


def names() -> list[str]:
    """The shipped vehicles."""
    return sorted(p.stem for p in DIR.glob("*.yaml"))


def path(name: str) -> Path:
    """The shipped vehicle file `name` (with or without .yaml)."""
    return DIR / (name if name.endswith(".yaml") else f"{name}.yaml")


def resolve(spec: str | Path | None) -> Path:
    """A --vehicle argument (a shipped name or a file) as a file; VehicleError if neither."""
    if spec is None:
        return path(DEFAULT)
    text = str(spec)
    if text in names():
        return path(text)
    p = Path(text)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise VehicleError(f"{text}: no such vehicle file")
        return p
    raise VehicleError(f"{text}: not a shipped vehicle ({', '.join(names())}) nor a file"
                       + params.did_you_mean(text, names()))


class _Lines:
    """Line numbers of a YAML document's keys and list rows, for error messages."""

    def __init__(self, text: str) -> None:
        try:
            self._root = yaml.compose(text)
        except yaml.YAMLError:
            self._root = None

    def of(self, *keys: str | int) -> int | None:
        node, line = self._root, None
        for k in keys:
            if isinstance(node, yaml.MappingNode):
                hit = next(((kn, vn) for kn, vn in node.value if kn.value == k), None)
                if hit is None:
                    return line
                line, node = hit[0].start_mark.line + 1, hit[1]
            elif isinstance(node, yaml.SequenceNode) and isinstance(k, int) \
                    and k < len(node.value):
                node = node.value[k]
                line = node.start_mark.line + 1
            else:
                return line
        return line


@dataclass
class _File:
    path: str
    doc: dict[str, Any]
    lines: _Lines

    def err(self, reason: str, *keys: str | int) -> VehicleError:
        line = self.lines.of(*keys) if keys else None
        return VehicleError(f"{self.path}{'' if line is None else f':{line}'}: {reason}")


def _read(p: Path) -> _File:
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise VehicleError(f"{p}: cannot read: {getattr(exc, 'strerror', None) or exc}") \
            from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise VehicleError(params.yaml_error(str(p), exc)) from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise VehicleError(f"{p}: expected a mapping at the top level")
    f = _File(str(p), doc, _Lines(text))
    for k in doc:
        if not isinstance(k, str):
            raise f.err(f"{k!r}: a field or declaration is named by text", k)
    return f


def _number(f: _File, what: str, value: Any, *keys: str | int) -> float:
    if isinstance(value, str):
        with contextlib.suppress(ValueError):
            value = float(value)
    if isinstance(value, bool) or not isinstance(value, int | float) \
            or not math.isfinite(value):
        raise f.err(f"{what}: {value!r} is not a finite number", *keys)
    return float(value)


def _set_values(f: _File, decls: dict[str, params.Declaration], body: Mapping[str, Any],
                keys: tuple[str, ...]) -> None:
    """Apply `name: value` / `name: {value, unit, source, doc}` entries to decls (in place)."""
    for name, entry in body.items():
        where = (*keys, name)
        if name not in decls:
            if isinstance(entry, dict) and not (set(entry) & _ENTRY):  # a group of entries
                _set_values(f, decls, entry, where)
                continue
            raise f.err(f"{name}: no such vehicle declaration"
                        + params.did_you_mean(name, decls), *where)
        d = decls[name]
        source, doc = "vehicle file", d.doc
        if isinstance(entry, dict):
            extra = set(entry) - _ENTRY
            if extra or "value" not in entry:
                raise f.err(f"{name}: an entry sets value (and optionally unit, source, doc)"
                            + (f", not {', '.join(sorted(map(str, extra)))}" if extra else ""),
                            *where)
            if "unit" in entry and str(entry["unit"]) != d.unit:
                raise f.err(f"{name}: unit {entry['unit']!r}, declared in {d.unit!r}", *where)
            source, doc = str(entry.get("source", source)), str(entry.get("doc", doc))
            entry = entry["value"]
        try:
            value = d.checked(entry)
        except params.ParamError as exc:
            raise f.err(str(exc), *where) from None
        decls[name] = params.Declaration(name, value, d.unit, d.min, d.max, source, doc,
                                         d.group)


def _types(f: _File, decls: dict[str, params.Declaration], body: Any,
           inherited: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """The file's rotor types (name -> the fields it sets), over the base's."""
    out = dict(inherited)
    if body is None:
        return out
    if not isinstance(body, dict):
        raise f.err("rotor_types: expected a mapping of type name -> fields", "rotor_types")
    for name, fields in body.items():
        where = ("rotor_types", name)
        if name == MAIN:
            raise f.err(f"rotor_types: {MAIN} is the declared rotor: set its fields as "
                        "declarations", *where)
        if not isinstance(fields, dict):
            raise f.err(f"rotor type {name}: expected a mapping of {', '.join(ROTOR_FIELDS)}",
                        *where)
        got: dict[str, Any] = {}
        for k, v in fields.items():
            if k == "doc":
                continue
            if k not in ROTOR_FIELDS:
                raise f.err(f"rotor type {name}: {k}: not a rotor field"
                            + params.did_you_mean(k, ROTOR_FIELDS), *where, k)
            if isinstance(v, dict):
                v = v.get("value")
            try:
                got[k] = decls[k].checked(v)
            except params.ParamError as exc:
                raise f.err(f"rotor type {name}: {exc}", *where, k) from None
        out[str(name)] = got
    return out


def _rows(f: _File, rows: Any, values: Mapping[str, Any], types: Mapping[str, RotorType]
          ) -> tuple[Rotor, ...]:
    if not isinstance(rows, list) or not rows:
        raise f.err("rotors: expected a list of rotor rows in motor order", "rotors")
    if len(rows) > MAX_ROTORS:
        raise f.err(f"rotors: {len(rows)} rows, at most {MAX_ROTORS} rotors", "rotors")
    out = []
    for k, row in enumerate(rows):
        where = ("rotors", k)
        label = f"rotor {k + 1}"
        if not isinstance(row, dict):
            raise f.err(f"{label}: expected a mapping such as {{x_m, y_m, z_m, spin}}", *where)
        keys = set(row)
        fields = _ROW_XYZ | _ROW_ARM | _ROW_LAYER | _ROW_ANY
        unknown = keys - fields
        if unknown:
            bad = sorted(map(str, unknown))[0]
            raise f.err(f"{label}: {bad}: not a rotor field"
                        + params.did_you_mean(bad, sorted(fields)), *where)
        arm = keys & (_ROW_ARM | _ROW_LAYER)
        if keys & _ROW_XYZ and arm:
            raise f.err(f"{label}: give its hub as x_m, y_m, z_m or as arm_deg (and layer), "
                        "not both", *where)
        if not (keys >= _ROW_XYZ or keys >= _ROW_ARM):
            raise f.err(f"{label}: its hub: x_m, y_m and z_m, or arm_deg (and layer)", *where)
        spin = row.get("spin")
        if not isinstance(spin, str) or spin not in SPINS:
            raise f.err(f"{label}: spin {spin!r}: cw or ccw (seen from above)", *where)
        tname = str(row.get("type", MAIN))
        if tname not in types:
            raise f.err(f"{label}: no rotor type {tname!r} (types: {', '.join(types)})"
                        + params.did_you_mean(tname, types), *where)
        layer = ""
        if keys >= _ROW_XYZ:
            pos = tuple(_number(f, f"{label}: {c}", row[c], *where) for c in
                        ("x_m", "y_m", "z_m"))
        else:
            layer = row.get("layer", "")
            if layer not in ("upper", "lower", ""):
                raise f.err(f"{label}: layer {layer!r}: upper or lower (or none: in the arm "
                            "plane)", *where)
            a = math.radians(_number(f, f"{label}: arm_deg", row["arm_deg"], *where))
            d, gap, arm_z = values["arm_length_m"], values["column_gap_m"], values["arm_z_m"]
            z = {"upper": arm_z - gap / 2, "lower": arm_z + gap / 2, "": arm_z}[layer]
            pos = (d * math.cos(a), d * math.sin(a), z)
        axis = (0.0, 0.0, -1.0)
        if "axis" in row:
            ax = row["axis"]
            if not isinstance(ax, list) or len(ax) != 3:
                raise f.err(f"{label}: axis: expected [x, y, z] (body FRD)", *where)
            v3 = [_number(f, f"{label}: axis", c, *where) for c in ax]
            norm = math.sqrt(sum(c * c for c in v3))
            if norm < 1e-9:
                raise f.err(f"{label}: axis: a zero vector has no direction", *where)
            axis = tuple(c / norm for c in v3)
        if max(abs(c) for c in pos) > 5.0:
            raise f.err(f"{label}: hub {pos} m: more than 5 m from the CG", *where)
        out.append(Rotor(k + 1, pos, axis, SPINS[spin], types[tname], layer))  # type: ignore[arg-type]
    for a in range(len(out)):
        for b in range(a):
            if math.dist(out[a].pos_frd_m, out[b].pos_frd_m) < 1e-6:
                raise f.err(f"rotor {a + 1}: its hub is rotor {b + 1}'s", "rotors", a)
    return tuple(_layered(out))


def _layered(rotors: list[Rotor]) -> list[Rotor]:
    """Rows given by position take their layer from the geometry: of the rotors on one arm
    (the same x, y), the highest is upper and the lowest lower; one alone has none."""
    arms: dict[tuple[float, float], list[int]] = {}
    for k, r in enumerate(rotors):
        arms.setdefault((round(r.pos_frd_m[0], 6), round(r.pos_frd_m[1], 6)), []).append(k)
    out = list(rotors)
    for ks in arms.values():
        if len(ks) < 2:
            continue
        zs = [rotors[k].pos_frd_m[2] for k in ks]
        for k in ks:
            if not rotors[k].layer:
                z = rotors[k].pos_frd_m[2]
                layer = "upper" if z == min(zs) else "lower" if z == max(zs) else ""
                out[k] = replace(rotors[k], layer=layer)
    return out


def _declared_elsewhere(key: str, body: Any) -> str | None:
    """Why a top-level key that another parameter file declares (a name or a group of
    params/world.yaml or params/autopilot.yaml) is not the vehicle's, or None."""
    hint = {"world": "give it in a --world file", "autopilot": "give it under autopilot:"}
    for name in ("world", "autopilot"):
        decls = params.load(name)
        if key in decls:
            return (f"{key}: not a declared parameter of params/vehicle.yaml "
                    f"(params/{name}.yaml declares it: {hint[name]})")
        if isinstance(body, dict) and key in {d.group for d in decls.values()}:
            return (f"{key}: a group of params/{name}.yaml ({', '.join(map(str, body))}), "
                    f"not of params/vehicle.yaml: {hint[name]}")
    return None


def _resolve(p: Path, seen: tuple[str, ...]) -> tuple[_File, dict[str, params.Declaration],
                                                      dict[str, dict[str, Any]], Any, _File,
                                                      dict[str, Any], tuple[str, ...]]:
    """The file over its bases: (this file, declarations, rotor types' fields, rotor rows,
    the file that gave them, autopilot defaults, the files read, base first)."""
    f = _read(p)
    unknown = set(map(str, f.doc)) - _TOP
    decls_known = params.load("vehicle")
    groups = {d.group for d in decls_known.values()}
    for k in sorted(unknown):
        if k not in decls_known and k not in groups:
            if (elsewhere := _declared_elsewhere(k, f.doc[k])) is not None:
                raise f.err(elsewhere, k)
            raise f.err(f"{k}: not a vehicle field nor declaration (fields: "
                        f"{', '.join(sorted(_TOP))})"
                        + params.did_you_mean(k, sorted(_TOP | set(decls_known) | groups)), k)
    if "base" not in f.doc and "rotors" not in f.doc and str(p.resolve()) != \
            str(path(DEFAULT).resolve()):
        f.doc = {"base": DEFAULT, **f.doc}  # a file of values only: over the default vehicle
    if "base" in f.doc:
        base = str(f.doc["base"])
        if base in names():
            bp = path(base)
        elif base.endswith((".yaml", ".yml")):
            bp = (p.parent / base)
        else:
            raise f.err(f"base {base!r}: not a shipped vehicle ({', '.join(names())})"
                        + params.did_you_mean(base, names()), "base")
        key = str(bp.resolve())
        if key in seen:
            raise f.err(f"base {base!r}: the bases loop back to it", "base")
        if not bp.is_file():
            raise f.err(f"base {base!r}: no such file", "base")
        _, decls, types, rows, rows_file, auto, files = _resolve(bp, (*seen, key))
    else:
        decls, types, rows, rows_file, auto, files = decls_known, {}, None, f, {}, ()
    decls = dict(decls)
    body = {k: v for k, v in f.doc.items() if k not in _TOP}
    _set_values(f, decls, body, ())
    types = _types(f, decls, f.doc.get("rotor_types"), types)
    if "rotors" in f.doc:
        rows, rows_file = f.doc["rotors"], f
    if "autopilot" in f.doc:
        a = f.doc["autopilot"]
        if not isinstance(a, dict):
            raise f.err("autopilot: expected a mapping of parameter: value", "autopilot")
        ap = params.load("autopilot")
        auto = dict(auto)
        for name, value in a.items():
            if name not in ap:
                raise f.err(f"autopilot: {name}: no such autopilot parameter"
                            + params.did_you_mean(name, ap), "autopilot", name)
            try:
                auto[name] = ap[name].checked(value)
            except params.ParamError as exc:
                raise f.err(f"autopilot: {exc}", "autopilot", name) from None
    return f, decls, types, rows, rows_file, auto, (*files, str(p))


def _overridden(decls: dict[str, params.Declaration], overrides: Mapping[str, Any],
                origin: str) -> dict[str, params.Declaration]:
    """decls with `overrides` (name: value) set, each checked against its declaration;
    VehicleError naming every bad one."""
    out, errors = dict(decls), []
    for name, value in overrides.items():
        d = decls.get(name)
        if d is None:
            errors.append(f"{name}: no such vehicle declaration"
                          + params.did_you_mean(name, decls))
            continue
        try:
            value = d.checked(value)
        except params.ParamError as exc:
            errors.append(str(exc))
            continue
        out[name] = params.Declaration(name, value, d.unit, d.min, d.max, origin, d.doc,
                                       d.group)
    if errors:
        raise VehicleError("; ".join(errors))
    return out


def load(spec: str | Path | None = None, overrides: Mapping[str, Any] | None = None,
         origin: str = "override") -> Vehicle:
    """The vehicle `spec` names (a shipped name or a file; None: the default), resolved over
    its bases and checked; VehicleError (`FILE:LINE: reason`) if it cannot be flown.

    `overrides` (declaration name: value, e.g. a sweep's draw) are set after the files' values
    and before the rotor types and rows are resolved: an arm row's hub follows arm_length_m,
    column_gap_m and arm_z_m, the `main` type's fields (and those a type inherits) k_t_m4,
    k_q_m5, ...; each is checked against its declaration, its source `origin`."""
    from vehicles.authority import check_authority  # the rank of the air effectiveness

    p = resolve(spec)
    f, decls, type_fields, rows, rows_file, auto, files = _resolve(p, (str(p.resolve()),))
    if overrides:
        decls = _overridden(decls, overrides, origin)
    values = {n: d.value for n, d in decls.items()}
    main = RotorType(MAIN, *(values[k] for k in ROTOR_FIELDS))
    types = {MAIN: main}
    for name, fields in type_fields.items():
        types[name] = RotorType(name, *(fields.get(k, values[k]) for k in ROTOR_FIELDS))
    if rows is None:
        raise f.err("rotors: no rotor table (give one, or base: a shipped vehicle)")
    rotors = _rows(rows_file, rows, values, types)
    name = p.stem
    v = Vehicle(name, decls, types, rotors, auto, files, str(f.doc.get("doc", "")))
    why = check_authority(v)
    if why:
        raise rows_file.err(why, "rotors")
    return v
