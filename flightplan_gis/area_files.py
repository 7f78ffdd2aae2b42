"""Survey area files: plain KML, KMZ and GeoJSON read without GDAL, GeoPackage and Shapefile
through pyogrio, each checked before GDAL sees it (well-formed XML, a KMZ's size and ratio,
every ring closed); their polygons in lon/lat and a name for the outputs."""

from __future__ import annotations

import re
import warnings
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import numpy.typing as npt
import shapely
from pyproj import CRS
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from .errors import AreaError

if TYPE_CHECKING:
    import os

    import geopandas as gpd

#: an area file's features as a plain reader reads them: (name, polygons) each
_Features = list[tuple[str, list[Polygon]]]

#: Safety limits on KMZ archives: uncompressed size, and size over compressed size.
KMZ_MAX_BYTES = 256 * 1024 * 1024


KMZ_MAX_RATIO = 200


READABLE = (".kml", ".kmz", ".geojson", ".json", ".gpkg", ".shp", ".zip")

_WGS84 = CRS.from_epsg(4326)


def _check_xml_text(head: bytes, where: str) -> None:
    """Reject document type declarations: real KML has none, and entities are an attack."""
    probe = head[:65536].lower()
    if b"<!doctype" in probe or b"<!entity" in probe:
        raise AreaError(
            f"{where} declares a DOCTYPE or entities, which KML never needs; they are not expanded "
            "for safety: remove the declaration"
        )


_KML_POLYGON = re.compile(rb"<(?:[\w-]+:)?Polygon\b.*?</(?:[\w-]+:)?Polygon\s*>", re.S)


_KML_OUTER = re.compile(rb"<(?:[\w-]+:)?outerBoundaryIs\b")


def _check_kml_rings(data: bytes, where: str) -> None:
    """A KML Polygon has one outer boundary. GDAL keeps the first of several and drops the
    rest without a word (a field lost from the plan): refuse such a polygon instead."""
    for k, m in enumerate(_KML_POLYGON.finditer(data), start=1):
        n = len(_KML_OUTER.findall(m.group(0)))
        if n > 1:
            raise AreaError(
                f"{where}: polygon {k} has {n} outer boundaries, and KML allows one; write each as its own "
                "Polygon (inside a MultiGeometry to keep them one feature)"
            )


def _check_kmz(path: Path) -> None:
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError):
        raise AreaError(f"{path} is not a KMZ (zip) archive; re-save it from Google Earth") from None
    with zf:
        infos = zf.infolist()
        kmls = [i for i in infos if i.filename.lower().endswith(".kml")]
        if not kmls:
            raise AreaError(f"{path} holds no .kml document; a KMZ needs a doc.kml inside")
        total = sum(i.file_size for i in infos)
        packed = max(1, sum(i.compress_size for i in infos))
        if total > KMZ_MAX_BYTES or total / packed > KMZ_MAX_RATIO:
            raise AreaError(
                f"{path} would expand to {total / 1e6:.0f} MB ({total / packed:.0f}x its size); "
                "refusing to unpack it (not a survey area?)"
            )
        for info in kmls:
            data = _member(zf, info, path)
            _check_xml_text(data[:65536], f"{path}:{info.filename}")
            _check_kml_rings(data, f"{path}:{info.filename}")


def _member(zf: zipfile.ZipFile, info: zipfile.ZipInfo, path: Path) -> bytes:
    """One member of an archive, whole: a damaged one (bad checksum, truncated or corrupt
    data, a compression or encryption it cannot undo) refused by name."""
    try:
        with zf.open(info) as fh:
            return fh.read()
    except RuntimeError as exc:  # encrypted
        why = str(exc).split(",")[0] if "encrypted" in str(exc).lower() else "cannot be read"
    except NotImplementedError:
        why = "uses a compression this reader cannot undo"
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as exc:
        why = f"is damaged ({str(exc).strip() or type(exc).__name__})"
    raise AreaError(f"{path}: its member {info.filename} {why}; re-save the KMZ (or extract and give its .kml)")


