"""Follow mode slows down only where the ground is steep: a speed per stretch.

A 72° bank, 180 m high, crosses a 300 m field. Following it at 60 m and no more than
3 m/s climb needs about 1 m/s on the bank; before, the whole plan was flown at that speed
(a 6 min battery was refused: "cannot fly out to a station ... and back"). Each mission is
read here by the test's own parser (JSON, tab-separated WPL, CSV, WPML's XML) and its legs
measured with pyproj's geodesics: on every leg the climb the written speed asks for stays
within the aircraft's, and the flight's time is the legs' at their own speeds."""

import csv
import io
import json
import math
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import replace

import numpy as np
import pytest
import shapely
from pyproj import CRS, Geod

from flightplan_gis.terrain import Dem

EPSG = 32633
RES = 10.0
CLIMB = 3.0  # PlanSettings.max_climb_ms's default
GEOD = Geod(ellps="WGS84")
NAV_WAYPOINT, DO_CHANGE_SPEED = 16, 178


def _bank_dem():
    x0, y0, n = 500_000.0 - 400, 5_000_000.0 + 400, 80
    z = np.tile(100.0 + 30.0 * np.clip(np.arange(n) - 38, 0, 6), (n, 1))  # x from 499_980 to 500_040
    return Dem.from_array(z, (RES, 0.0, x0, 0.0, -RES, y0), CRS.from_epsg(EPSG).to_wkt())


@pytest.fixture(scope="module")
def bank(tmp_path_factory):
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.export import write_outputs
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.helpers import area_from_metres

    db = CameraDatabase.load(use_user_file=False)
    area = area_from_metres(shapely.box(-150, -150, 150, 150))
    lon, lat = area.lonlat([500_000.0 - 390], [5_000_000.0])
    settings = PlanSettings(
        height_m=60,
        dem=_bank_dem(),
        terrain="follow",
        endurance_min=6,
        reserve=0.2,
        home_lonlat=(float(lon[0]), float(lat[0])),
        outside_weight=0.0,  # the fastest azimuth: the lines east and west, across the bank
    )
    plan = plan_survey(area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29), settings)
    out = tmp_path_factory.mktemp("bank")
    files = write_outputs(plan, out, ["qgc", "wpl", "litchi", "wpml"])
    return plan, files


#: the bank plan's flight lines run east and west
LINE_BEARING = 90.0


def _legs(lon, lat, alt, speed_of_leg):
    """(horizontal length m, climb m, speed m/s, along a flight line) of every leg: the legs
    along the lines are the photo legs and those between the runs of a line, their approaches
    and overruns (the transits between lines, which the autopilot climbs at its own pace, and
    the legs from and to home are not)."""
    az, _, d = GEOD.inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    off = np.abs((np.asarray(az) - LINE_BEARING + 90.0) % 180.0 - 90.0)
    along = off < 2.0
    return np.asarray(d), np.diff(np.asarray(alt, dtype=float)), np.asarray(speed_of_leg, dtype=float), along


def _plan_legs(path, home=False):
    """A .plan's legs, each at the speed the last DO_CHANGE_SPEED before it set; ``home``:
    from the take-off point and back to it too (at the mission's speed, the first set)."""
    mission = json.loads(path.read_text())["mission"]
    lon, lat, alt, speeds, now, first = [], [], [], [], None, None
    for it in mission["items"]:
        if it["command"] == DO_CHANGE_SPEED:
            now = it["params"][1]
            first = first or now
        elif it["command"] == NAV_WAYPOINT:
            if lon:
                speeds.append(now)
            lat.append(it["params"][4])
            lon.append(it["params"][5])
            alt.append(it["params"][6])
    if home:
        hlat, hlon, _ = mission["plannedHomePosition"]
        lon, lat, alt = [hlon, *lon, hlon], [hlat, *lat, hlat], [alt[0], *alt, alt[-1]]
        speeds = [first, *speeds, first]
    return _legs(lon, lat, alt, speeds)


def _wpl_legs(path):
    rows = [r.split("\t") for r in path.read_text().splitlines()[1:]]
    lon, lat, alt, speeds, now = [], [], [], [], None
    for r in rows[1:]:  # row 0: home
        cmd = int(r[3])
        if cmd == DO_CHANGE_SPEED:
            now = float(r[5])
        elif cmd == NAV_WAYPOINT:
            if lon:
                speeds.append(now)
            lat.append(float(r[8]))
            lon.append(float(r[9]))
            alt.append(float(r[10]))
    return _legs(lon, lat, alt, speeds)


def _litchi_legs(path):
    """Litchi's legs at the faster of their two waypoints' speeds: whichever of them Litchi
    flies the leg at, the climb must stay within the aircraft's."""
    rows = list(csv.DictReader(io.StringIO(path.read_text())))
    v = np.array([float(r["speed(m/s)"]) for r in rows])
    lon = [float(r["longitude"]) for r in rows]
    lat = [float(r["latitude"]) for r in rows]
    return _legs(lon, lat, [float(r["altitude(m)"]) for r in rows], np.maximum(v[:-1], v[1:]))


