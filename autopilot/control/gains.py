"""Air and water gain sets, blended by immersion (a gain set per medium).

A gains dataclass is read twice from the parameters: once as declared (air) and once with the
"_W" variant of every name that has one (water). `blend` mixes them field by field.
"""

from __future__ import annotations

from dataclasses import fields, replace
from typing import Any, TypeVar

T = TypeVar("T")


def water_values(v: dict[str, Any]) -> dict[str, Any]:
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
