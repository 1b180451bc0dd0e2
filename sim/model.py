"""The vehicle and world as the physics uses them: constants derived once from a vehicle file
(vehicles/: its declarations and rotor table) and params/world.yaml.

Body frame FRD with origin at the centre of gravity; world NED with origin at home on the
water surface (down positive, so depth_m = d). Everything here is plain floats and tuples so the
hot path reads attributes, never dicts: each rotor's constants (thrust axis, K_T, K_Q, inertia,
full scale, wetting band) are tuples in motor order, built once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import params
import vehicles
from vehicles import RotorType

UP = (0.0, 0.0, -1.0)  # body up (FRD): the thrust axis of a rotor whose row gives none


@dataclass(frozen=True, slots=True)
class Rotor:
    """One rotor: its index (0-based, motor order as the wire counts), hub position in body FRD
    (m), spin sign, layer, thrust axis (unit, body FRD) and type (vehicles.RotorType).

    spin_z is -1 for a rotor turning counter-clockwise seen from the side its thrust points to
    (for the default axis, from above: its angular velocity points up, -z in FRD) and +1 for
    clockwise; its angular velocity is -spin_z times the axis. upper: its layer is upper (the
    higher rotor of an arm that has two: vehicles.Rotor.layer).
    """

    index: int
    pos_frd_m: tuple[float, float, float]
    spin_z: float
    upper: bool
    axis_frd: tuple[float, float, float]
    type: RotorType


@dataclass(frozen=True, slots=True)
class Model:
    """Derived constants of vehicle and world (SI units; FRD body, NED world)."""

    # rigid body
    mass_kg: float
    ixx_kg_m2: float
    iyy_kg_m2: float
    izz_kg_m2: float
    g_m_s2: float
    rho_air_kg_m3: float
    rho_water_kg_m3: float
    # rotors, motor order; the scalars are the declared rotor's (the `main` type: reports and
    # the tests of the default vehicle), the physics reads each rotor's own in the tuples
    rotors: tuple[Rotor, ...]
    k_t_m4: float
    k_q_m5: float
    omega_max_air_rad_s: float
    omega_max_water_rad_s: float
    rotor_inertia_kg_m2: float
    rotor_axis_frd: tuple[tuple[float, float, float], ...]
    rotor_k_t_m4: tuple[float, ...]
    rotor_k_q_m5: tuple[float, ...]
    rotor_inertias_kg_m2: tuple[float, ...]
    rotor_omega_max_air_rad_s: tuple[float, ...]
    rotor_omega_max_water_rad_s: tuple[float, ...]
    rotor_full_scale_rad_s: tuple[float, ...]  # the speed a command of 1.0 means
    # half-width of each rotor's wetting band: surface_band_m, the declared rotor's, scaled
    # by the rotor's radius over the declared one's
    rotor_band_m: tuple[float, ...]
    upright: bool  # every thrust axis is body up: the physics' sums along body z alone
    # hull: buoyancy elements (body FRD position, volume, vertical half-extent)
    displaced_volume_m3: float
    elem_x_m: tuple[float, ...]
    elem_y_m: tuple[float, ...]
    elem_z_m: tuple[float, ...]
    elem_vol_m3: tuple[float, ...]
    elem_half_m: tuple[float, ...]
    cb_frd_m: tuple[float, float, float]
    # hydrodynamics
    cd_area_m2: float
    added_mass_kg: tuple[float, float, float]
    added_inertia: float
    ang_damp_air_nms: float
    ang_damp_water_nms: float
    ang_drag_water_m5: float
    surface_band_m: float
    ventilation_loss: float
    ventilation_unsteady: float
    ventilation_hz: float
    # contact
    contact_pts_frd_m: tuple[tuple[float, float, float], ...]
    contact_stiffness_n_m: float
    contact_damping_n_s_m: float
    contact_friction: float
    contact_slip_m_s: float
    floor_depth_m: float
    pad_half_m: float
    pad_thickness_m: float
    # how far from the CG anything that meets the surface, deck or floor can reach (m)
    reach_m: float
    # bounds for "every rotor and hull element is clear of the surface band": a point's depth
    # is d + r22 z + (r20 x + r21 y) with z in [wet_zmin_m, wet_zmax_m], |(x, y)| <= wet_r_m,
    # and its band at most wet_margin_m either way
    wet_zmin_m: float
    wet_zmax_m: float
    wet_r_m: float
    wet_margin_m: float


def smoothstep(x: float) -> float:
    """C1 ramp: 0 for x <= 0, 1 for x >= 1, 3x^2 - 2x^3 between."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def displaced_volume_m3(mass_kg: float, g_m_s2: float, g_water_m_s2: float,
                        rho_water_kg_m3: float) -> float:
    """Hull volume implied by Table I: buoyancy = m (g_air - g_water)."""
    return mass_kg * (g_m_s2 - g_water_m_s2) / (rho_water_kg_m3 * g_m_s2)


