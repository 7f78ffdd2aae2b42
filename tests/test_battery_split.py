"""The battery split (``planning.route._split_flights``): the fewest flights that each fit a
battery with its reserve, and of those the least battery in all, checked against every way of
cutting a short sequence into flights; and what that saves on plans of several flights."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import route
from flightplan_gis.planning.route import Pace, _split_flights
from tests.conftest import SAMPLES


class _Straight:
    """A router with no zone: every way a straight line."""

    def lengths_from(self, p, xs, ys):
        return np.hypot(np.asarray(xs, dtype=float) - p[0], np.asarray(ys, dtype=float) - p[1])


def _every_cut(x, y, t, home, speed, usable, weighed=None):
    """(flights, cost, ranges) of the cheapest way to cut the sequence, of all of them: a
    flight flies out to its first station, on along the sequence, and back from its last, and
    from each station on the way it can still get back within the battery; its cost is that
    battery, and ``weighed`` (seconds) for each leg home besides."""
    n = len(x)
    out = [math.dist(home, (a, b)) / speed for a, b in zip(x, y)]
    weighed = np.zeros(n) if weighed is None else weighed
    best = None
    for cuts in itertools.product((False, True), repeat=n - 1):
        starts = [0] + [i + 1 for i, c in enumerate(cuts) if c]
        ranges = list(zip(starts, [s - 1 for s in starts[1:]] + [n - 1]))
        drawn = 0.0
        for a, b in ranges:
            if any(out[a] + t[k] - t[a] + out[k] > usable + 1e-9 for k in range(a, b + 1)):
                break
            drawn += out[a] + t[b] - t[a] + out[b] + weighed[a] + weighed[b]
        else:
            if best is None or (len(ranges), drawn) < (best[0], best[1] - 1e-9):
                best = (len(ranges), drawn, ranges)
    return best


@pytest.mark.parametrize("seed,weight", [(s, 0.0) for s in range(8)] + [(s, 3.0) for s in range(8, 14)])
def test_the_split_takes_the_fewest_flights_and_then_the_least_battery(seed, weight, monkeypatch):
    """With an outside weight, each metre of a leg home outside the area's outline costs the
    weight more (shapely's length of the leg outside, at the plan's speed)."""
    rng = np.random.default_rng(seed)
    speed = 10.0
    # a boustrophedon's stations: lines 40 m apart, three to five stations a line
    x, y, cx, line_ends = [], [], 0.0, []
    for line in range(5):
        k = int(rng.integers(2, 4))
        ys = np.linspace(0.0, 300.0, k)[:: 1 if line % 2 == 0 else -1]
        x += [cx] * k
        y += ys.tolist()
        line_ends.append(len(x) - 1)
        cx += 40.0
    x, y = np.array(x[:12]), np.array(y[:12])  # at most 12: every cut of them is tried
    n = len(x)
    line_ends = [e for e in line_ends if e < n - 1]
    t = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)) / speed)])
    home = (float(rng.uniform(-50, 200)), float(rng.uniform(-100, 400)))
    far = max(math.dist(home, p) for p in zip(x, y)) / speed
    usable = 2 * far + float(rng.uniform(0.2, 0.45)) * t[-1]  # two to four flights
    settings = PlanSettings(height_m=60.0, endurance_min=usable / 60.0 / 0.8, reserve=0.2, outside_weight=weight)
    outline = shapely.box(-20.0, -20.0, 180.0, 320.0).difference(shapely.box(60.0, 100.0, 200.0, 200.0))
    legs = shapely.linestrings([[home, (a, b)] for a, b in zip(x, y)])
    weighed = weight * shapely.length(shapely.difference(legs, outline)) / speed
    # a plan this small may end a flight at any station: the cuts compared with every way
    # there is of cutting
    got = _split_flights(x, y, t, home, speed, settings, _Straight(), Pace(speed), outline, line_ends)
    flights, drawn, _ = _every_cut(x, y, t, home, speed, usable, weighed)
    assert flights > 1
    assert [a for a, _ in got][0] == 0 and got[-1][1] == n - 1
    assert all(b + 1 == c for (_, b), (c, _) in zip(got[:-1], got[1:]))  # every station once, in order
    assert len(got) == flights

    def cost(ranges):
        return sum(
            math.dist(home, (x[a], y[a])) / speed
            + t[b]
            - t[a]
            + math.dist((x[b], y[b]), home) / speed
            + weighed[a]
            + weighed[b]
            for a, b in ranges
        )

    assert cost(got) == pytest.approx(drawn, abs=1e-6)
    # a plan too large to cut at every station cuts at its runs' ends and where each battery
    # flown as far as it goes would: never more flights, nor more cost, than that
    monkeypatch.setattr(route, "SPLIT_STATIONS", 0)
    few = _split_flights(x, y, t, home, speed, settings, _Straight(), Pace(speed), outline, line_ends)
    far, i = [], 0
    while i < n:  # as far as it goes: the last station it can still get back from
        j = i
        while j + 1 < n and all(
            math.dist(home, (x[i], y[i])) / speed + t[k] - t[i] + math.dist((x[k], y[k]), home) / speed <= usable
            for k in range(i, j + 2)
        ):
            j += 1
        far.append((i, j))
        i = j + 1
    assert len(few) <= len(far) and (len(few) < len(far) or cost(few) <= cost(far) + 1e-6)
    allowed = set(line_ends) | {b for _, b in far} | {n - 1}
    assert all(b in allowed for _, b in few)
    assert [a for a, _ in few][0] == 0 and all(b + 1 == c for (_, b), (c, _) in zip(few[:-1], few[1:]))
    for a, b in few:  # each flight can get home from every station on its way
        assert all(
            math.dist(home, (x[a], y[a])) / speed + t[k] - t[a] + math.dist((x[k], y[k]), home) / speed <= usable + 1e-9
            for k in range(a, b + 1)
        )


class _Given:
    """A router and a pace whose legs home take the seconds given, station by station."""

    kinematics = None

    def __init__(self, seconds):
        self.seconds = np.asarray(seconds, dtype=float)

    def lengths_from(self, p, xs, ys):
        return self.seconds

    def between(self, p, xs, ys, lengths, outward):
        return lengths


def test_one_flight_only_where_it_gets_home_from_every_station_on_its_way():
    """The last station near home does not make one flight of a sequence whose middle station
    it could not get back from (legs home as a detour round a zone, or into the wind, may break
    the triangle inequality): there the flight ends before it."""
    x, y, t = np.zeros(3), np.zeros(3), np.array([0.0, 60.0, 90.0])
    legs = _Given([0.0, 45.0, 0.0])  # out to the first, back from the second, back from the last
    settings = PlanSettings(height_m=60.0, endurance_min=100.0 / 60.0 / 0.8, reserve=0.2)
    assert _split_flights(x, y, t, (0.0, 0.0), 1.0, settings, legs, legs) == [(0, 0), (1, 2)]


def test_a_plan_of_several_flights_cuts_them_where_the_legs_home_cost_least(db):
    """The paddock with the Phantom 4 RTK at GSD 2 cm from a home point at its corner, on an
    8 min battery: three flights either way. Each battery flown as far as it went, the plan
    flew 6.68 km in 899 s; cut where the legs home cost least, 5.78 km in 789 s."""
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=db.get("DJI Phantom 4 RTK").default_interval_s)
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.kml"),
        setup,
        PlanSettings(gsd_m=0.02, endurance_min=8.0, home_lonlat=(151.5555, -32.7385)),
    )
    usable = 8.0 * 60 * (1 - plan.settings.reserve)
    assert len(plan.flights) == 3
    assert all(f.time_s <= usable + 1e-6 for f in plan.flights)
    assert plan.path_length_m < 6000.0, plan.path_length_m


def _cuts_one_at_a_time(ends, t, there, back, extra, usable):
    """The split's dynamic programme written out plainly, one first station at a time in
    order: each end keeps the fewest flights that reach it, then the least cost, a later
    first station taking it only where it costs more than 1e-9 s less."""
    never = np.iinfo(np.int64).max
    flights = np.full(len(ends), never, dtype=np.int64)
    drawn, start = np.full(len(ends), np.inf), np.zeros(len(ends), dtype=np.int64)
    for s0 in [0] + [int(e) + 1 for e in ends[:-1]]:
        if s0:
            k0 = int(np.searchsorted(ends, s0 - 1))
            if flights[k0] == never:
                continue
            f0, d0 = int(flights[k0]), float(drawn[k0])
        else:
            f0, d0 = 0, 0.0
        for k, e in enumerate(ends.tolist()):
            if e < s0:
                continue
            if any(there[s0] + t[j] - t[s0] + back[j] > usable for j in range(s0, e + 1)):
                break
            d = d0 + there[s0] + t[e] - t[s0] + back[e] + extra[s0] + extra[e]
            if f0 + 1 < flights[k] or (f0 + 1 == flights[k] and d < drawn[k] - 1e-9):
                flights[k], drawn[k], start[k] = f0 + 1, d, s0
    return flights, start


@pytest.mark.parametrize("seed", range(12))
def test_the_cuts_made_a_layer_of_flights_at_a_time_are_the_ones_made_one_station_at_a_time(seed, monkeypatch):
    """Random sequences (legs home that need not obey the triangle inequality, extra costs at
    some stations, some ends left out as a large plan leaves them, ties from legs of the same
    length): the same fewest flights to every end and the same first station of the last."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 160))
    t = np.cumsum(rng.uniform(1.0, 20.0, n)) - 1.0
    there = np.round(rng.uniform(5.0, 120.0, n), 0 if seed % 3 == 0 else 6)  # whole seconds: ties
    back = there if seed % 2 else np.round(rng.uniform(5.0, 120.0, n), 6)
    extra = np.where(rng.random(n) < 0.3, rng.uniform(0.0, 30.0, n), 0.0)
    usable = float((there + back).max() + rng.uniform(20.0, 400.0))
    if seed % 4 == 0 or seed == 11:  # a station every 10 s, every leg home 50 s: every cut of a flight count ties
        t, there, back, extra = 10.0 * np.arange(n), np.full(n, 50.0), np.full(n, 50.0), np.zeros(n)
        usable = 100.0 + float(rng.uniform(30.0, 90.0))  # three to ten stations a flight
    ends = np.arange(n)
    if seed >= 6:  # a large plan's: a quarter of the stations, and where each battery flown out would end
        some = rng.choice(n, size=max(1, n // 4), replace=False)
        ends = np.union1d(np.union1d(some, route._farthest_ends(t, there, back, usable)), [n - 1])
    if seed >= 8:
        monkeypatch.setattr(route, "CUT_CHUNK", 7)  # the first stations weighed a few at a time
    flights, start = route._cuts(ends, t, there, back, extra, usable)
    want_f, want_s = _cuts_one_at_a_time(ends, t, there, back, extra, usable)
    np.testing.assert_array_equal(flights, want_f)
    reached = want_f < np.iinfo(np.int64).max
    np.testing.assert_array_equal(start[reached], want_s[reached])
    assert reached[-1]  # every station flies alone, so the last is always reached
