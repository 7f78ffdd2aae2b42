"""DJI XMP inside a TIFF, where DJI's P4 Multispectral and XT2 put it: after the pixels,
past the first 512 KiB the JPEG reader looks at (issue #26, item 3). The TIFF is written
here byte by byte (Pillow puts tag data before the pixels), its layout as those cameras'."""

import struct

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


def write_tiff_xmp_after_pixels(path, lat, lon, width=1280, height=960):
    """II TIFF: header, 8-bit pixels, the XMP, the GPS IFD, the main IFD last."""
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
        (700, 1, len(XMP), struct.pack("<I", xmp_at)),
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
