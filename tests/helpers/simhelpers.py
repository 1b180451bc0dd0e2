"""Shared set-up for the simulator-core tests: the default config and small helpers."""

from __future__ import annotations

from hauv.frames import rotation
from sim.dynamics import Effects
from sim.model import load_config
from sim.simulator import Simulator

CFG = load_config()
M = CFG.model
G = M.g_m_s2
RATE = 400.0
HOVER_CMD = 0.49994  # 386.5 rad/s / 773.1 rad/s
OFF = [0.0] * 8
WATER_NE = (5.0, 5.0)  # clear of the pad


def sim_at(d: float, effects: Effects | None = None, cfg=CFG, seed: int = 1,
           **kw) -> Simulator:
    return Simulator(cfg, start_ned_m=(*WATER_NE, d), seed=seed, rate_hz=RATE,
                     effects=effects, **kw)


def run(sim: Simulator, controls, frames: int, armed: bool = True) -> None:
    for _ in range(frames):
        sim.step(controls, armed)


def specific_force_frd(sim: Simulator) -> tuple[float, float, float]:
    """True specific force R^T (a - g) from the frame's true acceleration (no sensor noise)."""
    s = sim.state
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(*s[6:10])
    fn, fe, fd = sim.accel_ned_m_s2[0], sim.accel_ned_m_s2[1], sim.accel_ned_m_s2[2] - G
    return (r00 * fn + r10 * fe + r20 * fd, r01 * fn + r11 * fe + r21 * fd,
            r02 * fn + r12 * fe + r22 * fd)


def world_depth(s: list[float], p_frd: tuple[float, float, float]) -> float:
    _, _, _, _, _, _, r20, r21, r22 = rotation(*s[6:10])
    return s[2] + r20 * p_frd[0] + r21 * p_frd[1] + r22 * p_frd[2]


def lowest_contact_depth(sim: Simulator) -> float:
    return max(world_depth(sim.state, p) for p in M.contact_pts_frd_m)


def kinetic_energy(s: list[float], inertia: tuple[float, float, float]) -> float:
    v2 = s[3] ** 2 + s[4] ** 2 + s[5] ** 2
    p, q, r = s[10:13]
    return 0.5 * M.mass_kg * v2 + 0.5 * (inertia[0] * p * p + inertia[1] * q * q
                                         + inertia[2] * r * r)


INERTIA = (M.ixx_kg_m2, M.iyy_kg_m2, M.izz_kg_m2)
