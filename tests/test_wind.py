"""A plan for the day's wind.

Checked against an oracle that shares no code with the planner: the triangle of velocities
solved by bisection (the ground speed a multirotor holds where its airspeed allows, the one a
fixed wing's airspeed gives on its track), flight times summed over the written missions'
legs measured with pyproj's geodesics, blur from each leg's ground speed, and the promise
counted on the photos the missions take flown in that wind (the as-flown simulator).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.choices import Airframe
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.flown import as_flown
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.wind import Kinematics, Wind, parse_wind

ROOT = Path(__file__).resolve().parent.parent
PADDOCK = ROOT / "sample_areas" / "paddock_with_dam.kml"
DB = CameraDatabase.load(use_user_file=False)
GEOD = Geod(ellps="WGS84")


# --- the oracle: the triangle of velocities, by bisection -------------------------------


def _air_needed(gs: float, track_deg: float, w_ms: float, from_deg: float) -> float:
    """|ground velocity - wind velocity|: the airspeed that gives ``gs`` along the track."""
    t = math.radians(track_deg)
    to = math.radians(from_deg + 180.0)
    ax = gs * math.sin(t) - w_ms * math.sin(to)
    ay = gs * math.cos(t) - w_ms * math.cos(to)
    return math.hypot(ax, ay)


def oracle_ground_speed(airframe: str, speed: float, top_air: float, w: float, frm: float, track: float) -> float:
    """Multirotor: ``speed`` over the ground if that takes no more than ``top_air``, else the
    fastest ground speed that does. Fixed wing: the ground speed whose airspeed is ``speed``
    (the larger root: flying forward)."""
    if airframe == "multirotor":
        if _air_needed(speed, track, w, frm) <= top_air:
            return speed
        target = top_air
    else:
        target = speed
    # the airspeed needed is convex in gs with its least at the tail wind's component; the
    # forward root lies above it
    lo = w * math.cos(math.radians(track - (frm + 180.0)))
    hi = lo + target + w + 1.0
    if _air_needed(lo, track, w, frm) > target:
        return 0.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _air_needed(mid, track, w, frm) <= target:
            lo = mid
        else:
            hi = mid
    return max(lo, 0.0)


@pytest.mark.parametrize("airframe", ["multirotor", "fixed-wing"])
@pytest.mark.parametrize("w,frm", [(0.0, 0.0), (5.0, 270.0), (9.0, 33.0), (12.0, 180.0)])
def test_ground_speed_is_the_triangle_of_velocities(airframe, w, frm):
    speed, top = 14.0, 16.0
    kin = Kinematics(Wind(w, frm), Airframe(airframe), speed, top)
    tracks = np.arange(0.0, 360.0, 7.5)
    got = kin.ground_speed(tracks)
    want = [oracle_ground_speed(airframe, speed, top, w, frm, t) for t in tracks]
    assert got == pytest.approx(want, abs=1e-6)
    # the airspeed flown never exceeds what the aircraft has
    assert np.all(kin.airspeed(tracks) <= (top if airframe == "multirotor" else speed) + 1e-9)
    if airframe == "fixed-wing" and w:
        # the crab: the nose points along the air velocity, the track along the ground's
        for t, gs, crab in zip(tracks, got, kin.crab_deg(tracks)):
            to = math.radians(frm + 180.0)
            ax = gs * math.sin(math.radians(t)) - w * math.sin(to)
            ay = gs * math.cos(math.radians(t)) - w * math.cos(to)
            nose = math.degrees(math.atan2(ax, ay))
            assert abs(((nose - t + 180.0) % 360.0 - 180.0) - crab) < 1e-6


def test_a_wind_is_read_as_a_weather_report_gives_it():
    assert parse_wind("8@270") == Wind(8.0, 270.0)
    assert parse_wind("8@W") == Wind(8.0, 270.0)
    assert parse_wind(" 5.5 @ nne ") == Wind(5.5, 22.5)
    # a west wind blows towards the east: a tail wind for a track to the east
    along, across = Wind(8.0, 270.0).components([90.0, 0.0])
    assert along[0] == pytest.approx(8.0) and across[1] == pytest.approx(8.0)
    for bad in ("8", "8@", "fast@W", "8@XYZ", "40@0", "8@400"):
        with pytest.raises(InputError):
            parse_wind(bad)


# --- plans in the wind ------------------------------------------------------------------


@pytest.fixture(scope="module")
def area():
    return SurveyArea.read(PADDOCK)


def _multirotor(area, wind=None, **kw):
    setup = ImagingSetup(DB.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    # the lattice's ends: every leg at the survey's airspeed, as the time oracle flies them
    kw.setdefault("dense_ends", False)
    return plan_survey(area, setup, PlanSettings(height_m=100.0, wind=wind, turn_s=0.0, **kw))


def _fixed_wing(area, wind=None, top=18.0, height=200.0, **kw):
    setup = ImagingSetup(DB.get("Sony a6000"), 20.0, epoch_s=1.0, long_side="along")
    settings = PlanSettings(
        height_m=height,
        wind=wind,
        airframe="fixed-wing",
        min_speed_ms=10.0,
        max_speed_ms=top,
        turn_s=0.0,
        endurance_min=40.0,
        height_warning_m=250.0,
        **kw,
    )
    return plan_survey(area, setup, settings)


def _legs(plan_file: Path):
    """(lon, lat) of the mission's path: home, its waypoints in order, home again."""
    m = json.loads(plan_file.read_text())["mission"]
    home_lat, home_lon, _ = m["plannedHomePosition"]
    pts = [(home_lon, home_lat)]
    speed = None
    for it in m["items"]:
        if it["command"] == 178:
            speed = it["params"][1]
        if it["command"] == 16:  # NAV_WAYPOINT
            pts.append((it["params"][5], it["params"][4]))
    pts.append((home_lon, home_lat))
    return pts, speed, m