def _wpml_legs(path):
    ns = {"k": "http://www.opengis.net/kml/2.2", "w": "http://www.dji.com/wpmz/1.0.2"}
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("wpmz/waylines.wpml"))
    lon, lat, alt, v = [], [], [], []
    for pm in root.iterfind(".//k:Placemark", ns):
        x, y = pm.findtext("k:Point/k:coordinates", namespaces=ns).split(",")[:2]
        lon.append(float(x))
        lat.append(float(y))
        alt.append(float(pm.findtext("w:executeHeight", namespaces=ns)))
        v.append(float(pm.findtext("w:waypointSpeed", namespaces=ns)))
    va = np.array(v)
    return _legs(lon, lat, alt, np.maximum(va[:-1], va[1:]))


READERS = {".plan": _plan_legs, ".waypoints": _wpl_legs, "_litchi.csv": _litchi_legs, ".kmz": _wpml_legs}


def _files(files, end):
    return sorted(f for f in files if f.name.endswith(end) and not f.name.endswith("_fence.waypoints"))


@pytest.mark.slow
def test_a_battery_no_longer_refuses_the_plan_over_a_bank(bank):
    """The whole plan at the bank's crawl needed a 6 min battery to fly out to a station
    0.4 km away at 1 m/s; flown fast to the bank and slow only on it, it is split into
    flights that each fit the battery."""
    plan, _ = bank
    usable = 6 * 60 * 0.8
    assert len(plan.flights) > 1
    assert all(f.time_s <= usable + 1e-6 for f in plan.flights)


@pytest.mark.slow
@pytest.mark.parametrize("end", READERS)
def test_every_mission_climbs_no_faster_than_the_aircraft_can(bank, end):
    """On every leg of every flight the speed written times the leg's slope stays within
    the 3 m/s climb; and the missions are not slow everywhere: most of the photo legs' length
    is flown at the survey speed (the slow legs are the bank's climbs and the stretches the
    ground fit narrowed there, each at its own speed)."""
    plan, files = bank
    found = _files(files, end)
    assert len(found) == len(plan.flights)
    worst, fast, slow = 0.0, 0.0, 0.0
    for f in found:
        d, dz, v, along = READERS[end](f)
        top = float(v.max())  # the flight's survey speed as written
        assert plan.speed_ms - 0.5 < top <= plan.speed_ms
        move = (d > 0.05) & along
        rate = np.abs(dz[move]) / d[move] * v[move]
        worst = max(worst, float(rate.max()))
        slow += float(d[along & (v < top - 0.005)].sum())
        fast += float(d[along & (v >= top - 0.005)].sum())
    assert worst <= CLIMB + 0.02, (end, worst)
    assert slow > 0 and fast > slow, (end, fast, slow)


@pytest.mark.slow
def test_the_slow_speed_is_only_over_the_bank(bank):
    """Every leg written slower than the survey speed lies within the bank's reach (its
    60 m of x, the 2 s the aircraft takes to slow before it and speed up after, and the 5 s
    a stretch may bridge); every leg on level ground beyond is flown at the survey speed."""
    plan, files = bank
    reach = 60.0 + plan.speed_ms * (2.0 + 5.0) + RES  # m of x either side of the bank's middle
    area = plan.area
    for f in _files(files, ".plan"):
        items = json.loads(f.read_text())["mission"]["items"]
        pts = [(it["params"][5], it["params"][4]) for it in items if it["command"] == NAV_WAYPOINT]
        _, _, v, along = _plan_legs(f)
        x, _ = area.xy([p[0] for p in pts], [p[1] for p in pts])
        mid = 0.5 * (np.asarray(x[:-1]) + np.asarray(x[1:]))
        slow = (v < v[0] - 0.005) & along  # the first leg, an approach on level ground: the survey speed
        assert np.all(np.abs(mid[slow] - 500_010.0) <= reach)


@pytest.mark.slow
def test_the_flight_time_is_each_leg_at_its_own_speed(bank):
    """The plan's flight time against the written PX4 missions' legs, each at its own speed
    (plus the plan's turn time at each line's end): within 8 % (the missions fly 2.5 % below
    the plan's speed, for the trigger's check interval, and their short approaches between
    the runs of a line are flown slower than the ground under them needs). At the bank's
    speed throughout it would take several times as long."""
    plan, files = bank
    mission_s = 0.0
    for f in _files(files, ".plan"):
        d, _, v, _ = _plan_legs(f, home=True)
        mission_s += float(np.sum(d / v))
    turns = sum(len({s.line for s in plan.segments if s.flight == fl.number}) - 1 for fl in plan.flights)
    mission_s += turns * plan.settings.turn_s
    assert plan.flight_time_s == pytest.approx(mission_s, rel=0.08)
    slowest = plan.summary().slowest_ms
    assert slowest is not None and slowest < 0.25 * plan.speed_ms
    assert plan.flight_time_s < 0.5 * plan.path_length_m / slowest


