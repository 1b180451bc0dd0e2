"""The simulator's numbers, frame by frame, are those of the build they were recorded from.

tests/helpers/simreplay.py replays scripted flights through every regime (the pad, air, the
surface band, under water, a breach, waves with a current and the underwater aids, a sloped
floor, held with substeps and ideal motors, four vehicles including tilted rotors, and the UDP
server in lockstep) and writes every number kept or reported, the HIL datagrams' bytes and the
truth log as exact text. tests/data/sim_replay_494ce81.txt holds the digests of blocks of 50
lines of that text as 494ce81 produced it (`python tests/helpers/simreplay.py OUT --short`
with PYTHONPATH at that tree, then `digests`): a faster sim must give the same bytes. A change
that means to change the physics records the file again and says so.
"""

from __future__ import annotations

from pathlib import Path

from tests.helpers.simreplay import digests, replay

GOLDEN = Path(__file__).parent / "data" / "sim_replay_494ce81.txt"


def test_replay_is_bit_identical_to_the_recorded_build():
    want = GOLDEN.read_text().split("\n")[:-1]
    got = digests(replay(short=True))
    first = next((i for i, (a, b) in enumerate(zip(got, want)) if a != b), None)
    assert first is None and len(got) == len(want), (
        f"the replay parts from {GOLDEN.name} at block {first} "
        f"({want[first] if first is not None else 'length'}: got "
        f"{got[first] if first is not None else len(got)}, want {len(want)} blocks)")