def _arms(rotors: tuple[Rotor, ...]) -> list[tuple[float, float, list[float]]]:
    """Each distinct hub (x, y), sorted, with the z of the rotors there."""
    zs: dict[tuple[float, float], list[float]] = {}
    for r in rotors:
        x, y, z = r.pos_frd_m
        zs.setdefault((x, y), []).append(z)
    return [(x, y, zs[(x, y)]) for x, y in sorted(zs)]


def _hull_elements(p: dict[str, Any], rotors: tuple[Rotor, ...], volume_m3: float
                   ) -> list[tuple[float, float, float, float, float]]:
    """Column slices, arm tubes and motor pods as (x, y, z, volume, half-extent) elements.

    An arm tube runs in the arm plane (arm_z_m) from the column to each distinct hub (x, y),
    its length that hub's distance from the column; a motor pod at each hub spans the z of
    the rotors there (a coaxial arm's: column_gap_m about arm_z_m), at least a pod diameter,
    as two elements. Volumes are scaled so they sum to the Table I displaced volume: the
    shapes set only how buoyancy is distributed, not how much there is. Each element's
    immersed fraction is a smooth ramp over its vertical half-extent (at least
    hull_meniscus_m).
    """
    min_half = p["hull_meniscus_m"]
    r_col = p["hull_column_radius_m"]
    top, bottom = p["hull_column_top_m"], p["hull_column_bottom_m"]
    n = p["hull_column_slices"]
    elems = []
    length = bottom - top
    for k in range(n):
        z = top + (k + 0.5) * length / n
        half = math.hypot(length / (2 * n), r_col)
        elems.append((0.0, 0.0, z, math.pi * r_col**2 * length / n, max(half, min_half)))
    r_arm, arm_z = p["hull_arm_radius_m"], p["arm_z_m"]
    arms = _arms(rotors)
    for x, y, _ in arms:
        d = math.hypot(x, y)
        arm_len = d - r_col
        if arm_len <= 0.0:  # a hub within the column: no arm
            continue
        for frac in (0.25, 0.75):
            s = (r_col + frac * arm_len) / d
            elems.append((x * s, y * s, arm_z, math.pi * r_arm**2 * arm_len / 2,
                          max(r_arm, min_half)))
    r_pod, gap = p["hull_pod_radius_m"], p["column_gap_m"]
    for x, y, zs in arms:
        lo, hi = min(zs), max(zs)
        if (lo, hi) == (arm_z - gap / 2, arm_z + gap / 2):  # a coaxial arm: the column gap
            mid, span = arm_z, gap
        else:
            mid, span = (lo + hi) / 2, max(hi - lo, 2 * r_pod)
        for dz in (-span / 4, span / 4):
            elems.append((x, y, mid + dz, math.pi * r_pod**2 * span / 2,
                          max(math.hypot(span / 4, r_pod), min_half)))
    total = sum(e[3] for e in elems)
    scale = volume_m3 / total
    return [(x, y, z, v * scale, h) for x, y, z, v, h in elems]


