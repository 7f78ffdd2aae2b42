"""Photos as flown: EXIF and DJI XMP read back from JPEGs the test writes itself (Pillow), in
both of DJI's XMP forms, and a tilted photo's footprint against an independent projection
(the test's own rotation matrices) to 1 cm on flat ground."""

import math

import numpy as np
import pytest
from PIL import Image

from flightplan_gis.aim import Aim, footprint
from flightplan_gis.errors import InputError
from flightplan_gis.photos import read_photo

DJI = "http://www.dji.com/drone-dji/1.0/"
RDF = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"


def _xmp(fields: dict, as_elements: bool) -> bytes:
    if as_elements:
        body = "".join(f"<drone-dji:{k}>{v}</drone-dji:{k}>" for k, v in fields.items())
        desc = f'<rdf:Description xmlns:drone-dji="{DJI}">{body}</rdf:Description>'
    else:
        attrs = " ".join(f'drone-dji:{k}="{v}"' for k, v in fields.items())
        desc = f'<rdf:Description xmlns:drone-dji="{DJI}" {attrs}/>'
    return (f'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="{RDF}">{desc}</rdf:RDF></x:xmpmeta>').encode()


def write_photo(
    path, lat, lon, xmp=None, exposure=1 / 1000, gps=True, when="2026:12:14 10:00:01", model="M3E", frame=None
):
    """A small JPEG with DJI-like EXIF (GPS, exposure, focal length, time) and XMP; ``frame``:
    the camera's frame size (EXIF PixelX/YDimension) the tiny image stands for."""
    im = Image.new("RGB", (64, 48), (120, 130, 110))
    exif = Image.Exif()
    exif[0x010F], exif[0x0110] = "DJI", model

    def dms(v):
        v = abs(v)
        d = int(v)
        m = int((v - d) * 60)
        return (float(d), float(m), (v - d - m / 60) * 3600)

    if gps:
        exif[0x8825] = {
            1: "S" if lat < 0 else "N",
            2: dms(lat),
            3: "W" if lon < 0 else "E",
            4: dms(lon),
            5: 0,
            6: 155.5,
        }
    sub = {0x829A: exposure, 0x920A: 12.29, 0x9003: when}
    if frame is not None:
        sub.update({0xA002: frame[0], 0xA003: frame[1]})
    exif[0x8769] = sub
    im.save(path, exif=exif)
    if xmp is not None:
        add_xmp(path, xmp)
    return path


def add_xmp(path, xmp: bytes) -> None:
    """The XMP packet in an APP1 segment after the JPEG's SOI, as cameras write it (by hand:
    Pillow writes XMP only from version 11, and QGIS's Python has 9.4)."""
    with open(path, "rb") as fh:
        data = fh.read()
    seg = b"http://ns.adobe.com/xap/1.0/\x00" + xmp
    with open(path, "wb") as fh:
        fh.write(data[:2] + b"\xff\xe1" + (len(seg) + 2).to_bytes(2, "big") + seg + data[2:])


@pytest.mark.parametrize("as_elements", [False, True])
def test_exif_and_dji_xmp_in_both_forms(tmp_path, as_elements):
    fields = {
        "RelativeAltitude": "+60.20",
        "AbsoluteAltitude": "+175.70",
        "GimbalPitchDegree": "-70.5",
        "GimbalRollDegree": "+1.5",
        "GimbalYawDegree": "-123.4",
        "FlightYawDegree": "-120.0",
    }
    p = read_photo(write_photo(tmp_path / "p.jpg", -32.7382, 151.5571, _xmp(fields, as_elements)))
    assert (p.lat, p.lon) == pytest.approx((-32.7382, 151.5571), abs=1e-9)
    assert (p.rel_alt_m, p.abs_alt_m, p.gps_alt_m) == (60.2, 175.7, 155.5)
    assert (p.pitch_deg, p.roll_deg, p.yaw_deg, p.flight_yaw_deg) == (-70.5, 1.5, -123.4, -120.0)
    assert p.exposure_s == pytest.approx(0.001) and p.focal_mm == pytest.approx(12.29)
    assert (p.make, p.model) == ("DJI", "M3E") and p.time.isoformat() == "2026-12-14T10:00:01"


def test_no_xmp_is_nadir_and_no_gps_is_named(tmp_path):
    p = read_photo(write_photo(tmp_path / "plain.jpg", 45.0, 15.0))
    assert p.pitch_deg == -90.0 and p.rel_alt_m is None and p.yaw_deg is None
    with pytest.raises(InputError, match="nogps.jpg: no GPS position"):
        read_photo(write_photo(tmp_path / "nogps.jpg", 45.0, 15.0, gps=False))
    (tmp_path / "junk.jpg").write_bytes(b"not an image")
    with pytest.raises(InputError, match="junk.jpg: not a readable image"):
        read_photo(tmp_path / "junk.jpg")


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def independent_corners(height, yaw, pitch, roll, tw, th):
    """The image's corners on the ground, by rotation matrices: a camera frame (x right,
    y forward, z up) turned by Rz(-yaw) Rx(pitch) Ry(roll), the intrinsic z-x-y order the
    module documents, then each corner ray met with the plane 'height' below."""
    rot = _rz(-math.radians(yaw)) @ _rx(math.radians(pitch)) @ _ry(math.radians(roll))
    out = []
    for u, v in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        d = rot @ np.array([u * tw, 1.0, v * th])
        s = height / -d[2]
        out.append((s * d[0], s * d[1]))
    return np.array(out)


@pytest.mark.parametrize("yaw, pitch, roll", [(0, -90, 0), (37, -90, 0), (-120, -70, 0), (200, -80, 4), (15, -60, -3)])
def test_tilted_footprint_equals_an_independent_projection(yaw, pitch, roll):
    tw, th = 17.3 / 2 / 12.29, 13.0 / 2 / 12.29  # the Mavic 3E's sensor and lens
    pts = footprint(0.0, 0.0, 60.0, Aim(yaw, pitch, roll, tw, th), edge=9)
    corners = pts[[0, 8, 16, 24]]
    assert np.abs(corners - independent_corners(60.0, yaw, pitch, roll, tw, th)).max() < 0.01
    if pitch == -90 and roll == 0:  # nadir: the rectangle of Wade (2014) eq. 7
        across = np.ptp(pts @ np.array([math.cos(math.radians(yaw)), -math.sin(math.radians(yaw))]))
        assert across == pytest.approx(60.0 * 17.3 / 12.29, rel=1e-9)


def test_a_camera_that_sees_the_horizon_is_refused():
    with pytest.raises(InputError, match="horizon"):
        footprint(0.0, 0.0, 60.0, Aim(0.0, -20.0, 0.0, 0.7, 0.5))


def test_a_tiff_photo_reads_like_a_jpeg(tmp_path):
    """TIFF (and DNG, a TIFF) photos: the EXIF GPS and exposure in their IFDs, read alike."""
    jpg = read_photo(write_photo(tmp_path / "a.jpg", -32.7381, 151.5556, exposure=1 / 800))
    im = Image.open(tmp_path / "a.jpg")
    im.save(tmp_path / "a.tif", exif=im.getexif())
    tif = read_photo(tmp_path / "a.tif")
    assert tif.lat == pytest.approx(jpg.lat, abs=1e-9) and tif.lon == pytest.approx(jpg.lon, abs=1e-9)
    assert tif.exposure_s == pytest.approx(1 / 800) and tif.model == "M3E" and tif.time == jpg.time
