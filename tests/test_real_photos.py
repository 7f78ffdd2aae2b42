"""The photo check on photos real cameras wrote: DJI Zenmuse XT and XT2 TIFFs, a DJI
Mavic 2 Pro JPEG, a Parrot Sequoia band TIFF and RGB JPEG, a FLIR Vue Pro TIFF
(tests/data/real_photos, their source and licence beside them). Every expected value is
what ExifTool 12.57 reads from the original files (``exiftool -n``), recorded here; the
geometry is checked with an independent pin-hole projection and pyproj's geodesics."""

from __future__ import annotations

import dataclasses
import datetime as dt
import gzip
import io
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.check import check_photos
from flightplan_gis.check.faults import Fault
from flightplan_gis.errors import InputError
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.photos import one_band_per_capture, read_photo, read_photos
from flightplan_gis.terrain import Dem

DATA = Path(__file__).parent / "data" / "real_photos"
GEOD = Geod(ellps="WGS84")

#: ExifTool's values (-n) from the original files: position, the Composite GPS altitude (signed
#: by its ref), DJI's RelativeAltitude/AbsoluteAltitude and gimbal angles, the Pix4D camera
#: namespace's Yaw/Pitch/Roll, the image size (ExifImageWidth/Height where written, else the
#: IFD0 ImageWidth/Height), focal length, DateTimeOriginal + SubSecTimeOriginal, BandName
EXIFTOOL = {
    "dji_zenmuse_xt_001.tif": dict(
        make="DJI",
        model="FLIR",
        lat=50.8625989166667,
        lon=4.67254213888889,
        gps_alt=-8.0,
        rel=32.099998,
        abs=-8.074252,
        gimbal=(-90.0, -115.300003, 0.0),
        size=(640, 512),
        focal=13.0,
        time="2017-11-07T18:56:07.890000",
        band=None,
    ),
    "dji_zenmuse_xt2_002.tiff": dict(
        make="DJI",
        model="XT2",
        lat=39.9169997222222,
        lon=-2.82502444444444,
        gps_alt=881.909,
        rel=34.700001,
        abs=881.909180,
        gimbal=(-89.900002, 81.300003, 0.0),
        size=(640, 512),
        focal=13.0,
        time="2019-05-24T15:06:38.720000",
        band=None,
    ),
    "dji_mavic2pro_exifr13.jpg": dict(
        make="Hasselblad",
        model="L1D-20c",
        lat=47.3541840277778,
        lon=10.1913155,
        gps_alt=1252.0,
        rel=125.30,
        abs=1252.12,
        gimbal=(1.0, -127.10, 0.0),
        size=(5472, 3648),
        focal=10.26,
        time="2019-10-03T09:10:11",
        band=None,
    ),
    "parrot_sequoia_rededge.tif": dict(
        make="Parrot",
        model="Chlorophyll",
        lat=49.1865473333417,
        lon=1.65551316678889,
        gps_alt=162.7000001,
        rel=None,
        abs=None,
        camera=(-167.020798, 13.216802, 0.172856),
        size=(1280, 964),
        focal=3.979999908,
        time="2016-01-06T10:11:06.534657",
        band="Red edge",
    ),
    "parrot_sequoia_rgb.jpg": dict(
        make="Parrot",
        model="Chlorophyll",
        lat=49.1865473333417,
        lon=1.65551316668889,
        gps_alt=162.7000001,
        rel=None,
        abs=None,
        camera=(-167.088455, 13.239553, 0.388475),
        size=(4608, 3456),
        focal=4.880000137,
        time="2016-01-06T10:11:06.602359",
        band="Red, Green, Blue",
    ),
    "flir_vuepro_640.tiff": dict(
        make="FLIR",
        model="Vue Pro 640 9mm",
        lat=23.919916,
        lon=71.2132954533278,
        gps_alt=36.92466811,
        rel=None,
        abs=None,
        camera=(0.0, 0.0, 0.0),
        size=(640, 512),
        focal=9.0,
        time="2017-09-03T11:23:57.950000",
        band=None,
    ),
}


