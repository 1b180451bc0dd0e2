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

FILES = ("vehicle", "world", "autopilot")  # declared in params/; the last is a GCS's to set
SET = "set"  # the source of a value set from a ground station, now or in an earlier run
ROTOR_COUNT = "CA_ROTOR_COUNT"  # read-only: the vehicle's rotors
READ_ONLY = frozenset({ROTOR_COUNT})

T = TypeVar("T")


class ParamTable:
    """Every value in force, its declaration, and which were set from a ground station."""

    def __init__(self, decls: Mapping[str, params.Declaration],
                 settable: Iterable[str] | None = None,
                 vehicle: vehicles.Vehicle | None = None) -> None:
        """settable: the names a ground station sees and sets (default: all of decls; of
        them READ_ONLY's are seen only); vehicle: the one the values are of (default: the
        default vehicle)."""
        self.vehicle = vehicle if vehicle is not None else default_vehicle()
        self._decls = dict(decls)
        self._values: dict[str, float | int] = {n: d.value for n, d in decls.items()}
        self.values: Mapping[str, Any] = MappingProxyType(self._values)
        self.names = list(decls if settable is None else settable)  # PARAM_VALUE's order
        self._index = {n: i for i, n in enumerate(self.names)}
        self._set = {n for n in self.names if self._decls[n].source == SET}
        self.decls: Mapping[str, params.Declaration] = _InForce(self)
        self.version = 0  # counts the sets taken
        self._subscribers: list[Callable[[str], None]] = []

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self._index[name]

    def value(self, name: str) -> float:
        return float(self._values[name])

    def declaration(self, name: str) -> params.Declaration:
        """The declaration of a ground station's parameter, with the value in force."""
        d = self._decls[name]
        return replace(d, value=self._values[name], source=SET if name in self._set
                       else d.source)

    def set(self, name: str, value: float) -> tuple[bool, str]:
        """(accepted, reason if refused). An int parameter takes a whole number only. Taken,
        it is in force for every reader at once and each subscriber is told."""
        if name not in self._index:
            return False, f"{name}: no such parameter"
        d = self._decls[name]
        if name in READ_ONLY:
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
        self._values[name] = checked
        self._set.add(name)
        self.version += 1
        for fn in list(self._subscribers):
            fn(name)
        return True, ""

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
    return ParamTable({**decls, **kept, ROTOR_COUNT: rotor_count(vehicle)},
                      settable=(*mine, ROTOR_COUNT), vehicle=vehicle)


def as_table(values: ParamTable | Mapping[str, Any]) -> ParamTable:
    """A table as given, or one made of plain values (those unlike the declarations become
    overrides; the default vehicle's rotors)."""
    if isinstance(values, ParamTable):
        return values
    declared = _declared()[0]
    return load({n: x for n, x in values.items() if n not in READ_ONLY and (
        n not in declared or declared[n].value != x)})
