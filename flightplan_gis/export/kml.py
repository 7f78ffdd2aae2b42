"""Google Earth: KML and KMZ (simplekml).

Folders for the survey area, flight lines, camera stations and footprints; one shared
style a kind. Stations are extruded points at their true altitude: ``absolute`` (the
DEM's elevations) when the plan was made over a DEM, otherwise ``relativeToGround`` (with
no terrain model the plan keeps a constant height above ground, which is what that mode
draws; the document's description says which). Footprints and the area are clamped to the
ground and tessellated. Each station's balloon shows its sequence, strip, height and GSD.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING

import numpy as np
import shapely
import simplekml
import simplekml.base

from .. import hooks
from .common import flight_line_xyz

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..model import FlightPlan, FlightSegment

#: simplekml names objects by bare numbers, which are not XML names (xs:ID): prefixed here.
ID_PREFIX = "fp"


def kml_style(
    color: str,
    width: float = 2.0,
    fill: str | None = None,
    icon_scale: float | None = None,
    icon: str = "http://maps.google.com/mapfiles/kml/shapes/camera.png",
) -> simplekml.Style:
    s = simplekml.Style()
    s.linestyle.color = color
    s.linestyle.width = width
    if fill is not None:
        s.polystyle.color = fill
    if icon_scale is not None:
        s.iconstyle.scale = icon_scale
        s.iconstyle.color = color
        s.iconstyle.icon.href = icon
        s.labelstyle.scale = 0
    return s


def _ring(coords: Iterable[Iterable[float]]) -> list[tuple[float, float]]:
    return [(float(x), float(y)) for x, y in coords]


def build(plan: FlightPlan) -> tuple[simplekml.Kml, str, str]:
    """The document with its styles and the small folders (area, no-fly zones, promise gaps,
    flight lines, home), and the ids of the station and footprint styles."""
    # simplekml numbers its ids from a process-wide counter: restart it so that the same
    # plan gives the same bytes
    simplekml.base.Kmlable._globalid = 0
    s = plan.summary()
    absolute = plan.stations.alt_amsl_m is not None
    doc = simplekml.Kml(name=f"Flight plan: {plan.area.name}")
    doc.document.description = (
        f"{s.camera} {s.focal_mm:g} mm at {s.height_m:.1f} m above ground, GSD {s.gsd_cm:.2f} cm; "
        f"{s.images} images on {s.strips} strips, azimuth {s.azimuth_deg:.1f} deg; "
        f"{s.flight_time_min:.1f} min in {s.flights} flight(s). "
        + (
            "Station altitudes are absolute, from the DEM's elevations plus the height above ground."
            if absolute
            else "Station altitudes are relativeToGround: the plan keeps a constant height above flat ground "
            "(no terrain model)."
        )
    )
    has_gaps = plan.promise_gaps is not None and not plan.promise_gaps.is_empty
    styles = {
        "area": kml_style("ff00ffff", 2.5, "3300ffff"),
        "line": kml_style("ff0000ff", 2.0),
        "station": kml_style("ffffffff", 1.0, icon_scale=0.6),
        "footprint": kml_style("9900ff00", 1.0, "1a00ff00"),
        "no_fly": kml_style("ff0000ff", 2.5, "600000ff"),
        "home": kml_style(
            "ff00a5ff", 1.0, icon_scale=1.1, icon="http://maps.google.com/mapfiles/kml/shapes/heliport.png"
        ),
    }
    if has_gaps:
        styles["gap"] = kml_style("ff0080ff", 2.0, "990080ff")
    if plan.ground_control is not None:
        target = "http://maps.google.com/mapfiles/kml/shapes/target.png"
        styles["gcp"] = kml_style("ff0000ff", 1.0, icon_scale=1.0, icon=target)
        styles["check"] = kml_style("ffff0000", 1.0, icon_scale=1.0, icon=target)
    for sty in styles.values():
        doc.document.styles.append(sty)
    _area_folders(doc, plan, styles, has_gaps)
    _line_folder(doc, plan, styles, absolute)
    return doc, styles["station"].id, styles["footprint"].id


def clamped_polygon(
    folder: simplekml.Folder, name: str, rings: Sequence[Iterable[Iterable[float]]], style: simplekml.Style
) -> None:
    """A polygon on the ground: lon/lat rings, the first the outer one."""
    pg = folder.newpolygon(
        name=name, outerboundaryis=_ring(_unshift(rings[0])), innerboundaryis=[_ring(_unshift(r)) for r in rings[1:]]
    )
    pg.tessellate = 1
    pg.altitudemode = simplekml.AltitudeMode.clamptoground
    pg.style = style


def _area_folders(doc: simplekml.Kml, plan: FlightPlan, styles: dict[str, simplekml.Style], has_gaps: bool) -> None:
    """The survey area, the no-fly zones and the promise's gaps, clamped to the ground."""
    f_area = doc.newfolder(name="Survey area")
    for poly in _parts(plan.area.wgs84):
        clamped_polygon(
            f_area, plan.area.name, [poly.exterior.coords, *(r.coords for r in poly.interiors)], styles["area"]
        )
    if plan.settings.no_fly is not None and not plan.settings.no_fly.is_empty:
        f_nf = doc.newfolder(name="No-fly zones")
        for poly in _parts(plan.settings.no_fly):
            clamped_polygon(
                f_nf,
                "no-fly",
                [np.column_stack(plan.area.lonlat(*np.asarray(poly.exterior.coords).T))],
                styles["no_fly"],
            )
    if has_gaps:
        cov = plan.coverage
        f_gap = doc.newfolder(name="Promise gaps")
        f_gap.description = (
            f"Where the area is not seen by {cov.forward_images} images of one strip and from "
            f"{cov.side_strips} strips: {cov.gap_m2 or 0:,.0f} m²"
        )
        for poly in _parts(shapely.get_parts(plan.promise_gaps)):
            if poly.geom_type != "Polygon" or poly.is_empty:
                continue
            rings = [
                np.column_stack(plan.area.lonlat(*np.asarray(r.coords).T)) for r in [poly.exterior, *poly.interiors]
            ]
            clamped_polygon(f_gap, "gap", rings, styles["gap"])