def unpack(name: str, folder: Path, pixels: bool = False) -> Path:
    """A real photo as the camera wrote it (its pixels nought), into ``folder``; ``pixels``:
    its blanked TIFF strips refilled with noise, so that the check (which skips a photo whose
    image data is all zeros, a failed copy) takes it."""
    out = folder / name
    data = bytearray(gzip.decompress((DATA / f"{name}.gz").read_bytes()))
    if pixels:
        from PIL import Image

        with Image.open(io.BytesIO(bytes(data))) as im:
            offsets, counts = im.tag_v2[273], im.tag_v2[279]
        rng = np.random.default_rng(1)
        for o, c in zip(np.atleast_1d(offsets), np.atleast_1d(counts)):
            data[int(o) : int(o) + int(c)] = rng.integers(1, 256, int(c), dtype=np.uint8).tobytes()
    out.write_bytes(bytes(data))
    return out


def tilt_of(pitch_deg: float, roll_deg: float) -> float:
    """The optical axis off nadir of a camera at a body's pitch and roll (0, 0: straight down)."""
    return math.degrees(math.acos(math.cos(math.radians(pitch_deg)) * math.cos(math.radians(roll_deg))))


def area_around(lon: float, lat: float, half_m: float = 150.0) -> SurveyArea:
    """A square survey area ``half_m`` each way around a point (pyproj geodesics)."""
    corners = []
    for az in (45, 135, 225, 315):
        x, y, _ = GEOD.fwd(lon, lat, az, half_m * math.sqrt(2))
        corners.append((x, y))
    return SurveyArea.from_geometry(shapely.Polygon(corners), name="around the photo")


@pytest.mark.parametrize("name", sorted(EXIFTOOL))
def test_the_reader_reads_what_exiftool_reads(name, tmp_path):
    """Position, altitudes and their datum, attitude, image size, lens, time to the
    microsecond and band, as ExifTool reads them from the same file."""
    want = EXIFTOOL[name]
    p = read_photo(unpack(name, tmp_path))
    assert (p.make, p.model) == (want["make"], want["model"])
    assert p.lat == pytest.approx(want["lat"], abs=1e-9) and p.lon == pytest.approx(want["lon"], abs=1e-9)
    assert p.gps_alt_m == pytest.approx(want["gps_alt"], abs=1e-3)
    assert p.rel_alt_m == (None if want["rel"] is None else pytest.approx(want["rel"], abs=1e-6))
    assert p.abs_alt_m == (None if want["abs"] is None else pytest.approx(want["abs"], abs=1e-6))
    # DJI writes its AbsoluteAltitude (ellipsoidal) as the GPS altitude; the others sea level
    assert p.gps_alt_datum == ("ellipsoid" if want["abs"] is not None else "geoid")
    w, h = want["size"]
    assert p.aspect == pytest.approx(max(w, h) / min(w, h))
    assert p.focal_mm == pytest.approx(want["focal"], abs=1e-6)
    assert p.time == dt.datetime.fromisoformat(want["time"])
    assert p.band == want["band"]
    if "gimbal" in want:
        pitch, yaw, roll = want["gimbal"]
        assert (p.attitude_from, p.pitch_deg, p.yaw_deg, p.roll_deg) == ("gimbal", pitch, yaw, roll)
    elif any(want["camera"]):
        yaw, pitch, roll = want["camera"]
        assert p.attitude_from == "camera"
        # the optical axis as far off nadir as the body's pitch and roll put it
        assert 90.0 + p.pitch_deg == pytest.approx(tilt_of(pitch, roll), abs=1e-6)
    else:  # all three nought: no attitude source, nadir along the track
        assert (p.attitude_from, p.pitch_deg, p.yaw_deg) == ("none", -90.0, None)


def xt_setup(focal: float = 13.0) -> ImagingSetup:
    return ImagingSetup(CameraDatabase.load().get("DJI Zenmuse XT 640"), focal, long_side="across")