def _photo_legs(plan_file: Path):
    """The legs flown with the distance trigger on: [(lon, lat) of a run's waypoints], speed."""
    m = json.loads(plan_file.read_text())["mission"]
    runs, on, speed, last = [], False, None, None
    for it in m["items"]:
        if it["command"] == 178:
            speed = it["params"][1]
        elif it["command"] == 206:
            on = it["params"][0] > 0
            if on:
                runs.append([last])
        elif it["command"] == 16:
            last = (it["params"][5], it["params"][4])
            if on:
                runs[-1].append(last)
    return [(r, speed) for r in runs]


def _oracle_time(pts, airframe, speed, top_air, wind: Wind) -> tuple[float, list[float]]:
    total, speeds = 0.0, []
    for (lon1, lat1), (lon2, lat2) in zip(pts[:-1], pts[1:]):
        az, _, d = GEOD.inv(lon1, lat1, lon2, lat2)
        if d < 1e-3:
            continue
        gs = oracle_ground_speed(airframe, speed, top_air, wind.speed_ms, wind.from_deg, az % 360.0)
        total += d / gs
        speeds.append(gs)
    return total, speeds


CASES = {
    # a Phantom into a 12 m/s wind: its 15 m/s airspeed cannot hold the survey speed upwind
    "multirotor 12@W": (_multirotor, Wind(12.0, 270.0), "multirotor"),
    "multirotor 9@NE": (_multirotor, Wind(9.0, 45.0), "multirotor"),
    "fixed wing 4@N": (_fixed_wing, Wind(4.0, 0.0), "fixed-wing"),
    "fixed wing 5@WSW": (_fixed_wing, Wind(5.0, 247.5), "fixed-wing"),
}


@pytest.fixture(scope="module")
def flown_in_the_wind(area, tmp_path_factory):
    out = {}
    for name, (make, wind, airframe) in CASES.items():
        plan = make(area, wind)
        d = tmp_path_factory.mktemp(name.replace(" ", "_").replace("@", "_"))
        write_outputs(plan, d, formats=["qgc", "wpl", "gpkg"])
        out[name] = (plan, d, wind, airframe)
    return out


