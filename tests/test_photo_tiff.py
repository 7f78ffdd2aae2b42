"""DJI XMP inside a TIFF, where DJI's P4 Multispectral and XT2 put it: after the pixels,
past the first 512 KiB the JPEG reader looks at. The TIFF is written here byte by byte
(Pillow puts tag data before the pixels), its layout as those cameras'."""

import struct

import numpy as np
import pytest

from flightplan_gis.photos import read_photo

XMP = (
    b'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#">'
    b'<rdf:Description xmlns:drone-dji="http://www.dji.com/drone-dji/1.0/" drone-dji:RelativeAltitude="+57.80" '
    b'drone-dji:GimbalPitchDegree="-89.90" drone-dji:GimbalYawDegree="+35.20" drone-dji:GimbalRollDegree="+0.00"/>'
    b"</rdf:RDF></x:xmpmeta>"
)


def _rationals(value):
    d = int(value)
    m = int((value - d) * 60)
    s = round((value - d - m / 60) * 3600 * 1000)
    return struct.pack("<6I", d, 1, m, 1, s, 1000)


def write_tiff_xmp_after_pixels(path, lat, lon, width=1280, height=960, xmp_type=1):
    """II TIFF: header, 8-bit pixels, the XMP, the GPS IFD, the main IFD last; the XMP tag
    of TIFF type ``xmp_type`` (1 BYTE as DJI writes it, 7 UNDEFINED as MicaSense does)."""
    pixels = bytes(width * height)
    xmp_at = 8 + len(pixels)
    lat_at = xmp_at + len(XMP)
    lon_at = lat_at + 24
    gps_at = lon_at + 24
    gps_entries = [
        (1, 2, 2, b"S\x00\x00\x00" if lat < 0 else b"N\x00\x00\x00"),
        (2, 5, 3, struct.pack("<I", lat_at)),
        (3, 2, 2, b"W\x00\x00\x00" if lon < 0 else b"E\x00\x00\x00"),
        (4, 5, 3, struct.pack("<I", lon_at)),
    ]
    gps_ifd = (
        struct.pack("<H", len(gps_entries))
        + b"".join(struct.pack("<HHI", t, k, n) + v for t, k, n, v in gps_entries)
        + struct.pack("<I", 0)
    )
    ifd_at = gps_at + len(gps_ifd)

    def short(v):
        return struct.pack("<HH", v, 0)

    entries = [
        (256, 4, 1, struct.pack("<I", width)),
        (257, 4, 1, struct.pack("<I", height)),
        (258, 3, 1, short(8)),
        (259, 3, 1, short(1)),
        (262, 3, 1, short(1)),
        (273, 4, 1, struct.pack("<I", 8)),
        (277, 3, 1, short(1)),
        (278, 4, 1, struct.pack("<I", height)),
        (279, 4, 1, struct.pack("<I", len(pixels))),
        (700, xmp_type, len(XMP), struct.pack("<I", xmp_at)),
        (34853, 4, 1, struct.pack("<I", gps_at)),
    ]
    ifd = (
        struct.pack("<H", len(entries))
        + b"".join(struct.pack("<HHI", t, k, n) + v for t, k, n, v in entries)
        + struct.pack("<I", 0)
    )
    with open(path, "wb") as fh:
        fh.write(
            b"II*\x00"
            + struct.pack("<I", ifd_at)
            + pixels
            + XMP
            + _rationals(abs(lat))
            + _rationals(abs(lon))
            + gps_ifd
            + ifd
        )
    return path


def test_the_xmp_after_a_tiffs_pixels_is_read(tmp_path):
    path = write_tiff_xmp_after_pixels(tmp_path / "IMG_0001_1.TIF", -27.4705, 153.0260)
    assert path.read_bytes().find(b"<x:xmpmeta") > 1_000_000  # past the 512 KiB a JPEG's header gets
    p = read_photo(path)
    assert (p.lat, p.lon) == pytest.approx((-27.4705, 153.0260), abs=1e-6)
    assert p.rel_alt_m == pytest.approx(57.8) and p.pitch_deg == pytest.approx(-89.9)
    assert p.yaw_deg == pytest.approx(35.2) and p.roll_deg == pytest.approx(0.0)


@pytest.mark.parametrize("size, ratio", [((4000, 2250), 16 / 9), ((5280, 3956), None), ((3956, 5280), None)])
def test_the_footprint_follows_the_image_as_recorded(tmp_path, db, size, ratio):
    """A 16:9 frame of a 4:3 sensor (the Mavic 3 Enterprise at 4000 x 2250) sees a crop of it:
    the footprint keeps the sensor's width and loses height; the camera's full frame, either
    way up, keeps the sensor's aspect. Expected sizes from the sensor's millimetres and the
    focal length, not from the code under test."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.check import check_photos
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.photos import read_photos
    from tests.conftest import SAMPLES
    from tests.test_photos import _xmp, write_photo

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    cam = db.get("DJI Mavic 3 Enterprise")
    c = area.utm.centroid
    folder = tmp_path / "p"
    folder.mkdir()
    for k in range(3):
        lon, lat = (float(v[0]) for v in area.lonlat([c.x + 30 * k], [c.y]))
        xmp = _xmp({"RelativeAltitude": "+80.0", "GimbalPitchDegree": "-90.0", "GimbalYawDegree": "90.0"}, True)
        write_photo(folder / f"DJI_{k}.JPG", lat, lon, xmp, when=f"2026:12:14 10:00:0{2 * k}", frame=size)
    photos, _ = read_photos(folder)
    res = check_photos(photos, area, ImagingSetup(cam, 12.29, long_side="across"), 80.0)
    import shapely

    box = np.asarray(shapely.minimum_rotated_rectangle(res.footprints[0]).exterior.coords)
    sides = np.hypot(*np.diff(box[:3], axis=0).T) / area.scale_factor  # two neighbouring sides, ground metres
    width, height = float(sides.max()), float(sides.min())
    assert width == pytest.approx(80.0 * cam.sensor_width_mm / 12.29, rel=0.01)
    want = ratio if ratio else cam.sensor_width_mm / cam.sensor_height_mm
    assert width / height == pytest.approx(want, rel=0.01)


def test_an_undefined_xmp_tag_is_read(tmp_path):
    """MicaSense writes its TIFFs' XMP as UNDEFINED (type 7), which Pillow hands over as a
    tuple of byte strings; it is read as the DJI's BYTE one is. A real RedEdge capture's
    band and capture id were lost that way, so its 5 bands counted as 5 photos."""
    path = write_tiff_xmp_after_pixels(tmp_path / "t7.tif", -32.7, 151.5, xmp_type=7)
    p = read_photo(path)
    assert (p.rel_alt_m, p.pitch_deg, p.yaw_deg) == (57.8, -89.9, 35.2)
