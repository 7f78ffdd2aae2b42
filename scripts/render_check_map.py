"""The README's gap map: a ``flightplan check`` output folder drawn with matplotlib.

    python scripts/render_check_map.py CHECK_DIR docs/check_gaps.png

Draws the survey area's outline, every photo's footprint as flown (the flagged ones in orange), the gaps in red with their
cause, and the reflight's flight lines when the folder has them.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pyogrio  # noqa: E402


def _outline(ax, geom, **kw):
    for poly in getattr(geom, "geoms", [geom]):
        for ring in [poly.exterior, *poly.interiors]:
            x, y = ring.xy
            ax.plot(x, y, **kw)


def _fill(ax, geom, **kw):
    for poly in getattr(geom, "geoms", [geom]):
        x, y = poly.exterior.xy
        ax.fill(x, y, **kw)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    folder, out = Path(argv[0]), Path(argv[1])
    gpkg = folder / "check.gpkg"
    fps = pyogrio.read_dataframe(gpkg, layer="photo_footprints")
    gaps = pyogrio.read_dataframe(gpkg, layer="gaps")
    info = dict(zip(*pyogrio.read_dataframe(gpkg, layer="check_summary")[["key", "value"]].T.values))
    fig, ax = plt.subplots(figsize=(8, 6), dpi=110)
    for geom, faults in zip(fps.geometry, fps["faults"]):
        if faults:
            _fill(ax, geom, facecolor="#ffa50033", edgecolor="#e08000", linewidth=0.8)
        else:
            _outline(ax, geom, color="#2e8b57", linewidth=0.25, alpha=0.5)
    colours = {"missing photos": "#d62728", "too_high": "#9467bd", "tilted": "#1f77b4", "blurred": "#8c564b"}
    for geom, cause, m2 in zip(gaps.geometry, gaps["cause"], gaps["area_m2"]):
        _fill(ax, geom, facecolor=colours.get(cause.split(", ")[0], "#d62728"), alpha=0.75, edgecolor="black",
              linewidth=0.6)
        c = geom.representative_point()
        ax.annotate(f"{cause}\n{m2:,.0f} m²", (c.x, c.y), fontsize=8, ha="center", va="center",
                    bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8})
    reflight = sorted(folder.glob("*_reflight.gpkg"))
    if reflight:
        lines = pyogrio.read_dataframe(reflight[0], layer="flight_lines")
        for g in lines.geometry:
            for part in getattr(g, "geoms", [g]):
                x, y = part.xy
                ax.plot(x, y, color="#1f3a93", linewidth=0.9, linestyle="--")
    for geom in pyogrio.read_dataframe(gpkg, layer="survey_area").geometry:
        _outline(ax, geom, color="black", linewidth=1.4)
    ax.set_aspect("equal")
    ax.set_title(f"{info['area_name']}: promise kept on {float(info['promised_pct']):.1f} % "
                 f"({info['photos']} photos, {info['gaps']} gaps); dashed: the reflight", fontsize=10)
    ax.set_xlabel(f"UTM easting (m), EPSG:{fps.crs.to_epsg()}")
    ax.set_ylabel("northing (m)")
    ax.ticklabel_format(useOffset=False, style="plain")
    fig.tight_layout()
    fig.savefig(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
