"""The check's outputs: its layers (core: numpy and shapely), ``check.gpkg`` (through
:mod:`flightplan_gis.export.gpkg`) and ``check.kml`` for Google Earth (simplekml).

Layers: ``survey_area``, ``photo_footprints`` (each photo's ground footprint as flown, with its file, time,
strip, height, GSD, blur, tilt and flags), ``photo_centres`` (where each was taken), ``gaps``
(where the promise is not kept, with the cause and area) and the non-spatial
``check_summary`` (key, value). CRS: the area's UTM zone.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, TypedDict

import numpy as np
import shapely

from ..export.layers import Layer
from .faults import ONE_BY_ONE, Fault, in_words

if TYPE_CHECKING:
    from ..area import SurveyArea
    from .verdict import CheckResult


def _name(path: str) -> str:
    return Path(path).name


class CheckSummary(TypedDict):
    """The check's verdict in numbers (:func:`summary`)."""

    area_name: str
    area_m2: float
    photos: int
    skipped: int
    usable: int
    too_high: int
    tilted: int
    blurred: int
    outside_area: int
    strips: int
    promised_pct: float
    forward_images: int
    side_strips: int
    gaps: int
    gap_m2: float
    gap_m2_by_cause: dict[str, float]
    planned_height_m: float
    planned_gsd_cm: float
    gsd_cm_median: float
    gsd_cm_max: float
    blur_px_max: float
    height_m_median: float
    heights: str


def summary(result: CheckResult, area: SurveyArea, skipped: Sequence[tuple[str, str]] = ()) -> CheckSummary:
    """The verdict in numbers, the keys of ``--json`` and the ``check_summary`` table."""
    r = result
    causes = [c for c in (*ONE_BY_ONE, Fault(0)) if any(g.put_down_to(c) for g in r.gaps)]
    return {
        "area_name": area.name,
        "area_m2": round(area.area_m2, 1),
        "photos": len(r.photos),
        "skipped": len(skipped),
        "usable": int(r.usable.sum()),
        "too_high": r.flagged(Fault.TOO_HIGH),
        "tilted": r.flagged(Fault.TILTED),
        "blurred": r.flagged(Fault.BLURRED),
        "outside_area": r.outside,
        "strips": int(len(np.unique(r.strip))),
        "promised_pct": round(100.0 * r.promised, 2),
        "forward_images": r.forward_views,
        "side_strips": r.side_views,
        "gaps": len(r.gaps),
        "gap_m2": round(r.gap_area_m2(), 1),
        # the main cause first
        "gap_m2_by_cause": dict(
            sorted(((in_words(c), round(r.gap_area_m2(c), 1)) for c in causes), key=lambda kv: -kv[1])
        ),
        "planned_height_m": round(r.planned_height_m, 2),
        "planned_gsd_cm": round(100.0 * r.planned_gsd_m, 3),
        "gsd_cm_median": round(100.0 * float(np.median(r.gsd_m)), 3),
        "gsd_cm_max": round(100.0 * float(np.max(r.gsd_m)), 3),
        "blur_px_max": round(float(np.max(r.blur_px)), 3),
        "height_m_median": round(float(np.median(r.height_m)), 2),
        "heights": r.heights,
    }