@pytest.mark.slow
def test_the_summary_says_where_the_speed_is_lowered(bank):
    plan, _ = bank
    s = plan.summary()
    assert s.slowest_ms == pytest.approx(min(min(seg.speeds) for seg in plan.segments if seg.speeds))
    assert 0.02 < s.slow_share < 0.5
    said = [w for w in s.warnings if w.startswith("speed lowered")]
    assert len(said) == 1 and f"{s.slowest_ms:.2f} m/s" in said[0] and "% of their length" in said[0]
    d = s.to_dict()
    assert d["slowest_ms"] == s.slowest_ms


@pytest.mark.slow
def test_the_photos_as_flown_keep_the_promise_at_each_stretch_speed(bank):
    """Flown as PX4, ArduPilot, Litchi and DJI Pilot 2 fly them, each leg at the speed its
    file gives, the photos keep the flat promise everywhere."""
    from flightplan_gis.flown import as_flown_by_format

    plan, files = bank
    got = as_flown_by_format(plan, files)
    assert len(got) == 4
    for a in got:
        assert a.promised >= 0.999, a


@pytest.mark.slow
def test_qgcs_survey_item_is_refused_for_a_plan_of_several_speeds(bank):
    from flightplan_gis.errors import InputError
    from flightplan_gis.export.common import MissionOptions
    from flightplan_gis.export.qgc import build

    plan, _ = bank
    with pytest.raises(InputError, match="Survey item holds one"):
        build(plan, 1, MissionOptions(qgc_survey=True))
    # one trigger distance (the bank's runs have their own): refused for its speeds
    d = plan.segments[0].trigger_distance_m
    one_base = replace(plan, segments=tuple(replace(s, trigger_distance_m=d) for s in plan.segments))
    with pytest.raises(InputError, match="slower over steep ground.*holds one speed"):
        build(one_base, 1, MissionOptions(qgc_survey=True))


def test_a_stretch_starts_before_the_steep_ground_and_joins_its_neighbour():
    """A 10 m rise over 10 m (slope 1) and, 190 m on, a 5 m rise over 5 m, at 10 m/s and
    3 m/s climb: each needs 3 m/s; each stretch reaches 2 s (20 m) beyond its legs; the two
    are 150 m apart, more than the 5 s (50 m) a stretch bridges, and stay two. Moved to 20 m
    apart they are one."""
    from flightplan_gis.planning.altitudes import _slow_stretches, speed_along, time_lost

    ws = np.array([0.0, 100.0, 110.0, 300.0, 305.0, 600.0])
    wz = np.array([50.0, 50.0, 60.0, 60.0, 65.0, 65.0])
    (prof,), (st,), _ = _slow_stretches([(ws, wz)], 10.0, 3.0)
    assert st == ((80.0, 130.0, 3.0), (280.0, 325.0, 3.0))
    ns, nz = prof
    assert set(ws) <= set(ns) and {80.0, 130.0, 280.0, 325.0} <= set(ns)
    assert np.allclose(np.interp(np.linspace(0, 600, 601), ns, nz), np.interp(np.linspace(0, 600, 601), ws, wz))
    assert speed_along(st, [50.0, 80.0, 120.0, 200.0, 300.0], 10.0).tolist() == [10.0, 3.0, 3.0, 10.0, 3.0]
    assert time_lost(st, [600.0], 10.0)[0] == pytest.approx((50 + 45) * (1 / 3 - 1 / 10))
    close = np.array([0.0, 100.0, 110.0, 130.0, 135.0, 600.0])
    (_,), (st2,), _ = _slow_stretches([(close, wz)], 10.0, 3.0)
    assert st2 == ((80.0, 155.0, 3.0),)
    flat = [(ws, np.full(6, 50.0))]
    assert _slow_stretches(flat, 10.0, 3.0)[1] == ()


def test_a_slow_leg_is_written_slow_at_both_its_waypoints():
    """Litchi and WPML carry a speed a waypoint; a slow leg is written at both its ends."""
    from flightplan_gis.export.common import Waypoint, WpKind, waypoint_speeds

    def wp(v):
        return Waypoint(0.0, 0.0, 0.0, WpKind.FOLLOW, 1, 0.0, speed_ms=v)

    got = waypoint_speeds([wp(None), wp(2.345), wp(None), wp(None)], 8.0)
    assert got == [8.0, 2.34, 2.34, 8.0]
    assert math.isclose(waypoint_speeds([wp(9.0)], 8.0)[0], 8.0)


