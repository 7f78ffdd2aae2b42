"""A line flown on through a corridor's bends is one profile for follow mode's slow
stretches (``planning.altitudes``): each run placed on it at the metres flown to its start,
not at its start's straight distance from the line's first, which falls short after a bend
and runs backwards after a second one."""

from __future__ import annotations

import math

import numpy as np

from flightplan_gis.planning.altitudes import _chain_offsets, _slow_stretches
from flightplan_gis.planning.sequence import Run


def _run(k, start, end, continues):
    h = math.degrees(math.atan2(end[0] - start[0], end[1] - start[1])) % 360.0
    return Run(k, 1, 0, 0, h, start, end, continues)


def _bent_line():
    """Three 200 m runs, each turned 75 degrees from the last through a 10 m chord: a line
    that comes back towards where it began."""
    runs, p, h = [], (0.0, 0.0), 90.0
    for k in range(3):
        a = math.radians(h)
        end = (p[0] + 200.0 * math.sin(a), p[1] + 200.0 * math.cos(a))
        runs.append(_run(0, p, end, continues=k > 0))
        h += 75.0
        b = math.radians(h - 37.5)
        p = (end[0] + 10.0 * math.sin(b), end[1] + 10.0 * math.cos(b))
    return runs


def test_each_run_starts_at_the_metres_flown_to_it():
    runs = _bent_line()
    offs = _chain_offsets(runs)
    flown = [0.0]
    for prev, r in zip(runs[:-1], runs[1:]):
        flown.append(flown[-1] + prev.length_m + math.dist(prev.end, r.start))
    assert np.allclose(offs, flown)
    straight = [math.dist(runs[0].start, r.start) for r in runs]
    assert straight[2] < straight[1] + runs[1].length_m  # the straight distance would run backwards


def test_on_a_straight_line_the_offsets_are_the_starts_distances():
    runs = [_run(0, (0.0, 0.0), (100.0, 0.0), False), _run(0, (130.0, 0.0), (250.0, 0.0), True)]
    assert _chain_offsets(runs) == [0.0, math.dist(runs[0].start, runs[1].start)]


def test_a_climb_on_the_last_run_slows_only_it_and_the_seconds_before():
    runs = _bent_line()
    flat = (np.array([0.0, 200.0]), np.array([50.0, 50.0]))
    # the last run climbs 60 m over its first 50 m: at 3 m/s of climb, 2.5 m/s at most there
    steep = (np.array([0.0, 50.0, 200.0]), np.array([50.0, 110.0, 110.0]))
    profiles, stretches, gaps = _slow_stretches([flat, flat, steep], 10.0, 3.0, runs)
    assert stretches[0] == ()  # two bends and 420 m before it: never slowed
    assert stretches[2] and all(0.0 <= a < b <= 200.0 for a, b, _ in stretches[2])
    assert min(v for _, _, v in stretches[2]) <= 2.5 + 1e-9
    # the 2 s lead (20 m at 10 m/s) reaches back over the chord, not onto the first run
    assert stretches[1] == () or all(b <= 200.0 and a >= 180.0 - 1e-6 for a, b, _ in stretches[1])
