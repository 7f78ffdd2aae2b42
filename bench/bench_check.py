"""How fast ``flightplan check`` reads and checks a flight's photos.

A plan of about 2,000 stations is flown as DJI-like JPEGs (EXIF GPS, DJI XMP), each file
padded to a camera's size (12 MB, sparse on disk) so that reading only the header shows;
then the photos are read (``read_photos``) and checked (``check_photos``), and the outputs
written. Prints photos per second for each stage and each stage's share of the whole, all
measured in this run. ``--photos N`` changes the size; ``--smoke`` runs 200.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from flightplan_gis.area import SurveyArea  # noqa: E402
from flightplan_gis.camera import CameraDatabase  # noqa: E402
from flightplan_gis.check import check_photos  # noqa: E402
from flightplan_gis.imaging import ImagingSetup  # noqa: E402
from flightplan_gis.photos import read_photos  # noqa: E402
from flightplan_gis.plan import PlanSettings, plan_survey  # noqa: E402

sys.path.insert(0, str(ROOT / "scripts"))
from simulate_photos import write_dji_photo  # noqa: E402

FILE_BYTES = 12 * 1024 * 1024


def photo_set(folder: Path, n: int):
    """Photos of a plan over the paddock sample, at the height that gives about ``n``."""
    area = SurveyArea.read(ROOT / "sample_areas" / "paddock_with_dam.geojson")
    setup = ImagingSetup(CameraDatabase.load().get("DJI Mavic 3 Enterprise"), 12.29, long_side="across")
    height = 80.0 * (230.0 / n) ** 0.5  # images grow as 1 / height²
    plan = plan_survey(area, setup, PlanSettings(height_m=height, long_side="across"))
    height *= (plan.images / n) ** 0.5
    plan = plan_survey(area, setup, PlanSettings(height_m=height, long_side="across"))
    st = plan.stations
    t0 = dt.datetime(2026, 12, 14, 9)
    for i in range(len(st)):
        path = write_dji_photo(
            folder / f"DJI_{i:05d}.JPG",
            float(st.lat[i]),
            float(st.lon[i]),
            height,
            float(st.heading_deg[i]),
            when=t0 + dt.timedelta(seconds=2 * i),
        )
        os.truncate(path, FILE_BYTES)  # a camera-sized file; the padding is never read
    return area, setup, height, len(st)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--photos", type=int, default=2000)
    ap.add_argument("--smoke", action="store_true")
    a = ap.parse_args()
    n = 200 if a.smoke else a.photos
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "photos"
        folder.mkdir()
        area, setup, height, count = photo_set(folder, n)
        t0 = time.perf_counter()
        photos, skipped = read_photos(folder)
        t1 = time.perf_counter()
        res = check_photos(photos, area, setup, height)
        t2 = time.perf_counter()
        from flightplan_gis.check.layers import layers, write_kml
        from flightplan_gis.export.gpkg import write_layers

        write_layers(layers(res, area), Path(tmp) / "check.gpkg")
        write_kml(res, area, Path(tmp) / "check.kml")
        t3 = time.perf_counter()
    total = t3 - t0
    print(
        f"{count} photos of {FILE_BYTES / 2**20:.0f} MB, {len(skipped)} skipped; promise kept on "
        f"{100 * res.promised:.2f} %"
    )
    print(f"{'stage':8s} {'photos/s':>9s} {'share':>6s}")
    for name, dt_s in (("read", t1 - t0), ("check", t2 - t1), ("write", t3 - t2), ("all", total)):
        print(f"{name:8s} {count / dt_s:9.0f} {dt_s / total:6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