def _written_paths(d: Path):
    """Each flight's path as the GeoPackage's flight_lines layer holds it, in lon/lat, and
    the time written beside it (min)."""
    import pyogrio
    from pyproj import Transformer

    gpkg = next(d.glob("*.gpkg"))
    df = pyogrio.read_dataframe(gpkg, layer="flight_lines")
    to_ll = Transformer.from_crs(df.crs, "EPSG:4326", always_xy=True)
    out = []
    for geom, minutes in zip(df.geometry, df["time_min"]):
        x, y = np.asarray(geom.coords)[:, 0], np.asarray(geom.coords)[:, 1]
        lon, lat = to_ll.transform(x, y)
        out.append((list(zip(lon, lat)), float(minutes)))
    return out


@pytest.mark.parametrize("name", sorted(CASES))
def test_flight_time_is_the_sum_of_the_legs_at_their_ground_speeds(flown_in_the_wind, name):
    plan, d, wind, airframe = flown_in_the_wind[name]
    files = sorted(d.glob("*.plan"))
    assert len(files) == len(plan.flights)
    for f in files:
        _, speed, m = _legs(f)
        assert m["vehicleType"] == (1 if airframe == "fixed-wing" else 2)
        assert m["items"][1]["params"][0] == (0 if airframe == "fixed-wing" else 1)  # airspeed / ground speed
        assert speed <= plan.speed_ms + 1e-9
    top = plan.settings.max_speed_ms  # the top airspeed: the top survey speed where none is given
    written = _written_paths(d)
    assert len(written) == len(plan.flights)
    calm = 0.0
    for (pts, minutes), flight in zip(written, plan.flights):
        want, _ = _oracle_time(pts, airframe, plan.speed_ms, top, wind)
        assert flight.time_s == pytest.approx(want, rel=0.02), name
        assert minutes * 60.0 == pytest.approx(want, rel=0.02), name
        calm += _oracle_time(pts, airframe, plan.speed_ms, top, Wind(0.0, 0.0))[0]
    # and the wind changed it: the same path in calm air takes another time
    assert abs(plan.flight_time_s - calm) > 0.01 * calm


@pytest.mark.parametrize("name", sorted(CASES))
def test_blur_is_within_its_limit_on_every_leg(flown_in_the_wind, name):
    plan, d, wind, airframe = flown_in_the_wind[name]
    s = plan.summary()
    gsd_min = s.gsd_cm_min / 100.0
    fastest = 0.0
    for f in sorted(d.glob("*.plan")):
        for pts, speed in _photo_legs(f):
            fastest = max(fastest, *_oracle_time(pts, airframe, speed, plan.settings.max_speed_ms, wind)[1])
    # every leg's ground speed (the photo legs' and the rest), within the printed shutter,
    # blurs at most blur_px; the tolerance is the legs' headings, geodesic here and from the
    # grid there (a hundredth of a degree)
    assert fastest * s.shutter_s / gsd_min <= plan.setup.blur_px * (1 + 1e-4)
    assert fastest <= s.ground_speed_max_ms + 0.01  # never faster than the summary says


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_promise_holds_as_flown_in_the_wind(flown_in_the_wind, name):
    plan, d, *_ = flown_in_the_wind[name]
    for ext in ("*.plan", "*.waypoints"):
        files = [p for p in sorted(d.glob(ext)) if not p.name.endswith("_fence.waypoints")]
        r = as_flown(plan, files, ext)
        assert r.promised >= 0.999, (name, ext, r.promised)


def test_a_calm_fixed_wing_plan_flown_downwind_drops_photos(area, tmp_path):
    """The control (ArduPilot #2571): planned for calm air, the tail wind outruns the camera."""
    calm = _fixed_wing(area, top=40.0, height=150.0)
    assert calm.speed_ms == pytest.approx(float(calm.figures.max_speed_ms), abs=0.01)  # at the trigger's limit
    write_outputs(calm, tmp_path, formats=["qgc"])
    files = sorted(tmp_path.glob("*.plan"))
    # a wind along the strips: every other line downwind
    windy = _fixed_wing(area, Wind(5.0, calm.azimuth_deg), top=40.0, height=150.0, azimuth_deg=calm.azimuth_deg)
    flown_calm = replace(calm, kinematics=replace(windy.kinematics, speed_ms=calm.speed_ms))
    r = as_flown(flown_calm, files, "qgc")
    assert r.promised < 0.9
    # planned for the wind, the same aircraft keeps it
    write_outputs(windy, tmp_path / "w", formats=["qgc"])
    assert as_flown(windy, sorted((tmp_path / "w").glob("*.plan")), "qgc").promised >= 0.999
    assert windy.speed_ms <= calm.speed_ms - 5.0 + 0.01  # slower by the tail wind


