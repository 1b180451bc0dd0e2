"""Hostile-input makers shared by the fuzz tests: odd floats, random MAVLink fields and
messages, bursts that fit a receive buffer, and the bytes every maker of garbage shares."""

from __future__ import annotations

import math
import random
import re
from collections.abc import Callable

NAN, INF = math.nan, math.inf
F32_MAX = 3.4028234e38
ODD_FLOATS = [NAN, INF, -INF, F32_MAX, -F32_MAX, 1e30, -1e30, 1e9, -1e9, 0.0, -0.0, 1e-45]


def odd_float(rng: random.Random) -> float:
    return rng.choice(ODD_FLOATS)


def field_value(rng: random.Random, kind: str, n: int):
    """A random value of a MAVLink field type (n > 1: an array), extremes often."""
    if kind == "char":
        return rng.randbytes(max(n, 1))
    if n > 1:
        return [field_value(rng, kind, 1) for _ in range(n)]
    if kind in ("float", "double"):
        return odd_float(rng) if rng.random() < 0.5 else rng.uniform(-1e4, 1e4)
    bits = int(re.sub(r"\D", "", kind))
    if kind.startswith("u"):
        return rng.choice([0, 1, 2**bits - 1, rng.getrandbits(bits)])
    return rng.choice([0, 1, -1, -(2 ** (bits - 1)), 2 ** (bits - 1) - 1,
                       rng.getrandbits(bits - 1)])


def random_message(rng: random.Random, dialect, cls=None):
    """A message of a random type of `dialect` (or of `cls`) with random fields."""
    cls = cls or dialect.mavlink_map[rng.choice(sorted(dialect.mavlink_map))]
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    return cls(*(field_value(rng, t, lengths[f]) for f, t in zip(cls.fieldnames, cls.fieldtypes)))


def packed(rng: random.Random, make: Callable[[], object], mav) -> bytes:
    """make() packed by `mav`; another try when pymavlink refuses a value."""
    for _ in range(20):
        try:
            return make().pack(mav)  # type: ignore[attr-defined]
        except Exception:  # noqa: BLE001 - a value pymavlink cannot pack: draw again
            continue
    return rng.randbytes(32)


BURST_BYTES = 120_000  # of a receive buffer (212992 by default) per burst, with overhead


def draw_burst(rng: random.Random, pick: Callable[[], tuple[str, bytes]]
               ) -> list[tuple[str, bytes]]:
    """1 to 40 hostile datagrams (kind, bytes) that fit a receive buffer together: none is
    dropped by the kernel, so that what the peer takes does not depend on timing."""
    out: list[tuple[str, bytes]] = []
    used = 0
    for _ in range(rng.randint(1, 40)):
        if used > BURST_BYTES:
            break
        kind, data = pick()
        out.append((kind, data))
        used += len(data) + 1024
    return out


# the GCS link's message types that it acts on, for the GCS fuzzers
GCS_TYPES = ["COMMAND_LONG", "COMMAND_INT", "SET_MODE", "MANUAL_CONTROL",
         "SET_POSITION_TARGET_LOCAL_NED", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ",
         "PARAM_SET", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM",
         "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL",
         "MISSION_SET_CURRENT", "REQUEST_DATA_STREAM", "FILE_TRANSFER_PROTOCOL"]


class Garbage:
    """What every maker of hostile datagrams shares: bytes that are not MAVLink, and a frame
    of the link cut short or with a byte flipped (drawn from self.rng)."""

    rng: random.Random
    kinds: dict[str, tuple[int, Callable[[], bytes]]]  # name -> (weight, maker)

    def pick(self) -> tuple[str, bytes]:
        """A kind drawn by weight, and its datagram."""
        names = list(self.kinds)
        name = self.rng.choices(names, [self.kinds[n][0] for n in names])[0]
        return name, self.kinds[name][1]()

    def random_bytes(self) -> bytes:
        return self.rng.randbytes(self.rng.randint(0, 512))

    def magic_random(self) -> bytes:
        return bytes([self.rng.choice([0xFD, 0xFE])]) + self.rng.randbytes(
            self.rng.randint(0, 300))

    def cut(self, data: bytes) -> bytes:
        return data[:self.rng.randint(0, len(data) - 1)]

    def flip(self, data: bytes) -> bytes:
        out = bytearray(data)
        out[self.rng.randrange(len(out))] ^= self.rng.randint(1, 255)
        return bytes(out)