def _line_folder(doc: simplekml.Kml, plan: FlightPlan, styles: dict[str, simplekml.Style], absolute: bool) -> None:
    """The flight lines, from home on the ground through every waypoint back down to home,
    and the home placemark."""
    mode = simplekml.AltitudeMode.absolute if absolute else simplekml.AltitudeMode.relativetoground
    f_lines = doc.newfolder(name="Flight lines")
    by_flight: dict[int, list[FlightSegment]] = {}
    for sg in plan.segments:
        by_flight.setdefault(sg.flight, []).append(sg)
    for fl in plan.flights:
        x, y, z = flight_line_xyz(plan, fl, by_flight[fl.number], "amsl" if absolute else "home").T
        lon, lat = plan.area.lonlat(x, y)
        ln = f_lines.newlinestring(
            name=f"Flight {fl.number}", coords=[(float(a), float(b), float(c)) for a, b, c in zip(lon, lat, z)]
        )
        ln.altitudemode = mode
        ln.style = styles["line"]
    hlon, hlat = plan.home_lonlat
    home = doc.newpoint(
        name="Home",
        coords=[(hlon, hlat)],
        description="Take-off and landing point"
        + (f", ground {plan.home_ground_m:.1f} m AMSL" if plan.home_ground_m is not None else ""),
    )
    home.style = styles["home"]
    gc = plan.ground_control
    if gc is not None:
        f_gc = doc.newfolder(name="Ground control")
        for p in gc.points:
            pt = f_gc.newpoint(
                name=p.id,
                coords=[(p.lon, p.lat)],
                description=(
                    f"{'Control point' if p.role == 'control' else 'Checkpoint'}: seen by {p.images_one_flight} photos "
                    f"of one flight from {p.strips} strips; easting {p.x:.3f} m, northing {p.y:.3f} m, "
                    f"EPSG:{plan.area.utm_epsg}"
                ),
            )
            pt.style = styles["gcp" if p.role == "control" else "check"]


def _station_folder(plan: FlightPlan, style_id: str, chunk: int = 20_000) -> Iterator[str]:
    """The camera stations folder as KML text, streamed in chunks (one Placemark a station,
    elements in the OGC schema's order); written directly, not through simplekml objects,
    so a million stations take seconds and little memory."""
    st = plan.stations
    absolute = st.alt_amsl_m is not None
    mode = "absolute" if absolute else "relativeToGround"
    z = st.alt_amsl_m if absolute else st.height_agl_m
    gsd_cm = plan.station_gsd_m() * 100
    yield "<Folder><name>Camera stations</name>"
    for i0 in range(0, len(st), chunk):
        sl = slice(i0, i0 + chunk)
        yield "".join(
            f"<Placemark><name>{q}</name><description>Station {q}&lt;br/&gt;strip {k}, flight {f}&lt;br/&gt;"
            f"height {h:.1f} m above ground&lt;br/&gt;GSD {g:.2f} cm</description><styleUrl>#{style_id}</styleUrl>"
            f"<Point><extrude>1</extrude><altitudeMode>{mode}</altitudeMode>"
            f"<coordinates>{lo!r},{la!r},{zz!r}</coordinates></Point></Placemark>"
            for q, k, f, h, g, lo, la, zz in zip(
                st.seq[sl].tolist(),
                st.strip[sl].tolist(),
                st.flight[sl].tolist(),
                st.height_agl_m[sl].tolist(),
                gsd_cm[sl].tolist(),
                st.lon[sl].tolist(),
                st.lat[sl].tolist(),
                np.asarray(z, dtype=float)[sl].tolist(),
            )
        )
    yield "</Folder>"