def test_an_xt2_tiff_on_level_ground_is_where_its_metadata_says(tmp_path):
    """The XT2's TIFF (XMP after the pixels): 34.7 m above the take-off (RelativeAltitude),
    a 640 x 512 footprint of 34.7 m x 10.88/13 by 34.7 m x 8.704/13 turned to the gimbal's
    yaw, and its GSD, all from ExifTool's values and the camera's specification."""
    want = EXIFTOOL["dji_zenmuse_xt2_002.tiff"]
    photo = read_photo(unpack("dji_zenmuse_xt2_002.tiff", tmp_path))
    area = area_around(photo.lon, photo.lat)
    res = check_photos([photo], area, xt_setup(), None)
    h = want["rel"]
    assert res.height_m[0] == pytest.approx(h / math.cos(math.radians(0.1)), abs=1e-3)
    assert res.tilt_deg[0] == pytest.approx(90 + want["gimbal"][0], abs=1e-4)
    assert res.gsd_m[0] == pytest.approx(h * 0.017 / 13.0, rel=1e-3)
    fp = res.footprints[0]
    assert fp.area == pytest.approx((h * 10.88 / 13) * (h * 8.704 / 13), rel=0.005)
    # the long side lies along the gimbal's yaw turned a quarter (the image's width), in true
    # north: the geodesic azimuth of the footprint's longest edge
    ring = np.asarray(fp.exterior.coords)
    corner = ring[[0, 8, 16, 24]]  # the corners of a 9-point edge
    lon, lat = area.lonlat(corner[:, 0], corner[:, 1])
    az, _, dist = GEOD.inv(lon[[0, 1]], lat[[0, 1]], lon[[1, 2]], lat[[1, 2]])
    long_az = az[int(np.argmax(dist))] % 180.0
    assert min(abs(long_az - (want["gimbal"][1] + 90) % 180), 180 - abs(long_az - (want["gimbal"][1] + 90) % 180)) < 0.5
    assert "RelativeAltitude (1 of 1)" in res.heights and "level" in res.heights
    assert not any("record no camera attitude" in w for w in res.warnings)  # the gimbal's angles


def test_a_photo_without_an_attitude_is_said_to_be_taken_as_nadir(tmp_path):
    """The FLIR Vue Pro's Camera:Yaw/Pitch/Roll are all nought (no aircraft link): checked as
    looking straight down, and the check says so."""
    photo = read_photo(unpack("flir_vuepro_640.tiff", tmp_path))
    area = area_around(photo.lon, photo.lat)
    setup = ImagingSetup(CameraDatabase.load().get("DJI Zenmuse XT 640"), 9.0)
    res = check_photos([photo], area, setup, 40.0, home_ground_m=EXIFTOOL["flir_vuepro_640.tiff"]["gps_alt"] - 40.0)
    assert res.tilt_deg[0] == 0.0
    assert any(w.startswith("1 of 1 photos record no camera attitude") for w in res.warnings)


def _flat_dem(area: SurveyArea, ground_m: float) -> Dem:
    minx, miny, maxx, maxy = area.utm.buffer(400).bounds
    from pyproj import CRS

    return Dem.from_array(
        np.full((40, 40), ground_m),
        (((maxx - minx) / 40), 0, minx, 0, -((maxy - miny) / 40), maxy),
        CRS.from_epsg(area.utm_epsg).to_wkt(),
    )


def _undulation_by_proj(lon: float, lat: float) -> float:
    """EGM96's N from PROJ's own grid where it is installed; else the package's."""
    gtx = Path("/usr/share/proj/egm96_15.gtx")
    if gtx.exists():
        import pyproj

        pyproj.datadir.append_data_dir(str(gtx.parent))
        _, _, z = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4326+5773", always_xy=True).transform(lon, lat, 0.0)
        if math.isfinite(z) and z != 0.0:
            return -z
    from flightplan_gis.geoid import undulation

    return float(undulation(lon, lat))


