"""``flightplan check`` end to end: a plan written by ``flightplan plan``, its stations flown
as DJI-like JPEGs (Mavic 3 Enterprise EXIF, attribute and element XMP in turn), some photos
left out and some 15 m too high; the check names those gaps, counts planned versus taken per
strip, and ``--reflight`` writes a plan that keeps the promise over the gaps, counted
independently (tests/independent.py) from the footprints it wrote. Bad input: one line,
exit 2, nothing written."""

import datetime as dt
import json

import numpy as np
import pyogrio
import pytest
import shapely
from lxml import etree

from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process as run
from tests.independent import promise_share
from tests.test_photos import _xmp, write_photo

HEIGHT = 80.0
AREA = SAMPLES / "paddock_with_dam.geojson"


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    base = tmp_path_factory.mktemp("check_cli")
    r = run(
        "plan",
        AREA,
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        HEIGHT,
        "--out",
        base / "plan",
        "--format",
        "gpkg",
    )
    assert r.returncode == 0, r.stderr
    gpkg = base / "plan" / "paddock_with_dam.gpkg"
    st = pyogrio.read_dataframe(gpkg, layer="camera_stations")
    summary = pyogrio.read_dataframe(gpkg, layer="plan_summary")
    long_side = dict(zip(summary.key, summary.value))["long_side"]
    # the camera's yaw: the image's top along the heading, or a quarter turn when the plan
    # puts the sensor's long side (the image's width) along the strip
    st["camera_yaw"] = st.heading_deg + (90.0 if long_side == "along" else 0.0)
    return base, gpkg, st


def fly(planned, folder, change=lambda seq: {}):
    """The plan's stations as photos, 2 s apart; ``change(seq)`` returns XMP changes, or None
    to leave the photo out."""
    base, _, st = planned
    d = base / folder
    d.mkdir()
    t0 = dt.datetime(2026, 12, 14, 9, 0, 0)
    for i, row in enumerate(st.itertuples()):
        c = change(int(row.seq))
        if c is None:
            continue
        fields = {
            "RelativeAltitude": f"+{HEIGHT:.2f}",
            "GimbalPitchDegree": "-90.0",
            "GimbalRollDegree": "0.0",
            "GimbalYawDegree": f"{(row.camera_yaw + 180) % 360 - 180:.2f}",
            **c,
        }
        when = (t0 + dt.timedelta(seconds=2 * int(row.seq))).strftime("%Y:%m:%d %H:%M:%S")
        write_photo(d / f"DJI_{int(row.seq):04d}.JPG", row.lat, row.lon, _xmp(fields, i % 2 == 1), 1 / 2000, when=when)
    return d


def middle(st, strips, half_m=40.0):
    """The stations of these strips within ``half_m`` along the strips of the area's middle.
    Two neighbouring strips, since with 60 % side overlap every point is seen from two or
    three strips: one strip's photos alone are not missed."""
    x, y = st.geometry.x.to_numpy(), st.geometry.y.to_numpy()
    az = np.radians(97.5)  # about the plan's strips (checked below)
    along = (x - x.mean()) * np.sin(az) + (y - y.mean()) * np.cos(az)
    return set(int(q) for q in st.seq.to_numpy()[np.isin(st.strip.to_numpy(), strips) & (np.abs(along) < half_m)])


