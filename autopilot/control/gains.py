"""Air and water gain sets, blended by immersion (a gain set per medium).

A gains dataclass is read twice from the parameters: once as declared (air) and once with the
"_W" variant of every name that has one (water). `blend` mixes them field by field; a
GainSchedule keeps the sets of several controllers and gives each its blend as the immersion
changes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import fields, replace
from typing import Any, Protocol, TypeVar

T = TypeVar("T")


def water_values(v: Mapping[str, Any]) -> dict[str, Any]:
    """The values with each NAME replaced by NAME_W where that is declared."""
    return {k: v.get(f"{k}_W", x) for k, x in v.items()}


def blend(air: T, water: T, f: float) -> T:
    """air at f = 0, water at f = 1, linear between (float fields only)."""
    f = min(1.0, max(0.0, f))
    mixed = {}
    for fl in fields(air):  # type: ignore[arg-type]
        a, w = getattr(air, fl.name), getattr(water, fl.name)
        if isinstance(a, float) and a != w:
            mixed[fl.name] = a + f * (w - a)
    return replace(air, **mixed)  # type: ignore[type-var]


class Tunable(Protocol):
    def set_gains(self, gains: Any) -> None: ...


class GainSchedule:
    """Each controller's (air, water) gains (of its gains class), blended by the hull column's
    immersion: 0 in air, 1 under water. A controller is given a new blend when the immersion
    has moved by over 2 % or reached 0 or 1; it starts on its air gains."""

    def __init__(self, v: Mapping[str, Any], controllers: Sequence[tuple[Tunable, Any]]) -> None:
        self._controllers = controllers
        self.retune(v)
        self.immersion = 0.0

    def retune(self, v: Mapping[str, Any]) -> None:
        """The sets made again from the values; given to the controllers on the next update."""
        w = water_values(v)
        self.sets = [(cls.from_values(v), cls.from_values(w)) for _, cls in self._controllers]
        self.immersion = -1.0

    def update(self, immersed: float) -> None:
        if abs(immersed - self.immersion) > 0.02 or (immersed in (0.0, 1.0)
                                                      and immersed != self.immersion):
            self.immersion = immersed
            for (ctl, _), (air, water) in zip(self._controllers, self.sets, strict=True):
                ctl.set_gains(blend(air, water, immersed))