def test_over_a_dem_the_xt2s_ellipsoidal_altitude_is_brought_to_sea_level(tmp_path):
    """Over a DEM (sea-level heights) with no take-off point given, the XT2's take-off lies
    at AbsoluteAltitude less RelativeAltitude above the ellipsoid, less the geoid's N there
    (+51 m in Spain): on a DEM whose ground is that take-off, the camera is its
    RelativeAltitude above it. Read as sea level, it would be N higher."""
    want = EXIFTOOL["dji_zenmuse_xt2_002.tiff"]
    photo = read_photo(unpack("dji_zenmuse_xt2_002.tiff", tmp_path))
    area = area_around(photo.lon, photo.lat)
    n = _undulation_by_proj(photo.lon, photo.lat)
    assert n > 45  # a control: the datum matters here
    ground = want["abs"] - want["rel"] - n
    res = check_photos([photo], area, xt_setup(), None, dem=_flat_dem(area, ground))
    assert res.height_m[0] * math.cos(math.radians(0.1)) == pytest.approx(want["rel"], abs=0.05)
    assert "above the WGS84 ellipsoid, less EGM96's geoid undulation" in res.heights
    assert f"{ground:.1f} m" in res.heights


def test_a_barometric_absolute_altitude_is_refused_and_the_take_off_ground_used(tmp_path):
    """The Zenmuse XT's AbsoluteAltitude (-8.07 m with 32.1 m above the take-off, near Leuven
    where the ground lies some 30 m above sea level) is no ellipsoidal height: over a DEM it
    is refused by name, and with the take-off point's ground the RelativeAltitude places it."""
    want = EXIFTOOL["dji_zenmuse_xt_001.tif"]
    photo = read_photo(unpack("dji_zenmuse_xt_001.tif", tmp_path))
    area = area_around(photo.lon, photo.lat)
    dem = _flat_dem(area, 30.0)
    with pytest.raises(InputError, match=r"AbsoluteAltitude puts the take-off at -8\d\.\d m .*--home-alt"):
        check_photos([photo], area, xt_setup(), None, dem=dem)
    res = check_photos([photo], area, xt_setup(), None, dem=dem, home_ground_m=30.0)
    assert res.height_m[0] == pytest.approx(want["rel"], abs=0.01)
    assert "take-off point's ground, 30.0 m" in res.heights


def _expected_footprint(lon, lat, height, yaw, pitch, roll, tan_w, tan_h):
    """An independent pin-hole footprint: the body's rotation (yaw, then nose-up pitch, then
    right-side-down roll) applied to a camera looking down its z axis with its image's top
    toward the nose, corners cast onto level ground, back to lon/lat with pyproj's geodesics."""
    cy, sy = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    cp, sp = math.cos(math.radians(pitch)), math.sin(math.radians(pitch))
    cr, sr = math.cos(math.radians(roll)), math.sin(math.radians(roll))
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    rot = rz @ ry @ rx  # body to north-east-down
    out = []
    for u, v in ((-1, 1), (1, 1), (1, -1), (-1, -1)):  # image left/right, top/bottom
        ray = rot @ np.array([v * tan_h, u * tan_w, 1.0])  # nose (image top), right, down
        north, east = ray[0] / ray[2] * height, ray[1] / ray[2] * height
        az = math.degrees(math.atan2(east, north))
        x, y, _ = GEOD.fwd(lon, lat, az, math.hypot(north, east))
        out.append((x, y))
    return shapely.Polygon(out)


def test_a_sequoia_band_looks_where_its_camera_xmp_says_and_is_flagged_tilted(tmp_path):
    """The Sequoia's Camera:Pitch 13.2 deg is 13.2 deg off nadir, not nadir: the photo is
    flagged tilted, and its footprint 100 m above level ground is the independent pin-hole
    projection of its Camera:Yaw/Pitch/Roll, displaced forward along its yaw."""
    want = EXIFTOOL["parrot_sequoia_rededge.tif"]
    photo = read_photo(unpack("parrot_sequoia_rededge.tif", tmp_path))
    area = area_around(photo.lon, photo.lat)
    setup = ImagingSetup(CameraDatabase.load().get("Parrot Sequoia"), 3.98)
    res = check_photos([photo], area, setup, 100.0, home_ground_m=want["gps_alt"] - 100.0)
    yaw, pitch, roll = want["camera"]
    assert res.tilt_deg[0] == pytest.approx(tilt_of(pitch, roll), abs=1e-3)
    assert res.flags[0] == Fault.TILTED
    # the recorded 1280 x 964 frame: 4.8 mm wide, 964/1280 of it high (the reader's crop rule)
    tan_w, tan_h = 2.4 / 3.98, 2.4 / 3.98 * 964 / 1280
    theirs = _expected_footprint(photo.lon, photo.lat, 100.0, yaw, pitch, roll, tan_w, tan_h)
    fp = res.footprints[0]
    lon, lat = area.lonlat(*np.asarray(fp.exterior.coords).T)
    ours = shapely.Polygon(np.column_stack([lon, lat]))
    assert shapely.area(ours.symmetric_difference(theirs)) / shapely.area(theirs) < 0.01
    # a control: read as nadir, the footprint would lie some 23 m off
    _, _, off = GEOD.inv(photo.lon, photo.lat, theirs.centroid.x, theirs.centroid.y)
    assert off > 20.0