def build_model(values: dict[str, Any], vehicle: vehicles.Vehicle) -> Model:
    """Build the Model from declared values (the vehicle's and the world's merged) and the
    vehicle's rotor table (vehicles.load, with the same values)."""
    p = values
    rotors_t = tuple(Rotor(r.number - 1, r.pos_frd_m, r.spin_z, r.layer == "upper", r.axis_frd,
                           r.type) for r in vehicle.rotors)
    main = vehicle.rotor_types[vehicles.MAIN]

    vol = displaced_volume_m3(p["mass_kg"], p["g_air_m_s2"], p["g_water_m_s2"],
                              p["rho_water_kg_m3"])
    elems = _hull_elements(p, rotors_t, vol)
    ev = sum(e[3] for e in elems)
    cb = tuple(sum(e[i] * e[3] for e in elems) / ev for i in range(3))

    foot_r, foot_z = p["leg_foot_radius_m"], p["leg_foot_z_m"]
    r_col = p["hull_column_radius_m"]
    arm_angles = sorted({round(math.atan2(y, x), 12) for x, y, _ in _arms(rotors_t)
                         if math.hypot(x, y) > r_col})
    feet = [(foot_r * math.cos(a), foot_r * math.sin(a), foot_z) for a in arm_angles]  # under arms
    contacts = (feet + [r.pos_frd_m for r in rotors_t]
                + [(0.0, 0.0, p["hull_column_top_m"]), (0.0, 0.0, p["hull_column_bottom_m"])])
    reach = max(math.sqrt(x * x + y * y + z * z) + h for x, y, z, _, h in elems)
    reach = max(reach, max(math.sqrt(x * x + y * y + z * z) for x, y, z in contacts))
    band = p["surface_band_m"]
    bands = tuple(band * (r.type.rotor_radius_m / main.rotor_radius_m) for r in rotors_t)
    reach += max(band, *bands) + 0.01  # a rotor larger than the declared one wets further
    wet_pts = [(x, y, z, h) for x, y, z, _, h in elems] + [
        (*r.pos_frd_m, b) for r, b in zip(rotors_t, bands, strict=True)]
    wet_zmin = min(z for _, _, z, _ in wet_pts)
    wet_zmax = max(z for _, _, z, _ in wet_pts)
    wet_r = max(math.hypot(x, y) for x, y, _, _ in wet_pts)
    wet_margin = max(h for _, _, _, h in wet_pts)

    displaced_kg = p["rho_water_kg_m3"] * vol
    return Model(
        mass_kg=p["mass_kg"], ixx_kg_m2=p["ixx_kg_m2"], iyy_kg_m2=p["iyy_kg_m2"],
        izz_kg_m2=p["izz_kg_m2"], g_m_s2=p["g_air_m_s2"], rho_air_kg_m3=p["rho_air_kg_m3"],
        rho_water_kg_m3=p["rho_water_kg_m3"],
        rotors=rotors_t, k_t_m4=main.k_t_m4, k_q_m5=main.k_q_m5,
        omega_max_air_rad_s=main.omega_max_air_rad_s,
        omega_max_water_rad_s=main.omega_max_water_rad_s,
        rotor_inertia_kg_m2=main.rotor_inertia_kg_m2,
        rotor_axis_frd=tuple(r.axis_frd for r in rotors_t),
        rotor_k_t_m4=tuple(r.type.k_t_m4 for r in rotors_t),
        rotor_k_q_m5=tuple(r.type.k_q_m5 for r in rotors_t),
        rotor_inertias_kg_m2=tuple(r.type.rotor_inertia_kg_m2 for r in rotors_t),
        rotor_omega_max_air_rad_s=tuple(r.type.omega_max_air_rad_s for r in rotors_t),
        rotor_omega_max_water_rad_s=tuple(r.type.omega_max_water_rad_s for r in rotors_t),
        rotor_full_scale_rad_s=tuple(r.type.full_scale_rad_s for r in rotors_t),
        rotor_band_m=bands, upright=all(r.axis_frd == UP for r in rotors_t),
        displaced_volume_m3=vol,
        elem_x_m=tuple(e[0] for e in elems), elem_y_m=tuple(e[1] for e in elems),
        elem_z_m=tuple(e[2] for e in elems), elem_vol_m3=tuple(e[3] for e in elems),
        elem_half_m=tuple(e[4] for e in elems), cb_frd_m=cb,  # type: ignore[arg-type]
        cd_area_m2=p["drag_coefficient"] * p["area_m2"],
        added_mass_kg=(p["added_mass_x"] * displaced_kg, p["added_mass_y"] * displaced_kg,
                       p["added_mass_z"] * displaced_kg),
        added_inertia=p["added_inertia"],
        ang_damp_air_nms=p["ang_damp_air_nms"], ang_damp_water_nms=p["ang_damp_water_nms"],
        ang_drag_water_m5=p["ang_drag_water_m5"],
        surface_band_m=p["surface_band_m"], ventilation_loss=p["ventilation_loss"],
        ventilation_unsteady=p["ventilation_unsteady"], ventilation_hz=p["ventilation_hz"],
        contact_pts_frd_m=tuple(contacts),
        contact_stiffness_n_m=p["contact_stiffness_n_m"],
        contact_damping_n_s_m=p["contact_damping_n_s_m"],
        contact_friction=p["contact_friction"], contact_slip_m_s=p["contact_slip_m_s"],
        floor_depth_m=p["water_depth_m"], pad_half_m=p["pad_size_m"] / 2,
        pad_thickness_m=p["pad_thickness_m"], reach_m=reach,
        wet_zmin_m=wet_zmin, wet_zmax_m=wet_zmax, wet_r_m=wet_r, wet_margin_m=wet_margin,
    )


