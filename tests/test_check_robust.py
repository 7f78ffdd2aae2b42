"""The photo check on folders as they come off a card, as classes: copies of photos, a shot
on the ground or at the horizon, impossible altitudes and unreadable EXIF numbers are left
out by name, never a traceback and never a wrong verdict. The verdict with copies is held
against the same folder without them."""

import json
import shutil
import subprocess
import sys

import pytest
from PIL import Image
from PIL.TiffImagePlugin import IFDRational

from tests.conftest import ROOT, SAMPLES
from tests.test_photos import _xmp, write_photo

RUN = [sys.executable, "-m", "flightplan_gis"]
AREA = SAMPLES / "quarry_l_shape.geojson"


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """The quarry flown by the simulator from its plan (Mavic 3 Enterprise, 80 m)."""
    base = tmp_path_factory.mktemp("flown")
    subprocess.run(
        RUN
        + [
            "plan",
            str(AREA),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "80",
            "--out",
            str(base / "plan"),
            "--format",
            "gpkg",
        ],
        check=True,
        capture_output=True,
    )
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "simulate_photos.py"),
            str(base / "plan" / "quarry_l_shape.gpkg"),
            str(base / "photos"),
        ],
        check=True,
        capture_output=True,
    )
    return base / "photos"


def check(folder):
    r = subprocess.run(RUN + ["check", str(folder), "--area", str(AREA), "--json"], capture_output=True, text=True)
    return r, (json.loads(r.stdout) if r.returncode == 0 else None)


@pytest.mark.slow
def test_copies_and_odd_shots_are_left_out_by_name(flown, tmp_path):
    _, base = check(flown)
    folder = tmp_path / "card"
    shutil.copytree(flown, folder)
    originals = sorted(folder.glob("*.JPG"))
    for p in originals:  # what a second import from the card leaves
        shutil.copyfile(p, p.with_name(p.stem + " (1)" + p.suffix))
    first = Image.open(originals[0]).getexif().get_ifd(0x8825)
    lat = first[2][0] + first[2][1] / 60 + first[2][2] / 3600
    lon = first[4][0] + first[4][1] / 60 + first[4][2] / 3600
    lat, lon = (-lat if first[1] == "S" else lat), (-lon if first[3] == "W" else lon)
    write_photo(
        folder / "ZZ_level.JPG",
        lat,
        lon,
        _xmp({"RelativeAltitude": "+80.0", "GimbalPitchDegree": "0.0", "GimbalYawDegree": "10.0"}, True),
        when="2026:12:14 11:00:00",
    )
    write_photo(
        folder / "ZZ_ground.JPG",
        lat,
        lon,
        _xmp({"RelativeAltitude": "+0.0", "GimbalPitchDegree": "-90.0"}, True),
        when="2026:12:14 08:00:00",
    )
    r, got = check(folder)
    assert r.returncode == 0, r.stderr
    assert got["promised_pct"] == pytest.approx(base["promised_pct"], abs=0.01)
    assert got["strips"] == base["strips"] and got["usable"] == base["usable"]
    why = {s["file"]: s["why"] for s in got["skipped_files"]}
    assert sum("a copy of" in w for w in why.values()) == len(originals)
    assert "sees the horizon" in why["ZZ_level.JPG"] and "at or below the take-off" in why["ZZ_ground.JPG"]