def test_a_fixed_wing_crab_turns_its_footprints_and_the_promise_counts_them(area, tmp_path):
    plan = _fixed_wing(area, Wind(4.0, 0.0))
    crab = plan.stations.crab_deg
    assert crab is not None and np.abs(crab).max() > 5.0
    # the written footprints are turned by it: each polygon's long side off the track
    fp = plan.footprints()
    c = np.asarray(fp[0].exterior.coords)
    side = math.degrees(math.atan2(c[2, 0] - c[1, 0], c[2, 1] - c[1, 1])) % 180.0  # along the track
    track = float(plan.stations.grid_heading_deg[0]) % 180.0
    off = abs((side - track + 90.0) % 180.0 - 90.0)
    assert off == pytest.approx(abs(float(crab[0])), abs=0.01)
    assert plan.coverage.promised == 1.0


def test_battery_split_by_the_power_the_wind_takes(area):
    calm = _multirotor(area, endurance_min=6.0)
    windy = _multirotor(area, Wind(12.0, 270.0), endurance_min=6.0)
    usable = 6.0 * 60.0 * (1 - windy.settings.reserve)
    assert len(windy.flights) >= len(calm.flights)
    for f in windy.flights:
        assert f.battery_s is not None and f.time_s - 1e-6 <= f.battery_s <= usable + 1e-6
    assert windy.summary().battery_min > windy.summary().flight_time_min


def test_the_azimuth_weighs_the_wind(area):
    """Into 12 m/s a Phantom slows upwind; across it, it holds its speed: the search takes the
    direction whose lines draw less battery, and the summary says why."""
    wind = Wind(12.0, 270.0)
    best = _multirotor(area, wind)
    along = _multirotor(area, wind, azimuth_deg=90.0)
    assert best.summary().battery_min <= along.summary().battery_min
    off = abs((best.azimuth_deg - 270.0 + 90.0) % 180.0 - 90.0)
    assert off > 45.0  # across the wind
    assert any("battery than one at right angles" in n for n in best.summary().notes)


def test_calm_air_is_the_plan_without_wind(area, tmp_path):
    a = _multirotor(area)
    b = _multirotor(area, Wind(0.0, 123.0))
    write_outputs(a, tmp_path / "a", formats=["qgc", "wpl", "gpkg", "kml", "csv"])
    write_outputs(b, tmp_path / "b", formats=["qgc", "wpl", "gpkg", "kml", "csv"])
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    for n in names:
        assert (tmp_path / "a" / n).read_bytes() == (tmp_path / "b" / n).read_bytes(), n
    assert "wind_ms" not in a.summary().to_dict()


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "flightplan_gis.cli", "plan", str(PADDOCK), *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
    )


@pytest.mark.slow
def test_wind_refusals_are_one_line(tmp_path):
    # the Mini 4 Pro is rated for 10.7 m/s (cameras.toml)
    r = _cli("--camera", "DJI Mini 4 Pro", "--height", "60", "--wind", "11@N", "--out", str(tmp_path / "o"))
    assert r.returncode == 2 and "10.7 m/s the aircraft is rated" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
    r = _cli("--camera", "DJI Phantom 4 RTK", "--height", "60", "--wind", "8 knots")
    assert r.returncode == 2 and "SPEED@FROM" in r.stderr
    r = _cli(
        "--camera", "Sony a6000", "--focal", "20", "--epoch", "1", "--height", "100", "--airframe", "fixed-wing",
        "--min-speed", "10", "--wind", "5@W",
    )  # fmt: skip
    assert r.returncode == 2 and "downwind a fixed wing gains" in r.stderr
    r = _cli("--camera", "Sony a6000", "--focal", "20", "--height", "200", "--airframe", "fixed-wing", "--format",
             "litchi", "--out", str(tmp_path / "l"))  # fmt: skip
    assert r.returncode == 2 and "not a fixed wing" in r.stderr