def read_frame(path: Path, layer: str | None) -> gpd.GeoDataFrame:
    """Read every layer (or one) with geopandas' pyogrio engine into one GeoDataFrame (EPSG:4326)."""
    import geopandas as gpd
    import pandas as pd
    import pyogrio

    try:
        layers = [str(row[0]) for row in pyogrio.list_layers(path)]
    except Exception as exc:  # pyogrio raises DataSourceError and friends
        raise AreaError(_unreadable(path, exc)) from None
    if not layers:
        raise AreaError(f"{path} has no layers: it holds no features; give the file with the area's polygon")
    if layer is not None:
        if layer not in layers:
            raise AreaError(f"{path} has no layer {layer!r}; its layers: {', '.join(layers[:20])}")
        layers = [layer]
    own = _own_area_layer(layers) if layer is None else None
    if own is not None:
        # this planner's own output (a plan's or a photo check's): its area is that layer, not
        # the layer united with every footprint, flight line and gap beside it
        layers = [own]
    frames = []
    notes: list[str] = []
    for name in layers:
        df = _read_layer(path, name)
        if not isinstance(df, gpd.GeoDataFrame) or "geometry" not in df:
            continue  # a table without geometry (the planner's own plan_summary, say)
        if df.crs is None and len(df):
            minx, miny, maxx, maxy = df.total_bounds
            if not (-180 <= minx <= 360 and -180 <= maxx <= 360 and miny >= -90.5 and maxy <= 90.5):
                raise AreaError(
                    f"{path} has no CRS and its coordinates ({minx:.0f}, {miny:.0f}) are not degrees: "
                    "add its .prj (or save it with a CRS)"
                )
            df = df.set_crs(4326)
        elif df.crs is not None and not df.crs.equals(_WGS84):
            df, said = _frame_to_wgs84(df, f"{path}" + (f" (layer {name})" if len(layers) > 1 else ""))
            notes.extend(said)
        df["__layer"] = name
        frames.append(df)
    if not frames:
        raise AreaError(f"{path} has no layer with geometry; give a file with the area's polygon")
    out = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
    out.attrs["notes"] = tuple(dict.fromkeys(notes))
    return out


#: Edges of a file in lon/lat are densified to this spacing in degrees before projecting:
#: an edge is straight in lon/lat (RFC 7946), not in UTM.
DENSIFY_DEG = 0.001
#: Edges of a file in a projected CRS are straight in that CRS, not in lon/lat: they are
#: densified to this spacing (metres) in the file's CRS before reprojecting, so that a
#: 30 km straight edge keeps its course to a millimetre (the bow of a chord grows with the
#: square of its length). In a geographic CRS, to ``DENSIFY_DEG`` degrees.
SOURCE_DENSIFY_M = 50.0


def _frame_to_wgs84(df: gpd.GeoDataFrame, where: str) -> tuple[gpd.GeoDataFrame, list[str] | tuple[str, ...]]:
    """A frame in another CRS, densified in it and taken to WGS 84 lon/lat by the
    transformation PROJ ranks first for the frame's place (:mod:`.datum`): the frame and
    the notes about its datum shift."""
    from pyproj import Transformer

    from .datum import to_wgs84

    crs = df.crs
    if not (crs.is_geographic or crs.is_projected):
        raise AreaError(
            f"{where}: its CRS {crs.name!r} is a local (engineering) one, not tied to the earth; "
            "save the file in a geographic or projected CRS (WGS 84, UTM, a national grid)"
        )
    geoms = np.array(list(df.geometry), dtype=object)
    if crs.is_projected:
        unit = crs.axis_info[0].unit_conversion_factor if crs.axis_info else 1.0
        step = SOURCE_DENSIFY_M / (unit or 1.0)
    else:
        step = DENSIFY_DEG
    with np.errstate(invalid="ignore"):
        bounds = Transformer.from_crs(crs, _WGS84, always_xy=True).transform_bounds(*df.total_bounds)
    t, notes = to_wgs84(crs, bounds, where)
    if t is None:  # WGS 84 itself in another axis order (OGC:CRS84): read as lon/lat already
        return df.set_crs(4326, allow_override=True), list(notes)
    dense = shapely.segmentize(geoms, step)

    def fn(xy: np.ndarray) -> np.ndarray:
        x, y = t.transform(xy[:, 0], xy[:, 1])
        return np.column_stack([x, y])

    moved = shapely.transform(dense, fn)
    out = df.set_geometry(list(moved), crs=None).set_crs(4326, allow_override=True)
    return out, notes