def layers(result: CheckResult, area: SurveyArea, skipped: Sequence[tuple[str, str]] = ()) -> dict[str, Layer]:
    r = result
    crs = f"EPSG:{area.utm_epsg}"
    attrs = {
        "file": np.array([_name(p.path) for p in r.photos], dtype=object),
        "time": np.array([p.time.isoformat() if p.time else "" for p in r.photos], dtype=object),
        "strip": r.strip.astype("int32"),
        "lon": np.array([p.lon for p in r.photos]),
        "lat": np.array([p.lat for p in r.photos]),
        "height_m": np.round(r.height_m, 3),
        "gsd_cm": np.round(r.gsd_m * 100, 4),
        "blur_px": np.round(r.blur_px, 3),
        "tilt_deg": np.round(r.tilt_deg, 2),
        "exposure_s": np.array([p.exposure_s if p.exposure_s else np.nan for p in r.photos]),
        "faults": np.array([str(f) for f in r.flags], dtype=object),
        "usable": r.usable.astype("int32"),
        "in_area": r.inside.astype("int32"),
    }
    gaps = [g.polygon for g in r.gaps]
    s = summary(r, area, skipped)
    return {
        "survey_area": Layer(
            "survey_area",
            {"name": np.array([area.name], dtype=object)},
            np.array([area.utm], dtype=object),
            crs,
            "MultiPolygon",
            "The survey area checked",
        ),
        "photo_footprints": Layer(
            "photo_footprints",
            attrs,
            np.asarray(r.footprints, dtype=object),
            crs,
            "Polygon",
            "Each photo's ground footprint as flown (through its gimbal's attitude), with its "
            "height above ground, GSD, motion blur, tilt and why it cannot serve the plan",
        ),
        "photo_centres": Layer(
            "photo_centres",
            dict(attrs),
            shapely.points(r.x, r.y),
            crs,
            "Point",
            "Where each photo was taken (EXIF GPS)",
        ),
        "gaps": Layer(
            "gaps",
            {
                "cause": np.array([g.cause for g in r.gaps], dtype=object),
                "area_m2": np.round(np.array([g.area for g in gaps], dtype=float), 2),
            },
            np.array(gaps, dtype=object),
            crs,
            "Polygon",
            f"Where the area is not seen by {r.forward_views} photos of one strip and from "
            f"{r.side_views} strips, and why",
        ),
        "check_summary": Layer(
            "check_summary",
            {"key": np.array(list(s), dtype=object), "value": np.array([str(v) for v in s.values()], dtype=object)},
            None,
            None,
            None,
            "The check's verdict in numbers",
        ),
    }


def write_kml(result: CheckResult, area: SurveyArea, path: str | os.PathLike[str]) -> None:
    """Google Earth: the area, the gaps (red, with their cause), the flagged photos'
    footprints (orange) and every photo's position (its balloon: file, strip, height, GSD,
    blur, tilt and flags)."""
    import simplekml
    import simplekml.base

    from ..export.kml import clamped_polygon, kml_style, schema_order

    simplekml.base.Kmlable._globalid = 0
    r = result
    s = summary(r, area)
    doc = simplekml.Kml(name=f"Photo check: {area.name}")
    doc.document.description = (
        f"{s['photos']} photos, {s['usable']} usable; the promise kept on "
        f"{s['promised_pct']:.1f} % of the area; {s['gaps']} gap(s), {s['gap_m2']:,.0f} m²"
    )
    st = {
        "area": kml_style("ff00ffff", 2.5, "2200ffff"),
        "gap": kml_style("ff0000ff", 2.0, "990000ff"),
        "flagged": kml_style("ff00a5ff", 1.5, "3300a5ff"),
        "photo": kml_style("ffffffff", 1.0, icon_scale=0.5),
        "bad": kml_style("ff0000ff", 1.0, icon_scale=0.7),
    }
    for sty in st.values():
        doc.document.styles.append(sty)
    f_area = doc.newfolder(name="Survey area")
    for poly in getattr(area.wgs84, "geoms", [area.wgs84]):
        clamped_polygon(f_area, area.name, [poly.exterior.coords, *(x.coords for x in poly.interiors)], st["area"])
    f_gap = doc.newfolder(name="Gaps")
    for gap in r.gaps:
        cause = gap.cause
        for poly in getattr(gap.polygon, "geoms", [gap.polygon]):
            rings = [np.column_stack(area.lonlat(*np.asarray(x.coords).T)) for x in [poly.exterior, *poly.interiors]]
            clamped_polygon(f_gap, f"gap: {cause} ({poly.area:,.0f} m²)", rings, st["gap"])
    f_fp = doc.newfolder(name="Flagged footprints")
    for j in np.flatnonzero(~r.usable).tolist():
        ring = np.column_stack(area.lonlat(*np.asarray(r.footprints[j].exterior.coords).T))
        clamped_polygon(f_fp, f"{_name(r.photos[j].path)}: {r.flags[j]}", [ring], st["flagged"])
    f_ph = doc.newfolder(name="Photos")
    for i, p in enumerate(r.photos):
        pt = f_ph.newpoint(name=_name(p.path), coords=[(p.lon, p.lat)])
        pt.description = (
            f"strip {r.strip[i]}, {r.height_m[i]:.1f} m above ground, GSD {100 * r.gsd_m[i]:.2f} cm, "
            f"blur {r.blur_px[i]:.2f} px, tilt {r.tilt_deg[i]:.1f} deg" + (f"; {r.flags[i]}" if r.flags[i] else "")
        )
        pt.style = st["bad"] if r.flags[i] else st["photo"]
    Path(path).write_text(schema_order(doc.kml(format=False)), encoding="utf-8")