def test_the_plan_as_flown(planned):
    base, gpkg, st = planned
    d = fly(planned, "all")
    r = run("check", d, "--area", AREA, "--plan", gpkg, "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["photos"] == len(st) and out["usable"] == len(st) and out["skipped"] == 0
    assert out["promised_pct"] > 99.9 and out["gaps"] == 0 and out["outside_area"] == 0
    assert all(s["planned"] == s["taken"] for s in out["per_strip"])
    assert out["planned_gsd_cm"] == pytest.approx(out["gsd_cm_median"], rel=1e-3)
    # nothing else had to be assumed: the photos' whole-second times are judged per strip
    assert [w for w in out["warnings"] if "whole seconds" not in w] == []
    assert not [w for w in out["warnings"] if "not judged" in w]


@pytest.mark.slow
def test_gaps_causes_per_strip_and_reflight(planned, tmp_path):
    base, gpkg, st = planned
    removed, high = middle(st, [3, 4]), middle(st, [7, 8])
    assert 6 <= len(removed) <= 10 and 6 <= len(high) <= 10
    d = fly(
        planned,
        "faulty",
        lambda q: None if q in removed else {"RelativeAltitude": f"+{HEIGHT + 15:.2f}"} if q in high else {},
    )
    out_dir = tmp_path / "out"
    r = run("check", d, "--area", AREA, "--plan", gpkg, "--out", out_dir, "--reflight", "--format", "gpkg,kml")
    assert r.returncode == 0, r.stderr
    assert "short: strip 3 " in r.stdout and " strip 4 " in r.stdout and "Gaps" in r.stdout
    assert "give the DEM" not in r.stderr  # photos too high are flagged, not taken for hilly ground
    gaps = pyogrio.read_dataframe(out_dir / "check.gpkg", layer="gaps")
    assert set(gaps["cause"]) == {"missing photos", "too_high"}
    fps = pyogrio.read_dataframe(out_dir / "check.gpkg", layer="photo_footprints")
    assert len(fps) == len(st) - len(removed) and set(fps.loc[fps["faults"] != "", "file"]) == {
        f"DJI_{q:04d}.JPG" for q in high
    }
    # the reflight, read back and counted without the planner: the promise over every gap
    again = pyogrio.read_dataframe(out_dir / "paddock_with_dam_reflight.gpkg", layer="footprints")
    union = shapely.union_all(gaps.geometry.values)
    share, _ = promise_share(union, again.geometry.values, again["strip"], again["pass"], 0.8, 0.6, points=20_000)
    assert share > 0.999
    assert len(again) < len(st) / 2  # the gaps alone, not the area again
    # the report says what the GeoPackage says
    import re

    page = (out_dir / "check_report.html").read_text(encoding="utf-8")
    summary = pyogrio.read_dataframe(out_dir / "check.gpkg", layer="check_summary")
    said = dict(zip(summary.key, summary.value))
    assert re.search(r"data-key='promised_pct'>([\d.]+)<", page).group(1) == f"{float(said['promised_pct']):.2f}"
    causes = re.findall(r"data-key='gap\d+_cause'>([^<]+)<", page)
    assert sorted(causes) == sorted(gaps["cause"]) and "<img alt='gap map' src='data:image/png;base64," in page
    assert re.search(r"data-key='strip3_taken'>(\d+)<", page).group(1) == str(
        int((st.strip == 3).sum()) - len([q for q in removed if int(st.strip[st.seq == q].iloc[0]) == 3])
    )


def test_check_kml_is_valid_kml(planned, tmp_path):
    base, gpkg, st = planned
    removed = middle(st, [5, 6])
    d = fly(planned, "for_kml", lambda q: None if q in removed else {})
    r = run("check", d, "--area", AREA, "--camera", "DJI Mavic 3 Enterprise", "--height", HEIGHT, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    parser = etree.XMLParser(no_network=True)
    schema = etree.XMLSchema(etree.parse(str(SAMPLES.parent / "tests" / "data" / "kml22" / "kml_plus_gx.xsd"), parser))
    doc = etree.parse(str(tmp_path / "check.kml"))
    assert schema.validate(doc), schema.error_log.last_error
    names = [e.text for e in doc.iter("{http://www.opengis.net/kml/2.2}name")]
    assert any(n.startswith("gap: missing photos") for n in names)


def test_a_photo_without_gps_is_listed_and_skipped(planned, tmp_path):
    base, gpkg, st = planned
    d = fly(planned, "one_without_gps")
    write_photo(d / "NOGPS.JPG", 0, 0, gps=False)
    (d / "broken.jpg").write_bytes(b"not a jpeg")
    r = run("check", d, "--area", AREA, "--plan", gpkg)
    assert r.returncode == 0, r.stderr
    assert "skipped NOGPS.JPG: no GPS position" in r.stderr and "skipped broken.jpg: not a readable image" in r.stderr
    assert f"{len(st)} read, 2 skipped" in r.stdout


@pytest.mark.parametrize(
    "case, needle",
    [
        ("empty", "has no photos"),
        ("unknown_camera", "cannot tell the camera"),
        ("reflight_no_out", "--reflight writes a plan"),
        ("all_unreadable", "none of the 1 photos"),
        ("not_a_plan", "is not a plan GeoPackage"),
    ],
)
def test_bad_input_one_line_exit_2_nothing_written(planned, tmp_path, case, needle):
    d = tmp_path / "photos"
    d.mkdir()
    args = []
    if case == "unknown_camera":
        write_photo(d / "a.jpg", -32.74, 151.55, model="NoSuchCam")
    if case == "reflight_no_out":
        write_photo(d / "a.jpg", -32.74, 151.55)
        args = ["--reflight"]
    if case == "all_unreadable":
        (d / "x.jpg").write_bytes(b"\xff\xd8 not really")
    if case == "not_a_plan":
        write_photo(d / "a.jpg", -32.74, 151.55)
        args = ["--plan", AREA]
    out = tmp_path / "out"
    where = [] if case == "reflight_no_out" else ["--out", out]
    r = run("check", d, "--area", AREA, *where, *args)
    assert r.returncode == 2, r.stdout
    assert needle in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.slow
def test_the_reflight_of_a_terrain_plan_follows_the_terrain(tmp_path):
    """A terrain-following plan over the hill: the reflight needs the plan's DEM (refused in
    one line without it, nothing written) and then follows the terrain at the plan's height
    above the ground, from the plan's take-off point."""
    hill, dem, home = SAMPLES / "hill_site.geojson", SAMPLES / "hill_dem.tif", "-32.8945,151.5405"
    r = run(
        "plan",
        hill,
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        60,
        "--dem",
        dem,
        "--terrain",
        "follow",
        "--home",
        home,
        "--out",
        tmp_path / "plan",
        "--format",
        "gpkg",
    )
    assert r.returncode == 0, r.stderr
    gpkg = tmp_path / "plan" / "hill_site.gpkg"
    st = pyogrio.read_dataframe(gpkg, layer="camera_stations")
    summary = pyogrio.read_dataframe(gpkg, layer="plan_summary")
    turn = 90.0 if dict(zip(summary.key, summary.value))["long_side"] == "along" else 0.0
    x = st.geometry.x.to_numpy()  # the strips run east-west (azimuth 90.8 deg): x is along them
    gone = np.isin(st.strip, [6, 7]) & (np.abs(x - x.mean()) < 60)
    d = tmp_path / "photos"
    d.mkdir()
    t0 = dt.datetime(2026, 12, 14, 9)
    for i, row in enumerate(st.itertuples()):
        if gone[i]:
            continue
        fields = {
            "RelativeAltitude": f"{row.alt_rel_home_m:+.2f}",
            "GimbalPitchDegree": "-90.0",
            "GimbalYawDegree": f"{(row.heading_deg + turn + 180) % 360 - 180:.2f}",
        }
        write_photo(
            d / f"DJI_{i:04d}.JPG",
            row.lat,
            row.lon,
            _xmp(fields, False),
            1 / 2000,
            when=(t0 + dt.timedelta(seconds=2 * i)).strftime("%Y:%m:%d %H:%M:%S"),
        )
    out = tmp_path / "out"
    r = run("check", d, "--area", hill, "--plan", gpkg, "--out", out, "--reflight")
    assert r.returncode == 2 and "give the same --dem for the reflight" in r.stderr
    assert not out.exists() or not any(out.iterdir())
    r = run("check", d, "--area", hill, "--plan", gpkg, "--dem", dem, "--home", home, "--out", out, "--reflight")
    assert r.returncode == 0, r.stderr
    assert "Gaps          " in r.stdout and "missing photos" in r.stdout and "Flagged       0 too high" in r.stdout
    again = pyogrio.read_dataframe(out / "hill_site_reflight.gpkg", layer="camera_stations")
    assert len(again) > 0 and np.allclose(again.height_agl_m, 60.0, atol=6.0)  # the follow mode's 5 m tolerance
    assert again.alt_amsl_m.max() - again.alt_amsl_m.min() > 5  # it climbs with the ground
    lines = pyogrio.read_dataframe(out / "hill_site_reflight.gpkg", layer="flight_lines")
    first = lines.to_crs(4326).geometry.iloc[0].coords[0]
    assert first[0] == pytest.approx(151.5405, abs=1e-6) and first[1] == pytest.approx(-32.8945, abs=1e-6)


@pytest.mark.slow
def test_the_share_kept_is_counted_again_without_the_check(planned, tmp_path):
    """The check's promise share, counted independently (tests/independent.py, an STRtree
    over points) from the footprints it wrote: the usable photos, their strips, the area."""
    base, gpkg, st = planned
    removed, high = middle(st, [3, 4]), middle(st, [7, 8])
    d = fly(
        planned,
        "recount",
        lambda q: None if q in removed else {"RelativeAltitude": f"+{HEIGHT + 15:.2f}"} if q in high else {},
    )
    r = run("check", d, "--area", AREA, "--plan", gpkg, "--out", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    said = json.loads(r.stdout)["promised_pct"] / 100
    fps = pyogrio.read_dataframe(tmp_path / "check.gpkg", layer="photo_footprints")
    area = pyogrio.read_dataframe(tmp_path / "check.gpkg", layer="survey_area").geometry.iloc[0]
    ok = fps[fps["usable"] == 1]
    share, _ = promise_share(area, ok.geometry.values, ok["strip"], np.ones(len(ok)), 0.8, 0.6)
    assert 0.5 < said < 0.99 and share == pytest.approx(said, abs=0.01)