#: The layer holding the area in this planner's own outputs, and the layers beside it that
#: tell those outputs apart (GeoPackage layer names; KML folder names, which GDAL reads as
#: layers).
_OWN_OUTPUTS = (
    ("survey_area", {"plan_summary", "check_summary"}),
    ("Survey area", {"Footprints", "Camera stations", "Flight lines", "Photos", "Gaps", "Flagged footprints"}),
)


def _own_area_layer(layers: list[str]) -> str | None:
    names = set(layers)
    for area, beside in _OWN_OUTPUTS:
        if area in names and names & beside:
            return area
    return None


def one_layer_of(path: Path, df: gpd.GeoDataFrame, kind: str, has: Callable[[BaseGeometry | None], object]) -> object:
    """A frame read from every layer of a multi-layer source, cut to the one layer with
    ``kind`` features; refused when several have them, since which is meant cannot be told
    (a KML's folders are not layers to its users: their features are all taken)."""
    if "__layer" not in df or path.suffix.lower() in (".kml", ".kmz"):
        return df
    names = [n for n in dict.fromkeys(df["__layer"]) if any(has(g) for g in df.geometry[df["__layer"] == n])]
    if len(names) > 1:
        shown = ", ".join(repr(n) for n in names[:8]) + (", ..." if len(names) > 8 else "")
        raise AreaError(
            f"{path} has {len(names)} layers with {kind}s ({shown}); say which holds the area with ⟦layer⟧ NAME"
        )
    return df


def _read_layer(path: Path, name: str) -> gpd.GeoDataFrame:
    import geopandas as gpd

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return gpd.read_file(path, layer=name, engine="pyogrio")
    except UnicodeDecodeError:
        try:
            return gpd.read_file(path, layer=name, engine="pyogrio", encoding="latin-1")
        except Exception as exc:
            raise AreaError(f"cannot read {path}: text is not UTF-8 ({_gdal_message(exc)})") from None
    except Exception as exc:
        df = _read_layer_leniently(path, name)
        if df is None:
            raise AreaError(_unreadable(path, exc)) from None
        return df


def _wkb_type(w: bytes) -> int:
    """The 2D geometry type of a WKB blob (3 polygon, 6 multipolygon...), ISO or EWKB."""
    if len(w) < 5:
        return 0
    t = int.from_bytes(w[1:5], "little" if w[0] == 1 else "big")
    return (t & 0x0FFFFFFF) % 1000


def _read_layer_leniently(path: Path, name: str) -> gpd.GeoDataFrame | None:
    """A layer whose features shapely cannot all build (a one-point gx:Track beside the area's
    polygon): read as WKB and keep the features that are geometries; None if none is."""
    import geopandas as gpd
    import pyogrio.raw

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            meta, _, wkb, _ = pyogrio.raw.read(path, layer=name)
    except Exception:
        return None
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        geoms = shapely.from_wkb(wkb, on_invalid="ignore")
    bad = [w for w, g in zip(wkb, geoms) if g is None and w is not None]
    if any(_wkb_type(w) in (3, 6) for w in bad):
        return None  # a broken polygon is the area's: its own error says what is wrong
    geoms = geoms[[g is not None for g in geoms]]
    if not len(geoms):
        return gpd.GeoDataFrame({"Name": []}, geometry=[], crs=meta.get("crs"))
    return gpd.GeoDataFrame({"Name": [""] * len(geoms)}, geometry=list(geoms), crs=meta.get("crs"))


_FORMAT_NAMES = {".geojson": "GeoJSON", ".json": "GeoJSON", ".gpkg": "GeoPackage", ".shp": "Shapefile",
                 ".zip": "zipped Shapefile", ".kml": "KML", ".kmz": "KMZ"}  # fmt: skip


