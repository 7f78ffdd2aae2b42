"""The photo check on every maker's photos, and no verdict on photos it did not see.

Real photos of nine more cameras (senseFly, DJI's XT S, H20T and X3, MicaSense's RedEdge,
RedEdge-M and Altum, FLIR's Duo Pro R, Workswell's WIRIS; their sources and licences in
``tests/data/real_photos/NEW_SOURCES.md``) held to ExifTool 12.57's reading of the original
files (``exiftool_new.json``, not this project's reader); and known defects on photos the
test writes itself where no public photo shows them (DJI's Mini 2 and 3, a senseFly
compact's XMP, damaged copies, a hostile XMP, whole-second times)."""

from __future__ import annotations

import datetime as dt
import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from flightplan_gis.camera import CameraDatabase
from flightplan_gis.check import as_taken, check_photos
from flightplan_gis.check.photos import speeds
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.photos import image_damage, read_photo, read_photos, screen
from tests.test_photos import add_xmp, write_photo
from tests.test_real_photos import area_around, tilt_of

DATA = Path(__file__).parent / "data" / "real_photos"
EXIFTOOL = json.loads((DATA / "exiftool_new.json").read_text())
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"


def unpack(name: str, folder: Path) -> Path:
    out = folder / name.removesuffix(".gz")
    out.write_bytes(gzip.decompress((DATA / name).read_bytes()))
    return out


def _tag(want: dict, *names):
    for n in names:
        if n in want:
            return want[n]
    return None


READABLE = sorted(n for n in EXIFTOOL if not n.startswith("flir_duopror"))


@pytest.mark.parametrize("name", READABLE)
def test_the_reader_reads_what_exiftool_reads(name, tmp_path):
    want = EXIFTOOL[name]
    p = read_photo(unpack(name, tmp_path))
    assert p.model == want["IFD0:Model"] and p.make == want.get("IFD0:Make", "")
    lat, lon = _tag(want, "Composite:GPSLatitude", "GPS:GPSLatitude"), _tag(want, "Composite:GPSLongitude")
    lon = lon if lon is not None else want["GPS:GPSLongitude"]
    assert (p.lat, p.lon) == (pytest.approx(lat, abs=1e-7), pytest.approx(lon, abs=1e-7))
    alt = want["GPS:GPSAltitude"] * (-1 if want.get("GPS:GPSAltitudeRef") == 1 else 1)
    # (Workswell writes the ref as the text "m", which ExifTool takes for "below sea level";
    # the ref is a byte, 0 or 1: a text is no ref, and the altitude is above)
    assert p.gps_alt_m == pytest.approx(alt, abs=1e-3)
    assert p.focal_mm == pytest.approx(want["ExifIFD:FocalLength"], abs=1e-6)
    when = dt.datetime.strptime(want["ExifIFD:DateTimeOriginal"], "%Y:%m:%d %H:%M:%S")
    assert p.time.replace(microsecond=0) == when
    rel = _tag(want, "XMP-drone-dji:RelativeAltitude", "XMP-DJI:RelativeAltitude")
    assert p.rel_alt_m == (None if rel is None else pytest.approx(float(rel), abs=1e-6))
    pitch = _tag(want, "XMP-drone-dji:GimbalPitchDegree", "XMP-DJI:GimbalPitchDegree")
    if pitch is not None:
        yaw = _tag(want, "XMP-drone-dji:GimbalYawDegree", "XMP-DJI:GimbalYawDegree")
        assert (p.attitude_from, p.pitch_deg, p.yaw_deg) == ("gimbal", float(pitch), float(yaw))
    band = _tag(want, "XMP-Camera:BandName", "XMP-DJI:BandName")
    if band is not None and "XMP-Camera:BandName" in want:
        assert p.band == band


def test_a_sensefly_photo_looks_where_the_aircraft_attitude_says(tmp_path):
    """senseFly's thermoMAP: its namespace URI is the relative "sensefly/", its attitude the
    eBee's (Yaw 189.4, Pitch 12.6, Roll -3.4), the camera fixed looking down; its EXIF GPS
    altitude is above the ellipsoid. Before: no attitude read, taken as nadir."""
    want = EXIFTOOL["sensefly_thermomap_9mm.tif.gz"]
    p = read_photo(unpack("sensefly_thermomap_9mm.tif.gz", tmp_path))
    assert p.attitude_from == "body" and p.gps_alt_datum == "ellipsoid"
    tilt = tilt_of(want["XMP-sensefly:Pitch"], want["XMP-sensefly:Roll"])
    assert 90.0 + p.pitch_deg == pytest.approx(tilt, abs=1e-6)


