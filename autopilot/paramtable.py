"""The parameters a ground station sees and sets: params/autopilot.yaml's declarations (names
of at most 16 characters), in declaration order. Pure: a set is checked against the declared
type and bounds and either taken whole or refused with the reason, the value unchanged.
"""

from __future__ import annotations

import math
from dataclasses import replace

import params


class ParamTable:
    def __init__(self, decls: dict[str, params.Declaration]) -> None:
        self.decls = dict(decls)
        self.names = list(decls)  # the index order of PARAM_VALUE

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def value(self, name: str) -> float:
        return float(self.decls[name].value)

    def set(self, name: str, value: float) -> tuple[bool, str]:
        """(accepted, reason if refused). An int parameter takes a whole number only."""
        d = self.decls.get(name)
        if d is None:
            return False, f"{name}: no such parameter"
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
        self.decls[name] = replace(d, value=checked, source="set")
        return True, ""

    def changed(self) -> dict[str, float | int]:
        """The values set from a ground station, now or in an earlier run (what a state dir
        keeps; a --params file's stay in the file)."""
        return {n: d.value for n, d in self.decls.items() if d.source == "set"}