def _unreadable(path: Path, exc: Exception) -> str:
    """What GDAL could not read, in the user's terms: what the file is not, or lacks."""
    msg = _gdal_message(exc)
    low = msg.lower()
    suffix = path.suffix.lower()
    kind = _FORMAT_NAMES.get(suffix, "GIS file")
    if suffix == ".shp" and ("shx" in low or "shape_restore_shx" in low):
        return f"{path}: its .shx index is missing; copy the Shapefile with all its files (.shp, .shx, .dbf, .prj)"
    if suffix == ".zip":
        try:
            with zipfile.ZipFile(path) as zf:
                names = [n.lower() for n in zf.namelist()]
        except (zipfile.BadZipFile, OSError):
            return f"{path} is not a zip archive; give the Shapefile zipped with all its files"
        shps = [n for n in names if n.endswith(".shp")]
        if not shps:
            return f"{path} holds no Shapefile (.shp); zip the Shapefile with all its files"
        stem = shps[0][:-4]
        lacking = [e for e in (".shx", ".dbf") if stem + e not in names]
        if lacking:
            return (
                f"{path}: the zipped Shapefile lacks its {' and '.join(lacking)}; "
                "zip all its files (.shp, .shx, .dbf, .prj)"
            )
    if "linearring" in low and "closed" in low:
        return (
            f"{path}: a polygon's outline is not closed (its last point must repeat the first, and it needs "
            "three corners or more), or its coordinates use ',' as the decimal separator (KML needs '.')"
        )
    if "gpkg_contents" in low or "gpkg_spatial_ref_sys" in low:
        return f"{path} is not a GeoPackage with layers (its GeoPackage tables are missing); save it again from QGIS"
    if "invalid root element" in low or "not well-formed" in low:
        return _not_kml(path, kind)
    if "not recognized as" in low or "not a supported" in low or "unsupported" in low:
        head = path.read_bytes()[:512].lstrip().lower() if path.is_file() else b""
        if head.startswith((b"<!doctype html", b"<html")):
            return f"{path} is a web page (HTML), not a {kind}: download the file itself"
        return f"{path} is not a readable {kind} (its content is not one); check the file, or its extension"
    return f"cannot read {path}: {msg}"


def _not_kml(path: Path, kind: str) -> str:
    """A file that is not what its extension says: what it looks like instead."""
    head = path.read_bytes()[:512].lstrip().lower() if path.is_file() else b""
    if head.startswith((b"<!doctype html", b"<html")) or b"<html" in head:
        return f"{path} is a web page (HTML), not a {kind}: download the file itself"
    if head.startswith(b"{"):
        return f"{path} is GeoJSON, not {kind}: rename it .geojson"
    return f"{path} is not a readable {kind} (not well-formed XML with a <kml> root); check the file, or its extension"


def _gdal_message(exc: Exception) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return text[:300]


class Polygons(NamedTuple):
    """The polygons of an area file, lon/lat, as one geometry; a name for the outputs; and
    what was said reading it (the datum shift from the file's CRS)."""

    geom: BaseGeometry
    name: str
    notes: tuple[str, ...] = ()


def read_polygons(
    path: str | os.PathLike[str], layer: str | None = None, feature: str | None = None, no_fly: bool = False
) -> Polygons:
    """All polygons of a file (lon/lat) as one geometry, and a name for the outputs;
    ``no_fly``: the file is the no-fly zones' (for the messages)."""
    path = Path(path)
    if not path.exists():
        raise AreaError(f"{path} does not exist")
    if path.is_dir():
        raise AreaError(f"{path} is a folder; give the area file")
    suffix = path.suffix.lower()
    if suffix not in READABLE:
        raise AreaError(f"{path}: unknown format {suffix or '(none)'}; use KML, KMZ, GeoJSON, GeoPackage or Shapefile")
    if path.stat().st_size == 0:
        raise AreaError(f"{path} is empty")
    data: bytes | None = None  # a KML's bytes, read once for the checks and the plain reader
    if suffix == ".kml":
        data = path.read_bytes()
        head = data[:512].lstrip().lower()
        if head.startswith((b"<!doctype html", b"<html", b"{")):
            raise AreaError(_not_kml(path, "KML"))
        _check_xml_text(data[:65536], str(path))
        _check_kml_rings(data, str(path))
    elif suffix == ".kmz":
        _check_kmz(path)
    fast = _read_plain(path, suffix, data) if layer is None else None
    if fast is not None:
        return _pick_feature(path, fast, feature)
    df = read_frame(path, layer)
    if layer is None:
        df = one_layer_of(path, df, "polygon", polygons_only)
    name_col = next((c for c in ("name", "Name", "NAME") if c in df.columns), None)
    if feature is not None:
        if name_col is None:
            raise AreaError(f"{path}: features have no names, so ⟦feature⟧ cannot pick one")
        names = df[name_col].astype(str)
        pick = df[names == feature]
        if pick.empty:
            known = sorted({n for n, g in zip(names, df.geometry) if polygons_only(g)})
            raise AreaError(f"{path}: no feature named {feature!r}; polygons: {', '.join(known[:10]) or 'none'}")
        df = pick
    polys = [p for g in df.geometry for p in polygons_only(g)]
    if not polys:
        kinds = sorted({g.geom_type for g in df.geometry if g is not None})
        found = ", ".join(kinds) if kinds else f"{len(df)} feature(s) without geometry" if len(df) else "no features"
        if no_fly:
            raise AreaError(f"{path} (⟦no_fly⟧): no polygon (found {found}); no-fly zones must be polygons")
        hint = " (a line: give ⟦corridor_width_m⟧ to map a corridor along it)" if "LineString" in found else ""
        raise AreaError(f"{path}: no polygon to survey (found {found}); the area must be a polygon{hint}")
    geom = shapely.union_all(polys) if len(polys) > 1 else polys[0]
    name = feature if feature is not None else path.stem
    return Polygons(geom, safe_name(name), tuple(df.attrs.get("notes", ())))