def test_a_sensefly_compacts_heights_are_its_own_not_the_exif_altitude(tmp_path):
    """A senseFly Canon compact writes Height (above the take-off point), AltitudeWGS84 and
    the eBee's PitchAngle, RollAngle and Heading; its EXIF GPS altitude is ellipsoidal. The
    check took the EXIF altitude for sea level: 35.5 m for 70.7 m."""
    xmp = (
        f'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="{RDF}">'
        '<rdf:Description xmlns:sensefly="http://www.sensefly.com/xmp/1.0/" sensefly:Height="70.7" '
        'sensefly:AltitudeWGS84="512.3" sensefly:PitchAngle="11.0" sensefly:RollAngle="-4.0" '
        'sensefly:Heading="95.0"/></rdf:RDF></x:xmpmeta>'
    ).encode()
    p = read_photo(write_photo(tmp_path / "IMG_0001.JPG", 46.5, 6.6, xmp, model="Canon PowerShot S110"))
    assert (p.rel_alt_m, p.abs_alt_m, p.gps_alt_datum) == (70.7, 512.3, "ellipsoid")
    assert p.attitude_from == "body" and 90.0 + p.pitch_deg == pytest.approx(tilt_of(11.0, -4.0), abs=1e-9)


def test_the_xt_s_xmp_under_dji_s_old_namespace_is_read_and_its_sky_photo_left_out(tmp_path):
    """DJI's Zenmuse XT S: XMP under "http://www.dji.com", declared twice on one element (not
    well-formed XML). Nothing was read: a photo 19.9 degrees above the horizon was checked as
    nadir. Now its gimbal is read and the photo left out by name."""
    p = read_photo(unpack("dji_zenmuse_xts_r.jpg.gz", tmp_path))
    assert (p.attitude_from, p.pitch_deg, p.yaw_deg, p.rel_alt_m) == ("gimbal", 19.9, 91.3, 37.7)
    cam = CameraDatabase.load().get("DJI Zenmuse XT 640")
    kept, dropped = screen([p], cam.sensor_width_mm / 2 / 19.0, cam.sensor_height_mm / 2 / 19.0)
    assert not kept and "horizon" in dropped[0][1] and dropped[0][0] == "dji_zenmuse_xts_r.jpg"


def test_dji_s_recorded_speed_is_the_photos_speed(tmp_path):
    want = EXIFTOOL["dji_zenmuse_x3_fc350.jpg.gz"]
    p = read_photo(unpack("dji_zenmuse_x3_fc350.jpg.gz", tmp_path))
    vx, vy = float(want["XMP-drone-dji:FlightXSpeed"]), float(want["XMP-drone-dji:FlightYSpeed"])
    assert p.speed_ms == pytest.approx(math.hypot(vx, vy))
    v, judged = speeds(np.zeros(1), np.zeros(1), [p])
    assert v[0] == pytest.approx(math.hypot(vx, vy)) and judged[0]


def test_a_photo_without_a_gps_fix_is_skipped(tmp_path):
    with pytest.raises(InputError, match="0, 0"):
        read_photo(unpack("flir_duopror_640_13mm.tiff.gz", tmp_path))


# --- DJI's Mini 2 and Mini 3: every gimbal angle zero ---------------------------------------


def _dji_xmp(**fields) -> bytes:
    attrs = " ".join(f'drone-dji:{k}="{v}"' for k, v in fields.items())
    return (
        f'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="{RDF}">'
        f'<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/" {attrs}/></rdf:RDF></x:xmpmeta>'
    ).encode()