def test_a_photo_that_sees_the_horizon_is_left_out_by_name(tmp_path):
    """The Mavic 2 Pro's photo at gimbal pitch +1 deg is left out by its file name and the
    rest of the flight is checked (here: the same photo's reading moved along a strip, as
    nadir shots)."""
    real = read_photo(unpack("dji_mavic2pro_exifr13.jpg", tmp_path))
    area = area_around(real.lon, real.lat, 300.0)
    strip = []
    for i in range(8):
        lon, lat, _ = GEOD.fwd(real.lon, real.lat, 90.0, -140 + 40.0 * i)
        strip.append(
            dataclasses.replace(
                real,
                path=str(tmp_path / f"N{i}.jpg"),
                lon=lon,
                lat=lat,
                pitch_deg=-90.0,
                time=real.time + dt.timedelta(seconds=3 * (i + 1)),
            )
        )
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mavic 2 Pro"), 10.26)
    res = check_photos([real, *strip], area, setup, None)
    assert res.dropped == (
        ("dji_mavic2pro_exifr13.jpg", "its image sees the horizon (gimbal pitch 1 deg): no footprint"),
    )
    assert len(res.photos) == 8 and res.height_m == pytest.approx(np.full(8, 125.3))


def test_a_multispectral_capture_counts_once(tmp_path):
    """Three Sequoia captures of four bands (the real red-edge TIFF's reading, one capture
    a second, each band its own file) count as three photos, the band said; the RGB image
    of the same rig and photos of no band pass unchanged."""
    red_edge = read_photo(unpack("parrot_sequoia_rededge.tif", tmp_path))
    rgb = read_photo(unpack("parrot_sequoia_rgb.jpg", tmp_path))
    bands = ("Green", "Red", "Red edge", "NIR")
    photos = [
        dataclasses.replace(
            red_edge,
            path=str(tmp_path / f"IMG_{c:04d}_{b[:3].upper()}.TIF"),
            band=b,
            time=red_edge.time + dt.timedelta(seconds=c),
        )
        for c in range(3)
        for b in bands
    ]
    kept, notes = one_band_per_capture([*photos, rgb])
    assert len(kept) == 4 and rgb in kept
    # the first capture's first file by name is its Green band: Green is kept in each
    assert sorted(p.band for p in kept if p is not rgb) == ["Green"] * 3
    assert notes == [
        "12 images are 3 multispectral captures of 4 bands (Green, NIR, Red, Red edge): one band "
        "a capture is checked, the Green band"
    ]
    assert one_band_per_capture([red_edge, rgb]) == ([red_edge, rgb], [])  # one band a capture already


def test_the_cli_checks_a_folder_of_real_photos(tmp_path):
    """``flightplan check`` on a folder of the XT2's TIFF: exit 0, the heights' datum said,
    the height its RelativeAltitude."""
    folder = tmp_path / "photos"
    folder.mkdir()
    photo = unpack("dji_zenmuse_xt2_002.tiff", folder, pixels=True)
    p = read_photos(folder)[0][0]
    area = tmp_path / "area.geojson"
    ring = [list(c) for c in area_around(p.lon, p.lat).wgs84.exterior.coords]
    area.write_text(json.dumps({"type": "Polygon", "coordinates": [ring]}))
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis",
            "check",
            str(folder),
            "--area",
            str(area),
            "--camera",
            "DJI Zenmuse XT 640",
            "--focal",
            "13",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["height_m_median"] == pytest.approx(34.7, abs=0.01) and "RelativeAltitude" in out["heights"]
    assert photo.name not in r.stderr  # not skipped