def _pick_feature(path: Path, features: _Features, feature: str | None) -> Polygons:
    """(name, polygons) features -> the area (all, or the one named) and its output name."""
    if feature is not None:
        # every feature of that name, as the GeoPackage path takes them: two parcels both
        # called "Field" are one field to survey, never only the first of them
        picked = [p for name, polys in features if name == feature for p in polys]
        if not picked:
            known = sorted({name for name, polys in features if polys and name})
            raise AreaError(f"{path}: no feature named {feature!r}; polygons: {', '.join(known[:10]) or 'none'}")
        features = [(feature, picked)]
    polys = [p for _, ps in features for p in ps]
    geom = shapely.union_all(polys) if len(polys) > 1 else polys[0]
    return Polygons(geom, safe_name(feature if feature is not None else path.stem))


def _read_plain(path: Path, suffix: str, data: bytes | None = None) -> _Features | None:
    """Plain KML and GeoJSON polygons read without GDAL (a small plan starts in a third of
    the time): a list of (name, polygons), or None to let GDAL read the file (and word any
    error) whenever it holds anything this reader does not fully understand."""
    try:
        if suffix == ".kml":
            return _plain_kml(data if data is not None else path.read_bytes())
        if suffix in (".geojson", ".json"):
            return _plain_geojson(path.read_bytes())
    except Exception:  # malformed, unusual or not ours to judge: GDAL reads it and words the error
        return None
    return None


def _ring(coords: npt.ArrayLike) -> np.ndarray | None:
    a = np.asarray(coords, dtype=float)
    if a.ndim != 2 or a.shape[0] < 4 or a.shape[1] < 2 or not np.isfinite(a).all() or not (a[0] == a[-1]).all():
        return None
    return a[:, :2]


def _plain_geojson(data: bytes) -> _Features | None:
    import json

    doc = json.loads(data.decode("utf-8"))
    if not isinstance(doc, dict) or "crs" in doc:
        return None  # a pre-RFC 7946 CRS member: GDAL knows them
    items = doc["features"] if doc.get("type") == "FeatureCollection" else [doc]
    out: _Features = []
    for f in items:
        g = f.get("geometry") if f.get("type") == "Feature" else f
        props = (f.get("properties") or {}) if f.get("type") == "Feature" else {}
        if g is None or g.get("type") not in ("Polygon", "MultiPolygon"):
            return None
        parts = [g["coordinates"]] if g["type"] == "Polygon" else g["coordinates"]
        polys: list[Polygon] = []
        for rings in parts:
            rr = [_ring(r) for r in rings]
            if not rr or any(r is None for r in rr):
                return None
            polys.append(Polygon(rr[0], rr[1:]))
        name = next((str(props[k]) for k in ("name", "Name", "NAME") if props.get(k) is not None), "")
        out.append((name, polys))
    return out or None