def _footprint_folder(plan: FlightPlan, step: int, style_id: str, chunk: int = 20_000) -> Iterator[str]:
    """Every ``step``-th footprint, clamped to the ground, as streamed KML text."""
    title = "Footprints" + (f" (every {step}th)" if step > 1 else "")
    corners = plan.footprint_corners()[::step]
    seqs = plan.stations.seq[::step]
    lon, lat = plan.area.lonlat(corners[..., 0].ravel(), corners[..., 1].ravel())
    lon, lat = lon.reshape(-1, 4), lat.reshape(-1, 4)
    yield f"<Folder><name>{title}</name>"
    for i0 in range(0, len(seqs), chunk):
        rows = zip(seqs[i0 : i0 + chunk].tolist(), lon[i0 : i0 + chunk].tolist(), lat[i0 : i0 + chunk].tolist())
        yield "".join(
            f"<Placemark><name>footprint {q}</name><styleUrl>#{style_id}</styleUrl><Polygon><tessellate>1</tessellate>"
            "<altitudeMode>clampToGround</altitudeMode><outerBoundaryIs><LinearRing><coordinates>"
            + " ".join(f"{x!r},{y!r},0.0" for x, y in zip(xs + xs[:1], ys + ys[:1]))
            + "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>"
            for q, xs, ys in rows
        )
    yield "</Folder>"


def document_chunks(plan: FlightPlan, footprint_step: int = 1) -> Iterator[str]:
    """The whole KML document as text chunks: simplekml for the document, its styles and the
    small folders; the stations and footprints streamed after them."""
    doc, station_style, fp_style = build(plan)
    text = schema_order(doc.kml(format=False))
    station_style, fp_style = ID_PREFIX + station_style, ID_PREFIX + fp_style
    end = text.rindex("</Document>")
    yield text[:end]
    yield from _station_folder(plan, station_style)
    if footprint_step:
        yield from _footprint_folder(plan, footprint_step, fp_style)
    yield text[end:]


def schema_order(text: str) -> str:
    """simplekml's document made valid against the OGC KML 2.2 schema: ids that are XML names
    (``fp12``, not ``12``, and the ``styleUrl`` references with them), and the Document's
    shared styles after its name and description, where the schema puts StyleSelectors."""
    import re

    text = re.sub(r' id="(\d+)"', rf' id="{ID_PREFIX}\1"', text)
    text = re.sub(r"<styleUrl>#(\d+)</styleUrl>", rf"<styleUrl>#{ID_PREFIX}\1</styleUrl>", text)
    m = re.match(
        r"(.*?<Document[^>]*>)((?:<Style [^>]*>.*?</Style>)*)(<name>.*?</name>)?(<description>.*?</description>)?",
        text,
        flags=re.S,
    )
    if m is None:  # simplekml always writes a Document; nothing to move otherwise
        return text
    head, styles, name, desc = m.group(1), m.group(2), m.group(3) or "", m.group(4) or ""
    return head + name + desc + styles + text[m.end() :]


def _parts(g: BaseGeometry | np.ndarray) -> list[BaseGeometry]:
    if isinstance(g, np.ndarray):
        return list(g)
    return list(getattr(g, "geoms", [g]))


def _unshift(coords: Iterable[Iterable[float]]) -> list[tuple[float, float]]:
    return [(((x + 180.0) % 360.0) - 180.0, y) for x, y in coords]


def write(plan: FlightPlan, path: str | os.PathLike[str], footprint_step: int = 1, kmz: bool = False) -> None:
    chunks = document_chunks(plan, footprint_step)
    if not kmz:
        with open(path, "w", encoding="utf-8") as fh:
            for c in chunks:  # a cancel stops the file between two chunks
                hooks.poll()
                fh.write(c)
        return
    # a KMZ is a zip with one top-level doc.kml; fixed timestamps keep it byte-identical
    import zipfile

    info = zipfile.ZipInfo("doc.kml", date_time=(2020, 1, 1, 0, 0, 0))
    info.compress_type = zipfile.ZIP_DEFLATED
    with zipfile.ZipFile(path, "w") as z, z.open(info, "w") as fh:
        for c in chunks:
            hooks.poll()
            fh.write(c.encode("utf-8"))
