"""A LiPo pack: open-circuit voltage by state of charge, internal resistance, coulomb counting."""

from __future__ import annotations

from typing import Any


def ocv_cell_v(soc: float, table: tuple[float, ...], empty_slope_v: float = 10.0) -> float:
    """Open-circuit cell voltage (V) at state of charge soc, interpolating `table` (volts at
    evenly spaced states of charge from 0 to 1). Past empty (soc < 0) it collapses steeply."""
    if soc < 0.0:
        return max(0.0, table[0] + empty_slope_v * soc)
    n = len(table) - 1
    x = min(max(soc, 0.0), 1.0) * n
    k = min(int(x), n - 1)
    return table[k] + (x - k) * (table[k + 1] - table[k])


class Battery:
    """Terminal voltage = cells * OCV(soc) - R * current; soc falls by current * dt / capacity.

    soc goes below 0 when the pack is drawn past empty; the voltage then collapses.
    """

    def __init__(self, p: dict[str, Any], ocv_cell_v_table: tuple[float, ...]) -> None:
        self.ocv_table = ocv_cell_v_table
        self.empty_slope_v = p["battery_empty_slope_v"]
        self.cells = int(p["battery_cells"])
        self.capacity_as = p["battery_capacity_mah"] * 3.6
        self.resistance_ohm = p["battery_resistance_ohm"]
        self.avionics_a = p["avionics_current_a"]
        self.soc = p["battery_soc_initial"]
        self.current_a = self.avionics_a
        self.consumed_mah = 0.0
        self.energy_j = 0.0
        self.voltage_v = self.open_circuit_v() - self.resistance_ohm * self.current_a

    def open_circuit_v(self) -> float:
        return self.cells * ocv_cell_v(self.soc, self.ocv_table, self.empty_slope_v)

    def step(self, load_a: float, dt: float) -> float:
        """Draw load_a (A, motors; negative charges) plus avionics for dt s; return volts."""
        i = load_a + self.avionics_a
        self.current_a = i
        # max(-1, min(1, x)) and then open_circuit_v, written out: the same comparisons
        soc = self.soc - i * dt / self.capacity_as
        soc = soc if soc < 1.0 else 1.0
        soc = self.soc = soc if soc > -1.0 else -1.0
        self.consumed_mah += i * dt / 3.6
        table = self.ocv_table
        if soc < 0.0:
            ocv = table[0] + self.empty_slope_v * soc
            ocv = ocv if ocv > 0.0 else 0.0
        else:
            top = len(table) - 1
            x = (1.0 if soc > 1.0 else soc) * top  # max(soc, 0) is soc here
            k = int(x)
            k = top - 1 if top - 1 < k else k
            ocv = table[k] + (x - k) * (table[k + 1] - table[k])
        v = self.cells * ocv - self.resistance_ohm * i
        v = self.voltage_v = v if v > 0.0 else 0.0
        self.energy_j += v * i * dt
        return v
