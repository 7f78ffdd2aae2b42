"""The photo check's gap map in the guide (docs/check_gaps.png): a ``flightplan check``
output folder drawn as the check's report draws it (``flightplan_gis.check.report.gap_map``).

    python scripts/render_check_map.py CHECK_DIR docs/check_gaps.png

The survey area's outline, every photo's footprint as flown (the flagged ones in orange),
the gaps filled by cause, and the reflight's flight lines dashed when the folder has them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pyogrio

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from flightplan_gis.check.report import gap_map  # noqa: E402
from flightplan_gis.report_figures import png_bytes  # noqa: E402


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder, out = Path(argv[0]), Path(argv[1])
    gpkg = folder / "check.gpkg"
    fps = pyogrio.read_dataframe(gpkg, layer="photo_footprints")
    gaps = pyogrio.read_dataframe(gpkg, layer="gaps")
    area = pyogrio.read_dataframe(gpkg, layer="survey_area")
    info = dict(zip(*pyogrio.read_dataframe(gpkg, layer="check_summary")[["key", "value"]].T.values))
    reflight = sorted(folder.glob("*_reflight.gpkg"))
    lines = list(pyogrio.read_dataframe(reflight[0], layer="flight_lines").geometry) if reflight else []
    title = (
        f"{info['area_name']}: promise kept on {float(info['promised_pct']):.1f} % ({info['photos']} photos, "
        f"{info['gaps']} gaps)" + ("; dashed: the reflight" if lines else "")
    )
    fig = gap_map(
        area.geometry.iloc[0],
        list(fps.geometry),
        list(fps["faults"]),
        list(gaps.geometry),
        list(gaps["cause"]),
        lines,
        title,
        fps.crs.to_epsg(),
    )
    out.write_bytes(png_bytes(fig))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
