"""The HIL link's own vocabulary beside PX4's simulator messages: the DEBUG_FLOAT_ARRAY ids
and layouts the sim sends and the autopilot (or a test) reads, and the sim's identity.

For n rotors, in the vehicle file's motor order: ESC (array id 1): data[0:n] rotor speed
(rad/s), data[n:2n] motor current (A), data[2n] bus voltage (V), data[2n+1] bus current (A).
ROTOR_TRU (array id 2, ground truth): data[0:n] thrust (N), data[n:2n] wet fraction (0 air ..
1 water), data[2n:3n] hub depth (m). The component ids of the DVL and the acoustic fix.
"""

from __future__ import annotations

ESC_ARRAY_ID = 1
ESC_ARRAY_NAME = b"ESC"
TRUTH_ARRAY_ID = 2
TRUTH_ARRAY_NAME = b"ROTOR_TRU"
DEBUG_ARRAY_LEN = 58  # DEBUG_FLOAT_ARRAY's data field
SIM_SYSTEM_ID = 1
# The sim's underwater aids speak as their own components of that system, with the ids of
# MAVLink's common dialect: the DVL's ODOMETRY and DISTANCE_SENSOR come from
# MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY, the acoustic fix's GPS_INPUT from MAV_COMP_ID_GPS2 with
# gps_id 1 (HIL_GPS is the first GPS). Layouts: sim/hil.py.
DVL_COMPONENT_ID = 197
ACOUSTIC_COMPONENT_ID = 221
ACOUSTIC_GPS_ID = 1
DVL_FOM_MAX_M_S = 0.4  # quality = 100 (1 - min(fom, 0.4) / 0.4), as BlueOS's DVL driver maps it


def dvl_quality(fom_m_s: float) -> int:
    """A DVL report's quality, 1 (worst) to 100, from its figure of merit (m/s)."""
    return max(1, round(100.0 * (1.0 - min(fom_m_s, DVL_FOM_MAX_M_S) / DVL_FOM_MAX_M_S)))


def esc_layout(n: int) -> tuple[slice, slice, int, int]:
    """Where an ESC array holds (speeds, currents, bus voltage index, bus current index) for
    n rotors."""
    return slice(0, n), slice(n, 2 * n), 2 * n, 2 * n + 1


def esc_data(omega_rad_s, current_a, bus_v: float, bus_a: float) -> list[float]:
    """An ESC array's data, padded to the field's length."""
    data = [*omega_rad_s, *current_a, bus_v, bus_a]
    return data + [0.0] * (DEBUG_ARRAY_LEN - len(data))


def truth_data(thrust_n, wet, depth_m) -> list[float]:
    """A ROTOR_TRU array's data, padded to the field's length."""
    data = [*thrust_n, *wet, *depth_m]
    return data + [0.0] * (DEBUG_ARRAY_LEN - len(data))