def test_a_run_narrowed_to_its_own_base_is_a_slow_stretch_of_its_line_only():
    """Three runs flown on along one line, the middle one capped (its base narrowed) at
    4.567 m/s where the survey speed is 10 m/s: its stretch runs from 2 s (20 m) before it to
    20 m after it, at 4.56 m/s (the cap rounded down to the cm/s), the legs between the runs
    too; the first and last runs keep 10 m/s beyond it. Level ground and an infinite climb
    (strip mode): nothing else is slow."""
    from flightplan_gis.planning.altitudes import _slow_stretches
    from flightplan_gis.planning.sequence import Run

    def run(k, x0, x1, cont):
        return Run(line=0, strip=0, first=k, last=k, heading_deg=90.0, start=(x0, 0.0), end=(x1, 0.0), continues=cont)

    runs = [run(0, 0.0, 200.0, False), run(1, 210.0, 300.0, True), run(2, 310.0, 600.0, True)]
    prof = [(np.array([0.0, r.length_m]), np.full(2, 50.0)) for r in runs]
    _, st, gaps = _slow_stretches(prof, 10.0, math.inf, runs, [None, 4.567, None])
    # along the line the middle run is 210 to 300 m: slow from 190 to 320 m
    assert st[0] == ((190.0, 200.0, 4.56),), st
    assert st[1] == ((0.0, 90.0, 4.56),) and st[2] == ((0.0, 10.0, 4.56),)
    assert gaps == (None, 4.56, 4.56)  # the legs into the middle run and out of it
    assert _slow_stretches(prof, 10.0, math.inf, runs, [None, None, None])[1] == ()
    assert _slow_stretches(prof, 10.0, math.inf, runs, [None, 12.0, None])[1] == ()  # a cap above the speed


@pytest.mark.slow
def test_over_rough_ground_only_the_narrowed_stretches_fly_slower(db, tmp_path):
    """The ground fit narrows the base on stretches of the lines over fractal relief (follow
    mode): each of them is flown at a speed that takes a photo every trigger interval there
    (its trigger distance over the camera's 2.5 s), the rest of the lines at the survey speed,
    and the plan flies in less time than at the narrowest stretch's speed throughout. Flown as
    PX4 flies its .plan, ArduPilot its WPL and Litchi its CSV, the photos keep the promise."""
    from flightplan_gis import flown
    from flightplan_gis.export import write_outputs
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.helpers import EPSG as AREA_EPSG
    from tests.test_terrain_promise import AREA, RES, SURFACES, X0, Y0

    epoch = 2.5
    wkt = CRS.from_epsg(AREA_EPSG).to_wkt()
    dem = Dem.from_array(SURFACES["fractal"] + 300.0, (RES, 0, X0, 0, -RES, Y0), wkt)
    settings = PlanSettings(height_m=60.0, dem=dem, terrain="follow", long_side="across", endurance_min=15)
    plan = plan_survey(AREA, ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=epoch), settings)
    base = float(plan.figures.base_m)
    narrow = [s for s in plan.segments if s.trigger_distance_m < base * (1 - 1e-9)]
    assert narrow and plan.coverage.ground_narrowed[0] < 1.0  # the case this is about
    for s in plan.segments:
        p = np.asarray(s.profile, dtype=float)[:, :2]
        legs = np.hypot(*np.diff(p, axis=0).T)
        v = np.asarray(s.speeds, dtype=float) if s.speeds else np.full(len(legs), plan.speed_ms)
        assert (v <= s.trigger_distance_m / epoch + 1e-6).all(), (s.key, v.max(), s.trigger_distance_m)
    full = [s for s in plan.segments if not s.speeds]
    assert full, "every segment slowed: the survey speed is flown nowhere"
    # the photo lines at their own speeds, against all of them at the narrowest stretch's speed
    # (as the whole plan was flown before)
    narrowest = min(s.trigger_distance_m for s in plan.segments) / epoch
    own = at_narrowest = 0.0
    for s in plan.segments:
        legs = np.hypot(*np.diff(np.asarray(s.profile, dtype=float)[:, :2], axis=0).T)
        v = np.asarray(s.speeds, dtype=float) if s.speeds else np.full(len(legs), plan.speed_ms)
        own += float((legs / v).sum())
        at_narrowest += float(legs.sum()) / min(narrowest, plan.speed_ms)
    assert own < 0.95 * at_narrowest, (own, at_narrowest)
    assert 0 < plan.summary().slow_share < 0.5
    files = write_outputs(plan, tmp_path, ["qgc", "wpl", "litchi"])
    flights = flown.as_flown_by_format(plan, files)  # each format's files flown as its target flies them
    assert len(flights) == 3
    for each in flights:
        assert each.promised >= 0.999, (each.label, each.promised)
