"""After the flight: photo sets built from a plan's stations, written as DJI-like JPEGs
(attribute and element XMP in turn), checked against the promise; then with photos removed,
some 15 m too high, some tilted 20 degrees and some with a long exposure: the check finds
those gaps where those photos were and names their causes."""

import datetime as dt

import numpy as np
import pytest
import shapely

from flightplan_gis.check import check_photos
from flightplan_gis.photos import read_photo
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.helpers import area_from_metres, imaging_setup, rotated_rect
from tests.test_photos import _xmp, write_photo

HEIGHT = 25.0


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    area = area_from_metres(rotated_rect(300, 200, 0))
    setup = imaging_setup(long_side="across")
    # the thesis's base, no position error's slack: every photo left out or spoiled leaves a gap
    plan = plan_survey(area, setup, PlanSettings(height_m=HEIGHT, long_side="across", position_error_m=0.0))
    return area, setup, plan, tmp_path_factory.mktemp("photos")


def photos_of(flown, folder, change=None):
    """The plan's stations as JPEGs, one every base/speed seconds, nadir and heading the
    track; ``change(seq)`` gives XMP or exposure changes, or None to leave the photo out."""
    area, setup, plan, base = flown
    d = base / folder
    d.mkdir(exist_ok=True)
    st = plan.stations
    step = float(plan.figures.base_m) / plan.speed_ms
    t0 = dt.datetime(2026, 12, 14, 10, 0, 0)
    out = []
    for i in range(len(st)):
        seq = int(st.seq[i])
        fields = {
            "RelativeAltitude": f"+{HEIGHT:.2f}",
            "GimbalPitchDegree": "-90.0",
            "GimbalRollDegree": "0.0",
            "GimbalYawDegree": f"{(st.heading_deg[i] + 180) % 360 - 180:.2f}",
        }
        exposure = 1 / 2000
        c = change(seq) if change is not None else {}
        if c is None:
            continue
        fields.update(c.get("xmp", {}))
        exposure = c.get("exposure", exposure)
        when = (t0 + dt.timedelta(seconds=round((seq - 1) * step))).strftime("%Y:%m:%d %H:%M:%S")
        path = write_photo(
            d / f"P{seq:04d}.jpg", float(st.lat[i]), float(st.lon[i]), _xmp(fields, i % 2 == 0), exposure, when=when
        )
        out.append(read_photo(path))
    return out


@pytest.mark.slow
def test_the_plan_as_flown_keeps_the_promise(flown):
    area, setup, plan, _ = flown
    res = check_photos(photos_of(flown, "all"), area, setup, HEIGHT)
    assert len(res.photos) == plan.images and res.usable.all() and res.outside == 0
    assert res.promised == pytest.approx(plan.coverage.promised, abs=0.01) and res.promised > 0.99
    assert res.gaps == ()
    assert len(np.unique(res.strip)) == plan.strips
    assert np.allclose(res.gsd_m, plan.gsd_m) and res.blur_px.max() < 0.5