def test_a_fixed_wing_counts_the_crab_of_its_own_strips(area):
    """Along the wind a fixed wing does not crab: its footprints are counted whole; across it
    they are counted smaller by the crab those strips take (not the worst of any track)."""
    wind = Wind(4.0, 0.0)
    along = _fixed_wing(area, wind, azimuth_deg=0.0)
    across = _fixed_wing(area, wind, azimuth_deg=90.0)
    assert along.crab_slack_m == pytest.approx(0.0, abs=1e-9)
    assert np.abs(along.stations.crab_deg).max() < 0.01  # each station on its own meridian
    # the inscribed rectangle of the footprint turned by the strips' crab, computed here
    crab = math.radians(float(np.abs(across.stations.crab_deg).max()))
    a, b = 0.5 * float(across.figures.footprint_along_m), 0.5 * float(across.figures.footprint_across_m)
    # shrinking both half sides by e keeps the turned corners inside: the least such e
    lo, hi = 0.0, min(a, b)
    for _ in range(100):
        e = 0.5 * (lo + hi)
        ok = (a - e) * math.cos(crab) + (b - e) * math.sin(crab) <= a + 1e-12 and (a - e) * math.sin(crab) + (
            b - e
        ) * math.cos(crab) <= b + 1e-12
        lo, hi = (lo, e) if ok else (e, hi)
    assert across.crab_slack_m == pytest.approx(hi, abs=0.01)
    assert across.crab_slack_m > 5.0
    # the search weighs it: its pick takes no more images than the worse of the two
    best = _fixed_wing(area, wind)
    assert best.images <= max(along.images, across.images)


@pytest.mark.slow
def test_the_report_shows_the_wind_and_each_flight(area, tmp_path):
    from flightplan_gis.report import write_report

    plan = _multirotor(area, Wind(12.0, 270.0), endurance_min=6.0)
    files = write_report(plan, tmp_path)
    page = next(p for p in files if p.suffix == ".html").read_text(encoding="utf-8")
    assert "data-key='wind_ms'>12.0<" in page and "data-key='battery_min'" in page
    times = [float(t) for t in __import__("re").findall(r"data-key='time_min'>([0-9.]+)<", page)]
    assert times == pytest.approx([round(f.time_s / 60.0, 1) for f in plan.flights], abs=0.051)
    assert len(times) == len(plan.flights) > 1


def test_a_fixed_wings_missions_fly_its_track(area, tmp_path):
    """A fixed wing cannot turn off its track: its missions command no yaw, whatever side of
    its camera lies along the strip (a multirotor with the long side along is turned 90°)."""
    plan = _fixed_wing(area, Wind(4.0, 0.0))
    assert plan.setup.long_side == "along"
    write_outputs(plan, tmp_path, formats=["qgc", "wpl"])
    m = json.loads(next(tmp_path.glob("*.plan")).read_text())["mission"]
    assert not [it for it in m["items"] if it["command"] == 115]  # MAV_CMD_CONDITION_YAW
    assert all(it["params"][3] is None for it in m["items"] if it["command"] == 16)  # no yaw (param 4)
    rows = [r.split("\t") for r in next(tmp_path.glob("*.waypoints")).read_text().splitlines()[1:]]
    assert not [r for r in rows if int(r[3]) == 115]
    # the control: the same camera on a multirotor, long side along, is turned
    multi = plan_survey(area, plan.setup, replace(plan.settings, airframe="multirotor", wind=None))
    write_outputs(multi, tmp_path / "m", formats=["qgc", "wpl"])
    m = json.loads(next((tmp_path / "m").glob("*.plan")).read_text())["mission"]
    assert all(it["params"][3] is not None for it in m["items"] if it["command"] == 16)  # PX4: param 4
    rows = [r.split("\t") for r in next((tmp_path / "m").glob("*.waypoints")).read_text().splitlines()[1:]]
    assert [r for r in rows if int(r[3]) == 115]  # ArduPilot: a CONDITION_YAW
