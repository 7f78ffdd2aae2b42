"""A flight's photos simulated from a plan, to try ``flightplan check`` without flying.

Reads the plan's GeoPackage (``flightplan plan --format gpkg``) and writes one small JPEG a
camera station, with the EXIF (GPS, time 2 s apart, exposure, focal length, make and
model) and DJI XMP (RelativeAltitude, gimbal pitch, roll and yaw) a DJI drone writes.
Faults go on stations picked by strip and by distance along the strips from the plan's
middle:

    python scripts/simulate_photos.py PLAN.gpkg PHOTOS_DIR \\
        --leave-out 3,4 --too-high 7,8 --tilted 10 --within 40

leaves out the middle 80 m of strips 3 and 4, flies those of strips 7 and 8 15 m high and
tilts those of strip 10 by 20 degrees.
"""

from __future__ import annotations

import argparse
import datetime as dt
import io
import sys
from pathlib import Path

import numpy as np

DJI_NS = "http://www.dji.com/drone-dji/1.0/"
RDF_NS = "http://www.w3.org/1999/02/22-rdf-syntax-ns#"


def _dms(v: float):
    v = abs(v)
    d, m = int(v), int((v - int(v)) * 60)
    return (float(d), float(m), (v - d - m / 60) * 3600)


def write_dji_photo(
    path,
    lat,
    lon,
    rel_alt_m,
    yaw_deg,
    pitch_deg=-90.0,
    roll_deg=0.0,
    when=None,
    exposure_s=1 / 2000,
    focal_mm=12.29,
    model="M3E",
) -> Path:
    """One 64 x 48 JPEG with a DJI drone's EXIF and XMP (attribute form)."""
    from PIL import Image

    exif = Image.Exif()
    exif[0x010F], exif[0x0110] = "DJI", model
    exif[0x8825] = {
        1: "S" if lat < 0 else "N",
        2: _dms(lat),
        3: "W" if lon < 0 else "E",
        4: _dms(lon),
        5: 0,
        6: 100.0 + rel_alt_m,
    }
    sub = {0x829A: exposure_s, 0x920A: focal_mm}
    if when is not None:
        sub[0x9003] = when.strftime("%Y:%m:%d %H:%M:%S")
        sub[0x9291] = f"{when.microsecond // 1000:03d}"  # SubSecTimeOriginal, milliseconds
    exif[0x8769] = sub
    xmp = (
        f'<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="{RDF_NS}">'
        f'<rdf:Description xmlns:drone-dji="{DJI_NS}" drone-dji:RelativeAltitude="{rel_alt_m:+.2f}" '
        f'drone-dji:GimbalPitchDegree="{pitch_deg:.1f}" drone-dji:GimbalRollDegree="{roll_deg:.1f}" '
        f'drone-dji:GimbalYawDegree="{(yaw_deg + 180) % 360 - 180:.2f}"/></rdf:RDF></x:xmpmeta>'
    ).encode()
    buf = io.BytesIO()
    Image.new("RGB", (64, 48), (100, 120, 90)).save(buf, "JPEG", exif=exif)
    # the XMP packet in an APP1 segment after the SOI, as cameras write it (Pillow writes XMP
    # into a JPEG only from version 11)
    seg = b"http://ns.adobe.com/xap/1.0/\x00" + xmp
    data = buf.getvalue()
    Path(path).write_bytes(data[:2] + b"\xff\xe1" + (len(seg) + 2).to_bytes(2, "big") + seg + data[2:])
    return Path(path)


def _strips(text: str) -> set[int]:
    return {int(s) for s in text.split(",") if s.strip()} if text else set()


def main(argv=None) -> int:
    import pyogrio

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("plan", help="the plan's GeoPackage")
    ap.add_argument("out", help="folder for the photos (created)")
    ap.add_argument("--leave-out", default="", metavar="STRIPS", help="strips whose middle photos are missing")
    ap.add_argument("--too-high", default="", metavar="STRIPS", help="strips whose middle photos are 15 m high")
    ap.add_argument("--tilted", default="", metavar="STRIPS", help="strips whose middle photos are tilted 20 deg")
    ap.add_argument("--blurred", default="", metavar="STRIPS", help="strips whose middle photos exposed 1/50 s")
    ap.add_argument("--within", type=float, default=40.0, help="the middle: metres either side along the strips")
    a = ap.parse_args(argv)
    st = pyogrio.read_dataframe(a.plan, layer="camera_stations")
    summary = pyogrio.read_dataframe(a.plan, layer="plan_summary")
    info = dict(zip(summary.key, summary.value))
    turn = 90.0 if info["long_side"] == "along" else 0.0
    az = np.radians(float(info["grid_azimuth_deg"]))
    x, y = st.geometry.x.to_numpy(), st.geometry.y.to_numpy()
    middle = np.abs((x - x.mean()) * np.sin(az) + (y - y.mean()) * np.cos(az)) < a.within
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = dt.datetime(2026, 12, 14, 9, 0, 0)
    faults = {k: _strips(getattr(a, k)) for k in ("leave_out", "too_high", "tilted", "blurred")}
    for i, row in enumerate(st.itertuples()):
        hit = {k for k, s in faults.items() if middle[i] and int(row.strip) in s}
        if "leave_out" in hit:
            continue
        write_dji_photo(
            out / f"DJI_{int(row.seq):04d}.JPG",
            row.lat,
            row.lon,
            row.alt_rel_home_m + (15.0 if "too_high" in hit else 0.0),
            row.heading_deg + turn,
            pitch_deg=-70.0 if "tilted" in hit else -90.0,
            when=t0 + dt.timedelta(seconds=2 * int(row.seq)),
            exposure_s=1 / 50 if "blurred" in hit else 1 / 2000,
            focal_mm=float(info["focal_mm"]),
        )
    print(f"wrote {len(list(out.glob('*.JPG')))} photos into {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