def _strip_of_photos(folder, n=12, model="FC7303", step_m=12.0, dt_s=2.0, zero=True, subsec=True):
    """A strip of photos flown east at 60 m, DJI Mini 2 style (all gimbal angles zero)."""
    lat0, lon0 = -32.89, 151.70
    paths = []
    for i in range(n):
        lon = lon0 + i * step_m / (111_320 * math.cos(math.radians(lat0)))
        t = dt.datetime(2026, 12, 14, 10, 0, 0) + dt.timedelta(seconds=i * dt_s)
        angles = dict(GimbalPitchDegree="+0.00", GimbalRollDegree="+0.00", GimbalYawDegree="+0.00")
        if not zero:
            angles = dict(GimbalPitchDegree="-90.0", GimbalRollDegree="+0.00", GimbalYawDegree="+90.00")
        xmp = _dji_xmp(RelativeAltitude="+60.00", AbsoluteAltitude="+160.00", **angles)
        when = t.strftime("%Y:%m:%d %H:%M:%S")
        path = write_photo(folder / f"DJI_{i:04d}.JPG", lat0, lon, xmp, 1 / 1000, when=when, model=model)
        if subsec:
            _set_subsec(path, f"{t.microsecond // 1000:03d}")
        paths.append(path)
    return paths


def _set_subsec(path, text):
    from PIL import Image

    with Image.open(path) as im:
        exif = im.getexif()
        data = im.copy()
    sub = dict(exif.get_ifd(0x8769))
    sub[0x9291] = text
    exif[0x8769] = sub
    xmp = Path(path).read_bytes()
    start = xmp.find(b"<x:xmpmeta")
    packet = xmp[start : xmp.find(b"</x:xmpmeta>") + len(b"</x:xmpmeta>")]
    data.save(path, exif=exif)
    add_xmp(path, packet)


def test_photos_whose_gimbal_angles_are_all_zero_are_checked_as_nadir_with_a_warning(tmp_path):
    """82 photos of a Mini 2 flight were refused whole ("its image sees the horizon"): all
    zero is no attitude, not a camera looking at the horizon."""
    _strip_of_photos(tmp_path)
    photos, skipped = read_photos(tmp_path)
    assert not skipped and all(p.attitude_from == "none" and p.pitch_deg == -90.0 for p in photos)
    cam = CameraDatabase.load().get("DJI Mini 4 Pro")
    area = area_around(np.mean([p.lon for p in photos]), photos[0].lat, half_m=40.0)
    res = check_photos(photos, area, ImagingSetup(cam, cam.focal_mm[0]), 60.0)
    assert len(res.photos) == len(photos)
    assert any("record no camera attitude" in w and "Mini 2" in w for w in res.warnings)


def test_a_real_gimbal_is_read_as_before(tmp_path):
    _strip_of_photos(tmp_path, n=2, zero=False)
    p = read_photos(tmp_path)[0][0]
    assert (p.attitude_from, p.pitch_deg, p.yaw_deg) == ("gimbal", -90.0, 90.0)


# --- photos that did not come out, and hostile ones ----------------------------------------


