"""The parameters: one table of every value the autopilot reads (the vehicle's, the site's and
its own, as declared in params/), and the only way to change one.

`values` is read by everyone (a read-only mapping: the hot path's lookups stay mapping lookups).
Only `set` changes a value: a ground station's names (params/autopilot.yaml's, at most 16
characters, in declaration order: PARAM_VALUE's index) are checked against the declared type and
bounds and either taken whole or refused with the reason, the value unchanged. What is made of
values (a gains or limits dataclass) is made again after a set, never per tick: `subscribe`
tells a callback at once, and a `Derived` makes its value again on the first read after a set
(otherwise a read costs one integer comparison). Pure.

The vehicle (vehicles.load: a shipped name or a file) gives the values of the vehicle
declarations and may set defaults of the autopilot's own (its `autopilot:` block, as a PX4
airframe file does); a --params or --world file's values go over those, and a state dir's sets
over everything. The table keeps the vehicle (`vehicle`: its rotor table is the geometry's)
and serves its rotor count as the read-only CA_ROTOR_COUNT (PX4's name), after the
autopilot's own names, so a ground station can count the rotors.

Under the px4 identity (MAV_IDENTITY 1 when the table is made: `identity`, fixed for the run)
it serves PX4's names after those (params/px4.yaml): aliases, each another name for one of
ours (a set of either sets that one value, with its bounds; a read-only alias, or one of a
vehicle or world value, is seen only), and read-only names of PX4's own, some made of ours at
each read (DERIVED). Under generic none of them is served: the list ground stations get stays
ours alone, and a generic autopilot's ground station (QGroundControl's base plugin, MAVProxy's
ArduPilot-minded modules) reads none of them.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import replace
from types import MappingProxyType
from typing import Any, Generic, TypeVar

import params
import vehicles
from hauv import modes

FILES = ("vehicle", "world", "autopilot")  # declared in params/; the last is a GCS's to set
SET = "set"  # the source of a value set from a ground station, now or in an earlier run
ROTOR_COUNT = "CA_ROTOR_COUNT"  # read-only: the vehicle's rotors
READ_ONLY = frozenset({ROTOR_COUNT})
IDENTITY = "MAV_IDENTITY"  # which names are served, and how the vehicle presents itself
PX4_FILE = "px4"  # PX4's names, served under the px4 identity

T = TypeVar("T")


class ParamTable:
    """Every value in force, its declaration, and which were set from a ground station."""

    def __init__(self, decls: Mapping[str, params.Declaration],
                 settable: Iterable[str] | None = None,
                 vehicle: vehicles.Vehicle | None = None,
                 aliases: Mapping[str, params.Alias] | None = None,
                 read_only: Iterable[str] = ()) -> None:
        """settable: the names a ground station sees and sets (default: all of decls; of
        them READ_ONLY's and read_only's are seen only); vehicle: the one the values are of
        (default: the default vehicle); aliases: other names for declared ones, seen and set
        as those (a read-only one, or one of a name not settable, seen only)."""
        self.vehicle = vehicle if vehicle is not None else default_vehicle()
        self._decls = dict(decls)
        self._values: dict[str, float | int] = {n: d.value for n, d in decls.items()}
        self.values: Mapping[str, Any] = MappingProxyType(self._values)
        self._aliases = dict(aliases or {})
        self.names = list(decls if settable is None else settable)  # PARAM_VALUE's order
        self._index = {n: i for i, n in enumerate(self.names)}
        self._set = {n for n in self.names
                     if n not in self._aliases and self._decls[n].source == SET}
        self._read_only = READ_ONLY | frozenset(read_only)
        # fixed for the table's life, as the names it serves
        self.identity = modes.identity(self._values.get(IDENTITY, 0))
        self.decls: Mapping[str, params.Declaration] = _InForce(self)
        self.version = 0  # counts the sets taken
        self._subscribers: list[Callable[[str], None]] = []
        # each asked (name, the values with the new one) before a set is taken: a reason refuses it
        self._checks: list[Callable[[str, Mapping[str, Any]], str | None]] = []

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self._index[name]

    def value(self, name: str) -> float:
        return float(self._in_force(name))

    def _in_force(self, name: str) -> float | int:
        a = self._aliases.get(name)
        if a is not None:
            return self._values[a.target]
        made = DERIVED.get(name)
        return self._values[name] if made is None else made(self._values)

    def declaration(self, name: str) -> params.Declaration:
        """The declaration of a ground station's parameter, with the value in force (an
        alias's: its target's, under its own name)."""
        a = self._aliases.get(name)
        if a is not None:
            d = self.declaration(a.target) if a.target in self._index else self._decls[a.target]
            seen = "" if self._alias_settable(a) else " Read-only here."
            return replace(d, name=name, value=self._values[a.target],
                           doc=f"{a.target} under PX4's name: {d.doc}.{seen}", group=PX4_FILE)
        d = self._decls[name]
        return replace(d, value=self._in_force(name), source=SET if name in self._set
                       else d.source)

    def sharing(self, name: str) -> list[str]:
        """The other served names of name's value (its target and the target's aliases, or
        its aliases): what a set of name changes too. Empty under generic."""
        if not self._aliases:
            return []
        a = self._aliases.get(name)
        target = a.target if a is not None else name
        out = [n for n, x in self._aliases.items() if x.target == target]
        if target in self._index:
            out.append(target)
        return [n for n in out if n != name]

    def _alias_settable(self, a: params.Alias) -> bool:
        return a.settable and a.target in self._index and a.target not in self._read_only

    def set(self, name: str, value: float) -> tuple[bool, str]:
        """(accepted, reason if refused). An int parameter takes a whole number only. Taken,
        it is in force for every reader at once and each subscriber is told."""
        if name not in self._index:
            return False, f"{name}: no such parameter"
        a = self._aliases.get(name)
        if a is not None:
            if not self._alias_settable(a):
                return False, f"{name}: read-only ({a.target} under PX4's name)"
            ok, why = self.set(a.target, value)
            return ok, why if ok else f"{name} ({a.target}){why.removeprefix(a.target)}"
        d = self._decls[name]
        if name in self._read_only:
            return False, f"{name}: read-only ({d.doc})"
        if not math.isfinite(value):
            return False, f"{name}: not a finite number"
        if d.is_int:
            if value != round(value):
                return False, f"{name}: a whole number is needed"
            value = int(round(value))
        try:
            checked = d.checked(value)
        except params.ParamError as exc:
            return False, str(exc)
        if self._checks:
            trial = {**self._values, name: checked}
            for check in self._checks:
                why = check(name, trial)
                if why:
                    return False, why
        self._values[name] = checked
        self._set.add(name)
        self.version += 1
        for fn in list(self._subscribers):
            fn(name)
        return True, ""

    def add_check(self, fn: Callable[[str, Mapping[str, Any]], str | None]) -> None:
        """Ask fn(name, the values as they would be) before each set is taken; a reason it
        returns refuses the set, the value in force kept (a check across parameters)."""
        self._checks.append(fn)

    def subscribe(self, fn: Callable[[str], None]) -> None:
        """Tell fn the name of each value set, once it is in force."""
        self._subscribers.append(fn)

    def derived(self, build: Callable[[Mapping[str, Any]], T]) -> Derived[T]:
        """build(values), made again on the first read after a set."""
        return Derived(self, build)

    def changed(self) -> dict[str, float | int]:
        """The values set from a ground station, now or in an earlier run (what a state dir
        keeps; a --params file's stay in the file)."""
        return {n: self._values[n] for n in self.names if n in self._set}


class Derived(Generic[T]):
    """A value made of parameters; calling it gives the one for the values in force."""

    __slots__ = ("_build", "_table", "_value", "_version")

    def __init__(self, table: ParamTable, build: Callable[[Mapping[str, Any]], T]) -> None:
        self._table, self._build = table, build
        self._version = table.version
        self._value = build(table.values)

    def __call__(self) -> T:
        table = self._table
        if self._version != table.version:
            self._version = table.version
            self._value = self._build(table.values)
        return self._value


class _InForce(Mapping[str, params.Declaration]):
    """A ground station's declarations, each with its value in force (ParamTable.decls)."""

    def __init__(self, table: ParamTable) -> None:
        self._table = table

    def __getitem__(self, name: str) -> params.Declaration:
        if name not in self._table._index:
            raise KeyError(name)
        return self._table.declaration(name)

    def __contains__(self, name: object) -> bool:
        return name in self._table._index

    def __iter__(self) -> Iterator[str]:
        return iter(self._table.names)

    def __len__(self) -> int:
        return len(self._table.names)


@functools.cache
def _declared() -> tuple[Mapping[str, params.Declaration], tuple[str, ...]]:
    """The declarations of FILES, and the autopilot's names: read once (YAML is slow)."""
    decls: dict[str, params.Declaration] = {}
    for name in FILES:
        decls.update(params.load(name))
    return MappingProxyType(decls), tuple(params.load(FILES[-1]))


@functools.cache
def _px4() -> tuple[Mapping[str, params.Declaration], Mapping[str, params.Alias]]:
    """PX4's names (params/px4.yaml): its read-only declarations and its aliases, each
    alias's target checked to be declared (ParamError otherwise)."""
    declared, _ = _declared()
    own, aliases = params.load(PX4_FILE), params.load_aliases(PX4_FILE)
    for a in aliases.values():
        if a.target not in declared:
            raise params.ParamError(f"params/{PX4_FILE}.yaml: {a.name} stands for "
                                    f"{a.target}, which is not declared")
    if clash := (set(own) | set(aliases)) & (set(declared) | {ROTOR_COUNT}):
        raise params.ParamError(f"params/{PX4_FILE}.yaml: {', '.join(sorted(clash))} "
                                "already declared")
    return MappingProxyType(own), MappingProxyType(aliases)


def _ocv_cell_v() -> list[float]:
    return [float(x) for x in params.load_table("vehicle", "battery_ocv_cell_v")]


def _nav_dll_act(v: Mapping[str, Any]) -> int:
    """PX4's NAV_DLL_ACT of FS_GCS_ENABLE and FS_GCS_ACTION (0 off, 2 Return, 3 Land)."""
    return {1: 2, 2: 3}.get(v["FS_GCS_ACTION"], 0) if v["FS_GCS_ENABLE"] else 0


def _com_low_bat_act(v: Mapping[str, Any]) -> int:
    """PX4's COM_LOW_BAT_ACT of BATT_FS_LOW_ACT and BATT_FS_CRT_ACT: 3 (Return, then Land)
    where the low level returns, 2 (Land) where a level lands, else 0 (warning)."""
    low, crt = v["BATT_FS_LOW_ACT"], v["BATT_FS_CRT_ACT"]
    return 3 if low == 1 else 2 if 2 in (low, crt) else 0


# PX4's read-only names made of ours at each read
DERIVED: dict[str, Callable[[Mapping[str, Any]], float | int]] = {
    "NAV_DLL_ACT": _nav_dll_act,
    "COM_LOW_BAT_ACT": _com_low_bat_act,
    "BAT1_V_CHARGED": lambda _v: _ocv_cell_v()[-1],
    "BAT1_V_EMPTY": lambda _v: _ocv_cell_v()[0],
}


@functools.cache
def default_vehicle() -> vehicles.Vehicle:
    """The default vehicle (vehicles.DEFAULT), read once."""
    return vehicles.load()


def rotor_count(vehicle: vehicles.Vehicle) -> params.Declaration:
    """CA_ROTOR_COUNT's declaration for the vehicle."""
    return params.Declaration(
        ROTOR_COUNT, vehicle.n_rotors, "1", 1, vehicles.MAX_ROTORS, f"vehicle {vehicle.name}",
        "rotors in the vehicle file's table, motor order (set by the vehicle: --vehicle)",
        "allocation")


def load_vehicle(spec: str | None, overrides: Mapping[str, Any] | None = None
                 ) -> vehicles.Vehicle:
    """The vehicle `spec` names (vehicles.load) with the vehicle declarations among a --world
    or --params file's overrides set over its file's values before its rotors are placed, as
    hauv-sim places them (an arm row's hub follows arm_length_m)."""
    declared = params.load("vehicle")
    return vehicles.load(spec, overrides={n: x for n, x in (overrides or {}).items()
                                          if n in declared})


def load(overrides: Mapping[str, Any] | None = None,
         saved: Mapping[str, Any] | None = None,
         vehicle: vehicles.Vehicle | None = None) -> ParamTable:
    """The declarations of FILES with the vehicle's values (default: the default vehicle's)
    and its autopilot defaults, a --params or --world file's overrides (any declared name) over
    them and a state dir's saved sets (the autopilot's names only) over all; ParamError names
    every bad one."""
    declared, mine = _declared()
    if vehicle is None:
        vehicle = default_vehicle()
    decls = {**declared, **vehicle.decls}
    if vehicle.autopilot:
        decls = params.apply_overrides(decls, dict(vehicle.autopilot),
                                       origin=f"vehicle {vehicle.name}")
    decls = params.apply_overrides(decls, dict(overrides or {}), origin="file")
    kept = params.apply_overrides({n: decls[n] for n in mine}, dict(saved or {}), origin=SET)
    table = {**decls, **kept, ROTOR_COUNT: rotor_count(vehicle)}
    names: tuple[str, ...] = (*mine, ROTOR_COUNT)
    if modes.identity(table[IDENTITY].value) != modes.PX4:
        return ParamTable(table, settable=names, vehicle=vehicle)
    own, aliases = _px4()
    return ParamTable({**table, **own}, settable=(*names, *aliases, *own), vehicle=vehicle,
                      aliases=aliases, read_only=own)


def as_table(values: ParamTable | Mapping[str, Any]) -> ParamTable:
    """A table as given, or one made of plain values (those unlike the declarations become
    overrides; the default vehicle's rotors)."""
    if isinstance(values, ParamTable):
        return values
    declared = _declared()[0]
    px4 = params.load(PX4_FILE)  # a px4 table's values carry PX4's own names: not overrides
    return load({n: x for n, x in values.items() if n not in READ_ONLY and n not in px4 and (
        n not in declared or declared[n].value != x)})
