"""hauv-gcs's reading of a tlog (gcs/tlogview.py), on made-up telemetry: what counts as a
crossing of the surface."""

from gcs.tlogview import Flight, crossings

AIR, CROSSING, WATER = 0, 1, 2  # hauv.media.MEDIUM_NUMBER


def test_a_crossing_goes_from_one_medium_to_the_other_and_a_touch_is_not_one():
    f = Flight()
    for t, med in [(0.0, AIR), (1.0, CROSSING), (1.4, WATER), (5.0, CROSSING), (5.5, AIR),
                   (8.0, CROSSING), (8.01, AIR),  # a rotor touching the water on the pad
                   (9.0, CROSSING)]:  # the log ends mid-way: not known to be a crossing
        f.medium_t_s.append(t)
        f.medium.append(med)
    assert crossings(f) == [(1.0, 1.4), (5.0, 5.5)]
    assert crossings(Flight()) == []