def _plain_kml(data: bytes) -> _Features | None:
    import xml.etree.ElementTree as ET

    low = data.lower()
    if b"<!doctype" in low or b"<!entity" in low:
        return None  # GDAL's path refuses it with the reason
    root = ET.fromstring(data)
    kml = "{http://www.opengis.net/kml/2.2}"
    if not root.tag.startswith(kml):
        return None
    out: _Features = []
    for pm in root.iter(f"{kml}Placemark"):
        name = (pm.findtext(f"{kml}name") or "").strip()
        polys: list[Polygon] = []
        for poly in pm.iter(f"{kml}Polygon"):
            outer = poly.findall(f"{kml}outerBoundaryIs/{kml}LinearRing/{kml}coordinates")
            inner = poly.findall(f"{kml}innerBoundaryIs/{kml}LinearRing/{kml}coordinates")
            rings = [_ring([c.split(",") for c in (e.text or "").split()]) for e in outer + inner]
            if len(outer) != 1 or any(r is None for r in rings):
                return None
            polys.append(Polygon(rings[0], rings[1:]))
        kinds = {el.tag for el in pm.iter()} - {
            f"{kml}{t}"
            for t in (
                "Placemark",
                "name",
                "description",
                "styleUrl",
                "Polygon",
                "outerBoundaryIs",
                "innerBoundaryIs",
                "LinearRing",
                "coordinates",
                "tessellate",
                "altitudeMode",
                "extrude",
                "MultiGeometry",
                "visibility",
            )
        }
        if kinds or not polys:
            return None  # other geometries or extensions: GDAL reads them
        out.append((name, polys))
    return out or None


def safe_name(name: str) -> str:
    """A file-name stem from a feature's name: letters, digits, - and _, at most 100 bytes
    (outputs add their suffixes; a file name is at most 255 bytes)."""
    keep = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name.strip())
    keep = keep.encode("utf-8")[:100].decode("utf-8", "ignore")
    return keep.strip("_") or "area"


def polygons_only(geom: BaseGeometry | None) -> list[Polygon]:
    """The polygons inside any geometry (GeometryCollection, MultiPolygon...), 2D."""
    if geom is None or geom.is_empty:
        return []
    geom = shapely.force_2d(geom)
    out = []
    for part in shapely.get_parts(geom):
        if isinstance(part, Polygon):
            out.append(part)
        elif part.geom_type in ("MultiPolygon", "GeometryCollection"):
            out.extend(polygons_only(part))
    return [p for p in out if not p.is_empty]


def read_points(path: str | os.PathLike[str], layer: str | None = None) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """The points of a file (lon, lat in WGS 84, and each one's name): a CSV with ``lon`` and
    ``lat`` columns (this planner's ``_gcps.csv`` among them), or any vector file's point
    features (GeoJSON, KML/KMZ, GeoPackage, Shapefile); in this planner's own outputs, their
    ground control layer."""
    path = Path(path)
    if not path.is_file():
        raise AreaError(f"no such points file: {path}")
    if path.suffix.lower() == ".csv":
        return _csv_points(path)
    if layer is None:
        import pyogrio

        try:
            names = [str(row[0]) for row in pyogrio.list_layers(path)]
        except Exception as exc:
            raise AreaError(_unreadable(path, exc)) from None
        layer = next((n for n in names if n in ("gcps", "Ground control")), None)
    df = read_frame(path, layer)
    keep = [g is not None and g.geom_type == "Point" for g in df.geometry]
    df = df[keep]
    if not len(df):
        raise AreaError(f"{path} holds no points: give a file of point features (or a CSV with lon and lat columns)")
    names = [str(v) for v in (df["id"] if "id" in df else df["Name"] if "Name" in df else range(1, len(df) + 1))]
    return np.array([g.x for g in df.geometry]), np.array([g.y for g in df.geometry]), names


def _csv_points(path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    import csv

    with open(path, encoding="utf-8-sig", newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise AreaError(f"{path} has no rows: give one point a row with lon and lat columns")
    keys = {k.strip().lower(): k for k in rows[0] if k}
    lon_k = next((keys[k] for k in ("lon", "longitude", "long", "lng") if k in keys), None)
    lat_k = next((keys[k] for k in ("lat", "latitude") if k in keys), None)
    if lon_k is None or lat_k is None:
        raise AreaError(f"{path} has no lon and lat columns (its columns: {', '.join(rows[0])}): name them lon, lat")
    try:
        lon = np.array([float(r[lon_k]) for r in rows])
        lat = np.array([float(r[lat_k]) for r in rows])
    except (TypeError, ValueError):
        raise AreaError(f"{path}: a lon or lat is not a number in decimal degrees") from None
    if np.any(np.abs(lat) > 90) or np.any(np.abs(lon) > 360):
        raise AreaError(f"{path}: lon and lat must be decimal degrees (WGS 84)")
    id_k = keys.get("id") or keys.get("name")
    names = [r[id_k] if id_k else str(i) for i, r in enumerate(rows, 1)]
    return lon, lat, names