@pytest.mark.slow
def test_gaps_and_their_causes(flown):
    area, setup, plan, _ = flown
    st = plan.stations
    runs = {}
    for s, q in zip(st.strip, st.seq):
        runs.setdefault(int(s), []).append(int(q))
    mid = {s: v[len(v) // 2 - 3 : len(v) // 2 + 3] for s, v in runs.items()}  # six photos mid-strip
    # strips three apart (45 m, beyond the 37.5 m footprint): no point needs two of them
    removed, high, tilted, blurred = mid[2], mid[5], mid[8], mid[11]

    def change(seq):
        if seq in removed:
            return None
        if seq in high:
            return {"xmp": {"RelativeAltitude": f"+{HEIGHT + 15:.2f}"}}
        if seq in tilted:
            return {"xmp": {"GimbalPitchDegree": "-70.0"}}
        if seq in blurred:
            return {"exposure": 1 / 50}
        return {}

    res = check_photos(photos_of(flown, "faulty", change), area, setup, HEIGHT)
    assert res.promised < 0.99
    by_cause = {}
    for gap in res.gaps:
        by_cause.setdefault(gap.cause, []).append(gap.polygon)
    assert set(by_cause) == {"missing photos", "too_high", "tilted", "blurred"}, [g.cause for g in res.gaps]
    at = {
        s: shapely.MultiPoint(np.column_stack([st.x[np.isin(st.seq, v)], st.y[np.isin(st.seq, v)]]))
        for s, v in (("missing photos", removed), ("too_high", high), ("tilted", tilted), ("blurred", blurred))
    }
    for cause, gaps in by_cause.items():  # each gap lies where those photos were (or should have been)
        assert all(g.distance(at[cause]) < plan.figures.footprint_along_m for g in gaps), cause
    flagged = {p.path.split("/")[-1]: f for p, f in zip(res.photos, res.flags) if f}
    assert {int(n[1:5]) for n in flagged} == set(high) | set(tilted) | set(blurred)


@pytest.mark.slow
def test_over_a_dem_the_footprints_meet_the_ground(tmp_path):
    """A terrain-following plan over the hill, flown as photos: placed over the DEM from the
    take-off point's ground and their height above it (or by DJI's AbsoluteAltitude alone),
    their footprints equal tests/raycast.py's independent ray cast, and the plan keeps the
    promise."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.terrain import Dem
    from tests import raycast
    from tests.conftest import SAMPLES

    hill = SurveyArea.read(SAMPLES / "hill_site.geojson")
    dem = Dem.open(SAMPLES / "hill_dem.tif", hill.utm, hill.utm_epsg)
    c = hill.utm.centroid
    home = tuple(float(v[0]) for v in hill.lonlat([c.x - 200], [c.y - 150]))
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mavic 3 Enterprise"), 12.29, long_side="across")
    plan = plan_survey(
        hill, setup, PlanSettings(height_m=60, dem=dem, terrain="follow", home_lonlat=home, long_side="across")
    )
    st = plan.stations
    # DJI writes AbsoluteAltitude above the WGS84 ellipsoid: the DEM's heights plus the geoid's
    # undulation (EGM96; tests/test_geoid.py checks it against the NGA's values and PROJ)
    from flightplan_gis.geoid import undulation

    ellipsoidal = st.alt_amsl_m + undulation(st.lon, st.lat)
    photos = []
    for i in range(len(st)):
        fields = {
            "RelativeAltitude": f"{st.alt_rel_home_m[i]:+.3f}",
            "AbsoluteAltitude": f"{ellipsoidal[i]:+.3f}",
            "GimbalPitchDegree": "-90.0",
            "GimbalYawDegree": f"{(st.heading_deg[i] + 180) % 360 - 180:.3f}",
        }
        when = (dt.datetime(2026, 12, 14, 9) + dt.timedelta(seconds=2 * i)).strftime("%Y:%m:%d %H:%M:%S")
        photos.append(
            read_photo(
                write_photo(
                    tmp_path / f"P{i:04d}.jpg",
                    float(st.lat[i]),
                    float(st.lon[i]),
                    _xmp(fields, i % 2 == 0),
                    1 / 2000,
                    when=when,
                )
            )
        )
    res = check_photos(photos, hill, setup, 60.0, dem=dem, home_ground_m=plan.home_ground_m)
    assert res.usable.all() and res.promised > 0.995
    assert np.allclose(res.height_m, 60.0, atol=setup.at(60.0).footprint_along_m * 0.2)
    grid = raycast.from_raster(SAMPLES / "hill_dem.tif", hill.utm_epsg)
    cam = setup.camera
    order = np.argsort([p.path for p in res.photos])  # the photos in station order
    grid_heading = (st.heading_deg - hill.convergence_at(st.lon, st.lat)) % 360.0
    # long side across the strip: the image's height lies along it
    theirs = raycast.footprints(
        st.x, st.y, st.alt_amsl_m, grid_heading, cam.sensor_height_mm / 2 / 12.29, cam.sensor_width_mm / 2 / 12.29, grid
    )
    ours = res.footprints[order]
    off = shapely.area(shapely.symmetric_difference(ours, theirs)) / shapely.area(theirs)
    assert off.max() < 0.005, off.max()
    # without the take-off point's ground, DJI's AbsoluteAltitude less the RelativeAltitude
    # places the take-off, brought from the ellipsoid to the DEM's heights: the same footprints
    by_abs = check_photos(photos, hill, setup, 60.0, dem=dem)
    assert shapely.equals_exact(by_abs.footprints, res.footprints, tolerance=0.01).all()
    assert by_abs.promised == res.promised
    assert "above the WGS84 ellipsoid, less EGM96's geoid undulation +25.7 m" in by_abs.heights
    assert "take-off point's ground, 128.0 m" in res.heights and "above sea level" in res.heights
    # the control: the same DEM declared above the ellipsoid takes the AbsoluteAltitude as it
    # is, and the cameras come out the undulation higher above the same ground
    from pyproj import CRS

    on_ellipsoid = Dem.from_array(dem.data, dem.transform, CRS.from_wkt(dem.crs_wkt).to_3d().to_wkt())
    assert on_ellipsoid.datum[0] == "ellipsoid"
    high = check_photos(photos, hill, setup, 60.0, dem=on_ellipsoid)
    assert abs(np.median(high.height_m - by_abs.height_m) - 25.7) < 0.5
    # the same photos without the DEM: the level ground is said to be an assumption
    level = check_photos(photos, hill, setup, 60.0, home_ground_m=plan.home_ground_m)
    assert any("give the DEM" in w for w in level.warnings) and not any("give the DEM" in w for w in res.warnings)


@pytest.mark.slow
def test_what_could_not_be_checked_is_said(flown):
    """Photos without a time or a gimbal yaw are still checked, and the result says what was
    assumed: no blur without times, footprints along the track without a yaw."""
    import dataclasses

    photos = photos_of(flown, "assumed")
    photos = [
        dataclasses.replace(p, time=None) if i < 4 else dataclasses.replace(p, yaw_deg=None) if i < 10 else p
        for i, p in enumerate(photos)
    ]
    area, setup, plan, _ = flown
    res = check_photos(photos, area, setup, HEIGHT)
    said = " | ".join(res.warnings)
    assert f"motion blur not checked for 4 of {len(photos)} photos: 4 have no time" in said
    assert f"6 of {len(photos)} photos record no gimbal yaw" in said
    assert res.blur_px[np.isin([p.path for p in res.photos], [p.path for p in photos[:4]])].max() == 0.0


@pytest.mark.slow
def test_a_crosshatch_flight_keeps_the_promise_in_each_pass(tmp_path):
    """A crosshatch plan flown whole keeps the promise in both passes; without its second
    pass, the check that knows it was a crosshatch flight finds the whole area short, while
    counted as one pass it would pass."""
    area = area_from_metres(rotated_rect(160, 120, 0))
    setup = imaging_setup(long_side="across")
    plan = plan_survey(area, setup, PlanSettings(height_m=HEIGHT, long_side="across", crosshatch=True))
    st = plan.stations
    photos = []
    for i in range(len(st)):
        fields = {
            "RelativeAltitude": f"+{HEIGHT:.2f}",
            "GimbalPitchDegree": "-90.0",
            "GimbalYawDegree": f"{(st.heading_deg[i] + 180) % 360 - 180:.2f}",
        }
        when = (dt.datetime(2026, 12, 14, 9) + dt.timedelta(seconds=2 * i)).strftime("%Y:%m:%d %H:%M:%S")
        photos.append(
            read_photo(
                write_photo(
                    tmp_path / f"P{i:04d}.jpg",
                    float(st.lat[i]),
                    float(st.lon[i]),
                    _xmp(fields, False),
                    1 / 2000,
                    when=when,
                )
            )
        )
    whole = check_photos(photos, area, setup, HEIGHT, crosshatch=True)
    assert whole.promised == pytest.approx(plan.coverage.promised, abs=0.01) and whole.promised > 0.99
    first = [p for p, n in zip(photos, st.pass_no) if n == 1]
    assert 0 < len(first) < len(photos)
    half = check_photos(first, area, setup, HEIGHT, crosshatch=True)
    assert half.promised < 0.01 and {g.cause for g in half.gaps} == {"missing photos"}
    assert check_photos(first, area, setup, HEIGHT).promised > 0.99


@pytest.mark.slow
def test_a_crabbed_flight_is_still_its_strips(tmp_path):
    """Long side along the strip on a drone whose camera is fixed to its body: the aircraft
    flies crabbed, its yaw (FlightYawDegree) a quarter turn off the track. The strips come
    from the track, so the check finds the plan's strips and keeps the promise; taken from
    the aircraft's yaw, every leg looked like a turn (945 one-photo strips, 0 % kept)."""
    area = area_from_metres(rotated_rect(300, 200, 0))
    setup = imaging_setup(long_side="along")
    plan = plan_survey(area, setup, PlanSettings(height_m=HEIGHT, long_side="along"))
    st = plan.stations
    photos = []
    for i in range(len(st)):
        yaw = f"{(st.heading_deg[i] + 90 + 180) % 360 - 180:.2f}"
        fields = {
            "RelativeAltitude": f"+{HEIGHT:.2f}",
            "GimbalPitchDegree": "-90.0",
            "FlightYawDegree": yaw,
            **({"GimbalYawDegree": yaw} if i % 2 else {}),
        }  # half of them with the aircraft's yaw alone
        when = (dt.datetime(2026, 12, 14, 9) + dt.timedelta(seconds=2 * i)).strftime("%Y:%m:%d %H:%M:%S")
        photos.append(
            read_photo(
                write_photo(
                    tmp_path / f"P{i:04d}.jpg",
                    float(st.lat[i]),
                    float(st.lon[i]),
                    _xmp(fields, False),
                    1 / 2000,
                    when=when,
                )
            )
        )
    res = check_photos(photos, area, setup, HEIGHT)
    assert len(np.unique(res.strip)) == plan.strips
    assert res.promised == pytest.approx(plan.coverage.promised, abs=0.01) and res.promised > 0.99
    assert not any("yaw" in w for w in res.warnings)