def test_impossible_altitudes_are_refused_in_one_line(tmp_path):
    folder = tmp_path / "below"
    folder.mkdir()
    for k in range(4):
        write_photo(
            folder / f"P{k}.JPG",
            -33.7 - 0.0003 * k,
            151.1,
            _xmp({"RelativeAltitude": "-55.0"}, True),
            when=f"2026:12:14 10:00:0{k}",
        )
    r = subprocess.run(RUN + ["check", str(folder), "--area", str(AREA)], capture_output=True, text=True)
    assert r.returncode == 2 and "at or below the take-off point" in r.stderr
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "gps, why",
    [
        ({1: "N", 2: (45.0, 30.5), 3: "E", 4: (15.0, 0.0, 0.0)}, "2 value(s)"),
        (
            {1: "N", 2: (IFDRational(45, 1), IFDRational(1, 0), IFDRational(0, 1)), 3: "E", 4: (15.0, 0.0, 0.0)},
            "cannot be read",
        ),
        ({1: "N", 2: (95.0, 0.0, 0.0), 3: "E", 4: (15.0, 0.0, 0.0)}, "off the globe"),
    ],
)
def test_unreadable_gps_numbers_skip_the_photo_by_name(tmp_path, gps, why):
    from flightplan_gis.errors import InputError
    from flightplan_gis.photos import read_photos

    folder = tmp_path / "odd"
    folder.mkdir()
    good = write_photo(folder / "good.JPG", 45.5, 15.0)
    im = Image.new("RGB", (32, 24))
    exif = Image.Exif()
    exif[0x8825] = gps
    im.save(folder / "odd.JPG", exif=exif)
    try:
        photos, skipped = read_photos(folder)
    except InputError as exc:  # pragma: no cover - the good photo keeps the folder checkable
        pytest.fail(str(exc))
    assert [p.path for p in photos] == [str(good)]
    assert skipped and skipped[0][0] == "odd.JPG" and why in skipped[0][1], skipped


@pytest.mark.slow
def test_the_check_needs_no_interval_and_says_gaps_in_its_exit_code(flown, tmp_path):
    """A Phantom 4 RTK's photos are checked without --plan (its 2.5 s minimum interval is not
    broken by a default 2 s nobody asked for); --exit-code exits 1 on gaps, 0 without; a
    reflight in every format leaves out what the camera cannot fly, with a note."""
    import shutil

    folder = tmp_path / "p4"
    folder.mkdir()
    for p in sorted(flown.glob("*.JPG"))[:40]:
        shutil.copyfile(p, folder / p.name)
    base = RUN + ["check", str(folder), "--area", str(AREA), "--camera", "DJI Phantom 4 RTK", "--focal", "8.8"]
    r = subprocess.run(base, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr  # the gaps of 40 photos, yet 0 without --exit-code
    r = subprocess.run(base + ["--exit-code"], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    r = subprocess.run(
        base + ["--out", str(tmp_path / "o"), "--reflight", "--format", "all"], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert "no DJI WPML mission written" in r.stderr and list((tmp_path / "o").glob("*.plan"))
    full = subprocess.run(
        RUN + ["check", str(flown), "--area", str(AREA), "--exit-code"], capture_output=True, text=True
    )
    assert full.returncode == 0, full.stderr  # the whole simulated flight keeps the promise


def test_a_void_or_null_gps_fix_skips_the_photo(tmp_path):
    from flightplan_gis.photos import read_photos

    folder = tmp_path / "fix"
    folder.mkdir()
    write_photo(folder / "good.JPG", 45.5, 15.0)
    for name, gps in (
        ("void.JPG", {1: "N", 2: (45.0, 30.0, 0.0), 3: "E", 4: (15.0, 0.0, 0.0), 9: "V"}),
        ("null.JPG", {1: "N", 2: (0.0, 0.0, 0.0), 3: "E", 4: (0.0, 0.0, 0.0)}),
    ):
        exif = Image.Exif()
        exif[0x8825] = gps
        Image.new("RGB", (32, 24)).save(folder / name, exif=exif)
    photos, skipped = read_photos(folder)
    why = dict(skipped)
    assert [p.path.split("/")[-1] for p in photos] == ["good.JPG"]
    assert "void" in why["void.JPG"] and "0, 0" in why["null.JPG"]


def test_micasense_models_are_known_by_their_exif_names(db):
    for model in ("RedEdge", "RedEdge-M", "RedEdge-MX"):
        assert db.identify("MicaSense", model).name == "MicaSense RedEdge"