def test_damaged_copies_are_skipped_by_name_and_the_others_checked(tmp_path):
    paths = _strip_of_photos(tmp_path, n=9)
    data = paths[0].read_bytes()
    paths[0].write_bytes(data[: len(data) // 2])  # a truncated copy
    sos = data.find(b"\xff\xda")
    paths[1].write_bytes(data[: sos + 14] + bytes(len(data) - sos - 16) + b"\xff\xd9")  # zeroed image data
    paths[2].write_bytes(data[:-200] + bytes(200))  # the end zero-filled
    photos, skipped = read_photos(tmp_path)
    why = dict(skipped)
    assert len(photos) == 6 and set(why) == {p.name for p in paths[:3]}
    assert "blank" in why["DJI_0001.JPG"] and "cut short" in why["DJI_0000.JPG"]
    assert image_damage(paths[3]) is None


def test_a_photo_whose_xmp_declares_entities_is_skipped_by_name(tmp_path):
    """One such photo refused the whole check, blaming a missing height."""
    paths = _strip_of_photos(tmp_path, n=4)
    bad = b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e "boom">]>' + _dji_xmp(RelativeAltitude="&e;")
    write_photo(paths[0], -32.89, 151.70, bad, 1 / 1000, model="FC7303")
    photos, skipped = read_photos(tmp_path)
    assert len(photos) == 3 and skipped[0][0] == "DJI_0000.JPG" and "entities" in skipped[0][1]


def test_when_no_photo_can_be_checked_the_refusal_names_them(tmp_path):
    for i in range(5):
        write_photo(tmp_path / f"IMG_{i}.JPG", 0.0, 0.0, gps=False)
    with pytest.raises(InputError) as e:
        read_photos(tmp_path)
    assert "IMG_0.JPG, IMG_1.JPG, IMG_2.JPG and 2 more" in str(e.value)


# --- the camera as the photos were taken ---------------------------------------------------


def test_photos_of_another_camera_than_the_plans_are_checked_with_theirs(tmp_path):
    """A Mavic 3 Enterprise's photos against a plan for a Sony RX1R II reported 100 % kept;
    now the photos' own camera is used, and the change said."""
    db = CameraDatabase.load()
    _strip_of_photos(tmp_path, n=3, model="M3E")
    photos, _ = read_photos(tmp_path)
    planned = db.get("Canon EOS 6D")
    cam, focal, notes = as_taken(db, photos, planned, 24.0)
    assert cam.name == "DJI Mavic 3 Enterprise" and focal == pytest.approx(12.29)
    assert "not the plan's Canon EOS 6D" in notes[0]


def test_16_9_photos_are_checked_and_reflown_as_16_9_frames(tmp_path):
    """The reflight planned 4:3 frames for 16:9 photos and printed "promise kept" for 61 %
    side overlap; the camera as taken is the 16:9 crop of its sensor."""
    db = CameraDatabase.load()
    cam = db.get("DJI Mavic 3 Enterprise")
    paths = []
    for i in range(3):
        paths.append(
            write_photo(tmp_path / f"D{i}.JPG", -32.89, 151.70 + i * 1e-4, _dji_xmp(RelativeAltitude="+60.0",
                        GimbalPitchDegree="-90.0", GimbalYawDegree="+90.0"), frame=(5280, 2970))
        )  # fmt: skip
    photos, _ = read_photos(tmp_path)
    taken, focal, notes = as_taken(db, photos, cam, cam.focal_mm[0])
    assert (taken.image_width_px, taken.image_height_px) == (5280, 2970)
    assert taken.sensor_width_mm / taken.sensor_height_mm == pytest.approx(5280 / 2970)
    assert "crop" in notes[0]
    # the reflight's strips from that frame: a 16:9 footprint across is 0.75 of the 4:3 one
    wide = ImagingSetup(cam, focal, long_side="across").at(60.0)
    crop = ImagingSetup(taken, focal, long_side="across").at(60.0)
    ratio = (2970 / 5280) / (cam.sensor_height_mm / cam.sensor_width_mm)
    assert crop.footprint_along_m == pytest.approx(wide.footprint_along_m * ratio)
    assert crop.footprint_across_m == pytest.approx(wide.footprint_across_m)


def test_one_models_two_cameras_are_told_apart_by_image_size(tmp_path):
    """The Sequoia's RGB camera and its bands carry one EXIF model: its RGB photos were
    checked with the band camera (1280 x 960, 3.98 mm), GSD 3.4 times too coarse."""
    from tests.test_real_photos import unpack as unpack_old

    db = CameraDatabase.load()
    rgb = read_photo(unpack_old("parrot_sequoia_rgb.jpg", tmp_path))
    band = read_photo(unpack_old("parrot_sequoia_rededge.tif", tmp_path))
    from flightplan_gis.camera import Camera

    bands = Camera("Parrot Sequoia bands", 4.8, 3.6, 1280, 960, (3.98,), "test", exif_model=("Chlorophyll",))
    cam, focal, notes = as_taken(db, [rgb], bands, 3.98)
    # the sensor from the EXIF: 4.88 mm at 28 mm equivalent, 4608 x 3456 px
    diag = math.hypot(36.0, 24.0) * 4.88 / 28.0
    assert math.hypot(cam.sensor_width_mm, cam.sensor_height_mm) == pytest.approx(diag, rel=1e-6)
    assert (cam.image_width_px, cam.image_height_px, focal) == (4608, 3456, pytest.approx(4.88))
    assert "28 mm equivalent" in notes[-1]
    same, _, said = as_taken(db, [band], bands, 3.98)
    assert same is bands and not said  # 1280 x 964 is the band camera's, within a few rows


# --- speeds from whole-second times ----------------------------------------------------------


def test_with_whole_second_times_the_speed_is_each_strips(tmp_path):
    """Photos 1.5 s apart with whole-second times: leg by leg the speed was 0, 12 or 24 m/s
    for a true 8; per strip it is 8 within the rounding."""
    _strip_of_photos(tmp_path, n=12, step_m=12.0, dt_s=1.5, subsec=False)
    photos, _ = read_photos(tmp_path)
    x = np.arange(12) * 12.0
    v, judged = speeds(x, np.zeros(12), photos, strip=np.ones(12, dtype=int))
    assert judged.all() and np.allclose(v, 12.0 * 11 / 16.0, rtol=1e-9)  # 132 m over 16 whole seconds
    assert abs(v[0] - 8.0) / 8.0 < 0.05
    v_short, judged_short = speeds(x[:4], np.zeros(4), photos[:4], strip=np.ones(4, dtype=int))
    assert not judged_short.any()  # 4.5 s of strip: too coarse to judge


def test_the_x3s_16_9_photo_on_level_ground_is_the_pin_hole_footprint(tmp_path):
    """DJI's Zenmuse X3 (FC350, 1/2.3 inch sensor, 6.17 x 4.55 mm, 4000 x 3000 px, 3.61 mm):
    a 4000 x 2250 photo 29.4 m above the take-off, gimbal -90 at yaw 46.6 (ExifTool). Its
    footprint is the pin hole's: 29.4 x 6.17 / 3.61 m by 29.4 x 6.17 x 2250/4000 / 3.61 m,
    its long side across the gimbal's yaw (a quarter turn: the image's width)."""
    from pyproj import Geod

    from flightplan_gis.camera import Camera

    want = EXIFTOOL["dji_zenmuse_x3_fc350.jpg.gz"]
    photo = read_photo(unpack("dji_zenmuse_x3_fc350.jpg.gz", tmp_path))
    x3 = Camera("DJI Zenmuse X3", 6.17, 4.55, 4000, 3000, (3.61,), "test", exif_model=("FC350",))
    db = CameraDatabase([x3])
    cam, focal, notes = as_taken(db, [photo], x3, 3.61)
    assert (cam.image_width_px, cam.image_height_px) == (4000, 2250) and "crop" in notes[0]
    area = area_around(photo.lon, photo.lat)
    res = check_photos([photo], area, ImagingSetup(cam, focal, long_side="across"), None)
    h = float(want["XMP-drone-dji:RelativeAltitude"])
    w_m, h_m = h * 6.17 / 3.61, h * 6.17 * 2250 / 4000 / 3.61
    fp = res.footprints[0]
    assert fp.area == pytest.approx(w_m * h_m, rel=0.002)
    ring = np.asarray(fp.exterior.coords)
    n = (len(ring) - 1) // 4
    corner = ring[[0, n, 2 * n]]
    lon, lat = area.lonlat(corner[:, 0], corner[:, 1])
    az, _, dist = Geod(ellps="WGS84").inv(lon[[0, 1]], lat[[0, 1]], lon[[1, 2]], lat[[1, 2]])
    assert sorted(dist) == [pytest.approx(h_m, rel=2e-3), pytest.approx(w_m, rel=2e-3)]
    long_az = az[int(np.argmax(dist))] % 180.0
    yaw = float(want["XMP-drone-dji:GimbalYawDegree"])
    assert min(abs(long_az - (yaw + 90) % 180), 180 - abs(long_az - (yaw + 90) % 180)) < 0.5


def test_the_mounting_can_be_stated_for_photos_that_record_no_attitude(tmp_path):
    """A Mini 2 flown with its camera pitched -60 writes zeros: checked as nadir, its photos'
    footprints are the wrong ground; ``--mount-pitch -60`` states the mounting."""
    from flightplan_gis.photos import as_mounted

    _strip_of_photos(tmp_path)
    photos, _ = read_photos(tmp_path)
    stated = as_mounted(photos, -60.0)
    assert all(p.pitch_deg == -60.0 and p.attitude_from == "stated" for p in stated)
    cam = CameraDatabase.load().get("DJI Mini 4 Pro")
    area = area_around(np.mean([p.lon for p in photos]), photos[0].lat, half_m=40.0)
    nadir = check_photos(photos, area, ImagingSetup(cam, cam.focal_mm[0]), 60.0)
    tilted = check_photos(stated, area, ImagingSetup(cam, cam.focal_mm[0]), 60.0)
    assert tilted.tilt_deg == pytest.approx(30.0) and nadir.tilt_deg == pytest.approx(0.0)
    assert any("mounting stated, pitch -60" in w for w in tilted.warnings)
    assert not any("record no camera attitude" in w and "Mini 2" in w for w in tilted.warnings)