@dataclass(frozen=True, slots=True)
class Config:
    """Everything the simulator reads: the merged values, the derived model, the battery's
    discharge curve and the vehicle (vehicles.Vehicle) it was built from."""

    values: dict[str, Any]
    model: Model
    battery_ocv_cell_v: tuple[float, ...]
    vehicle: vehicles.Vehicle | None = None


def load_config(world_file: Path | str | None = None,
                vehicle_file: Path | str | None = None,
                overrides: dict[str, Any] | None = None) -> Config:
    """The vehicle (vehicles.load: a shipped name or a file; None, the naviator) and the
    declared world, then the optional world file, then `overrides`.

    The world file may set any declared name (a vehicle one as an override over the vehicle
    file, as hauv-sitl hands both processes the same --world); so may `overrides`, last. The
    vehicle's declarations are set before its rotor table is resolved (an arm row's hub
    follows arm_length_m, the `main` rotor type k_t_m4, ...). Unknown names or values out of
    bounds raise ParamError naming each one where it is (`FILE:LINE: reason`).
    """
    vdecls, wdecls = params.load("vehicle"), params.load("world")
    sets = []  # (origin, name: value), in order
    if world_file is not None:
        sets.append((str(world_file), params.load_file(world_file, ("vehicle", "world"))))
    if overrides:
        sets.append(("override", overrides))
    vover: dict[str, Any] = {}
    for origin, values in sets:
        params.apply_overrides({**vdecls, **wdecls}, values, origin)  # every bad one named
        wdecls = params.apply_overrides(
            wdecls, {n: x for n, x in values.items() if n not in vdecls}, origin)
        vover.update((n, x) for n, x in values.items() if n in vdecls)
    vehicle = vehicles.load(vehicle_file, overrides=vover)
    values = {**vehicle.values, **{name: d.value for name, d in wdecls.items()}}
    ocv = tuple(float(v) for v in params.load_table("vehicle", "battery_ocv_cell_v"))
    if len(ocv) < 2 or any(b <= a for a, b in zip(ocv, ocv[1:])):
        raise params.ParamError("battery_ocv_cell_v: needs >= 2 rising voltages")
    return Config(values, build_model(values, vehicle), ocv, vehicle)
