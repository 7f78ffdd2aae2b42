"""Independent line-of-sight promise counter: what a plan's cameras see of the ground of a DSM.

Shares no code with the planner (numpy, shapely, pyproj, rasterio and pyogrio only). Its
inputs are what a user holds: the plan's GeoPackage (``--format gpkg``: the camera stations
with their position, altitude above the DSM's datum, true heading and strip; the footprints
layer gives each station's pass), the DSM, the survey area and the camera's sensor and lens.

The model, all of it in the DSM's own CRS (stations and cells carried there with pyproj):

- the ground is a raster of the area (``cell_m``, cell centres inside the area polygon), each
  cell at the DSM's height there, this module's own bilinear interpolation between the DSM's
  cell centres;
- each station's camera looks straight down, turned to its heading on the DSM's grid (the
  true heading carried onto the grid through a point a few metres ahead on the ellipsoid);
  a cell is in its image where the ray from the camera to the cell's DSM point lies within
  the image's half-angles (the grid's distances made ground metres by the projection's
  scale factor);
- a cell in an image is SEEN where the DSM, sampled every quarter of a DSM cell (or finer)
  along the ray's horizontal track from the cell to below the camera, never rises more than
  ``TOLERANCE_M`` above the ray;
- a cell keeps the promise in a pass where the images of its best strip number at least
  ``forward`` and its distinct strips at least ``side``; it keeps it when it does in every
  pass (a corridor's legs are one pass: its strips run on from leg to leg). Counted twice:
  on the frames alone and on what is seen.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyogrio
import rasterio
import shapely
from pyproj import CRS, Geod, Proj, Transformer

#: the DSM hides a cell where it rises this far above the ray (m)
TOLERANCE_M = 0.05
#: the march's step, as a share of the DSM's cell
STEP_SHARE = 0.25
#: (station, cell) pairs marched at once
CHUNK = 10_000

CAMERAS = Path(__file__).resolve().parents[1] / "flightplan_gis" / "data" / "cameras.toml"


@dataclass(frozen=True)
class Camera:
    """A frame camera: the sensor's sides (mm), the focal length (mm) and which side of the
    image lies along the strip (``"along"``: the long side; ``"across"``: the short one)."""

    sensor_width_mm: float
    sensor_height_mm: float
    focal_mm: float
    long_side: str

    def half_angles(self) -> tuple[float, float]:
        """The tangents of the half-angles along the strip and across it."""
        long = 0.5 * max(self.sensor_width_mm, self.sensor_height_mm) / self.focal_mm
        short = 0.5 * min(self.sensor_width_mm, self.sensor_height_mm) / self.focal_mm
        if self.long_side == "along":
            return long, short
        if self.long_side == "across":
            return short, long
        raise ValueError(f"long side {self.long_side!r}: along or across")


def camera_of(gpkg: Path) -> Camera:
    """The plan's camera: its name, focal length and long side from the GeoPackage's summary
    table, the sensor from the camera database (read as data)."""
    summary = plan_summary(gpkg)
    with open(CAMERAS, "rb") as f:
        cameras = {c["name"]: c for c in tomllib.load(f)["camera"]}
    cam = cameras[summary["camera"]]
    return Camera(
        float(cam["sensor_width_mm"]), float(cam["sensor_height_mm"]), float(summary["focal_mm"]), summary["long_side"]
    )


def plan_summary(gpkg: Path) -> dict:
    """The summary table's key/value rows, the values read as JSON where they are."""
    table = pyogrio.read_dataframe(gpkg, layer="plan_summary")
    out = {}
    for key, value in zip(table["key"], table["value"]):
        try:
            out[key] = json.loads(value)
        except (TypeError, ValueError):
            out[key] = value
    return out


class Surface:
    """A DSM: heights at its cell centres, bilinear between them, NaN where it has no data or
    off the grid."""

    def __init__(self, path: Path):
        with rasterio.open(path) as src:
            z = src.read(1).astype(float)
            if src.nodata is not None:
                z[z == src.nodata] = np.nan
            self.crs = CRS.from_wkt(src.crs.to_wkt())
            t = src.transform
            if t.b != 0.0 or t.d != 0.0 or t.e >= 0.0:
                raise ValueError("a north-up DSM is expected")
            self.x0, self.y0, self.dx, self.dy = t.c, t.f, t.a, -t.e
        self.z = z
        self.rows, self.cols = z.shape

    @property
    def cell(self) -> float:
        return min(self.dx, self.dy)

    def __call__(self, x, y) -> np.ndarray:
        col = (np.asarray(x, float) - self.x0) / self.dx - 0.5
        row = (self.y0 - np.asarray(y, float)) / self.dy - 0.5
        # half a cell beyond the outer centres the border cells' heights hold
        off = (col < -0.5) | (col > self.cols - 0.5) | (row < -0.5) | (row > self.rows - 0.5)
        col = np.clip(col, 0.0, self.cols - 1.0)
        row = np.clip(row, 0.0, self.rows - 1.0)
        c0 = np.minimum(np.floor(col).astype(np.int64), self.cols - 2)
        r0 = np.minimum(np.floor(row).astype(np.int64), self.rows - 2)
        fc, fr = col - c0, row - r0
        z = self.z
        top = z[r0, c0] * (1.0 - fc) + z[r0, c0 + 1] * fc
        bottom = z[r0 + 1, c0] * (1.0 - fc) + z[r0 + 1, c0 + 1] * fc
        out = top * (1.0 - fr) + bottom * fr
        return np.where(off, np.nan, out)


@dataclass(frozen=True)
class Stations:
    """The plan's camera stations in the DSM's CRS: position, altitude in the DSM's datum,
    heading on the DSM's grid (degrees from grid north), strip and pass."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    heading_deg: np.ndarray
    strip: np.ndarray
    pass_no: np.ndarray


def stations_of(gpkg: Path, crs: CRS) -> Stations:
    """The camera stations layer carried into ``crs``; each station's pass from the footprints
    layer (by its sequence number; one pass where there is none)."""
    st = pyogrio.read_dataframe(gpkg, layer="camera_stations")
    lon, lat = st["lon"].to_numpy(float), st["lat"].to_numpy(float)
    true_heading = st["heading_deg"].to_numpy(float)
    to_dsm = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    x, y = to_dsm.transform(lon, lat)
    ahead_lon, ahead_lat, _ = Geod(ellps="WGS84").fwd(lon, lat, true_heading, np.full(len(lon), 10.0))
    ax, ay = to_dsm.transform(ahead_lon, ahead_lat)
    grid_heading = np.degrees(np.arctan2(np.asarray(ax) - x, np.asarray(ay) - y)) % 360.0
    pass_no = np.ones(len(st), dtype=np.int64)
    layers = {name for name, _ in pyogrio.list_layers(gpkg)}
    if "footprints" in layers:
        fp = pyogrio.read_dataframe(gpkg, layer="footprints", read_geometry=False)
        if "pass" in fp.columns:
            by_seq = dict(zip(fp["seq"].to_numpy(), fp["pass"].to_numpy()))
            pass_no = np.array([by_seq.get(s, 1) for s in st["seq"].to_numpy()], dtype=np.int64)
    return Stations(
        np.asarray(x, float),
        np.asarray(y, float),
        st["alt_amsl_m"].to_numpy(float),
        grid_heading,
        st["strip"].to_numpy(np.int64),
        pass_no,
    )


@dataclass(frozen=True)
class Cells:
    """The area's raster in the DSM's CRS: the centres inside the area and their heights."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    cell_m: float


def cells_of(area_path: Path, dsm: Surface, cell_m: float = 1.0, layer: str | None = None) -> Cells:
    """Cells of ``cell_m`` over the area (its polygons' union, read in any CRS; ``layer``:
    the file's layer that holds it), centres inside."""
    area = pyogrio.read_dataframe(area_path, layer=layer)
    to_dsm = Transformer.from_crs(CRS.from_user_input(area.crs), dsm.crs, always_xy=True)
    poly = shapely.transform(
        shapely.union_all(area.geometry.to_numpy()), lambda c: np.column_stack(to_dsm.transform(c[:, 0], c[:, 1]))
    )
    x0, y0, x1, y1 = poly.bounds
    nx, ny = math.ceil((x1 - x0) / cell_m), math.ceil((y1 - y0) / cell_m)
    gx, gy = np.meshgrid(x0 + (np.arange(nx) + 0.5) * cell_m, y0 + (np.arange(ny) + 0.5) * cell_m)
    inside = shapely.contains_xy(poly, gx, gy)
    x, y = gx[inside], gy[inside]
    z = dsm(x, y)
    if np.isnan(z).any():
        raise ValueError("the area reaches off the DSM or onto its no-data cells")
    return Cells(x, y, z, cell_m)


def scale_factor(crs: CRS, x: float, y: float) -> float:
    """The projection's point scale at (x, y): grid metres per ground metre."""
    lon, lat = Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform(x, y)
    f = Proj(crs).get_factors(lon, lat)
    return float(math.sqrt(f.meridional_scale * f.parallel_scale))


def in_frame_pairs(st: Stations, cells: Cells, tan_along: float, tan_across: float, k: float):
    """The (station, cell) pairs whose cell lies in the station's image."""
    reach = k * math.hypot(tan_along, tan_across)
    out_s, out_c = [], []
    for i in range(len(st.x)):
        depth = st.z[i] - cells.z
        near = np.flatnonzero((depth > 0) & (np.abs(cells.x - st.x[i]) <= reach * np.maximum(depth, 0.0)))
        near = near[np.abs(cells.y[near] - st.y[i]) <= reach * depth[near]]
        h = math.radians(st.heading_deg[i])
        dx, dy = (cells.x[near] - st.x[i]) / k, (cells.y[near] - st.y[i]) / k
        along = dx * math.sin(h) + dy * math.cos(h)
        across = dx * math.cos(h) - dy * math.sin(h)
        d = depth[near]
        hit = (np.abs(along) <= tan_along * d) & (np.abs(across) <= tan_across * d)
        out_s.append(np.full(int(hit.sum()), i, dtype=np.int64))
        out_c.append(near[hit])
    return np.concatenate(out_s), np.concatenate(out_c)


def seen(st: Stations, cells: Cells, dsm: Surface, station: np.ndarray, cell: np.ndarray) -> np.ndarray:
    """Whether each (station, cell) pair's camera sees the cell: the DSM along the ray's track,
    from the cell to below the camera every ``STEP_SHARE`` of a DSM cell, never more than
    ``TOLERANCE_M`` above the ray. Marched only as far as the ray stays below the DSM's top."""
    top = float(np.nanmax(dsm.z))
    step = STEP_SHARE * dsm.cell
    out = np.ones(len(station), dtype=bool)
    for a in range(0, len(station), CHUNK):
        s, c = station[a : a + CHUNK], cell[a : a + CHUNK]
        x0, y0, z0 = cells.x[c], cells.y[c], cells.z[c]
        ddx, ddy, rise = st.x[s] - x0, st.y[s] - y0, st.z[s] - z0
        run = np.hypot(ddx, ddy)
        # the share of the way at which the ray climbs past the DSM's top: nothing above hides
        reach = np.clip((top + TOLERANCE_M - z0) / rise, 0.0, 1.0)
        n = np.ceil(run * reach / step).astype(np.int64)
        m = int(n.max(initial=0))
        if m == 0:
            continue
        kk = np.arange(1, m + 1)
        frac = kk[None, :] * (step / np.maximum(run, 1e-12))[:, None]
        valid = kk[None, :] <= n[:, None]
        frac = np.minimum(frac, 1.0)
        ground = dsm(x0[:, None] + ddx[:, None] * frac, y0[:, None] + ddy[:, None] * frac)
        ray = z0[:, None] + rise[:, None] * frac
        above = valid & (np.nan_to_num(ground, nan=-np.inf) > ray + TOLERANCE_M)
        out[a : a + CHUNK] = ~above.any(axis=1)
    return out


def kept(
    st: Stations, station: np.ndarray, cell: np.ndarray, ncells: int, forward: int, side: int, one_pass: bool = False
) -> np.ndarray:
    """Which cells keep the promise on the pairs given, in every pass (``one_pass``: every
    station of one pass, a corridor's legs, whose strips run on from leg to leg)."""
    keeps = np.ones(ncells, dtype=bool)
    passes = np.ones_like(st.pass_no) if one_pass else st.pass_no
    for p in np.unique(passes):
        sel = passes[station] == p
        strips = np.unique(st.strip)
        index = np.searchsorted(strips, st.strip[station[sel]])
        per_strip = np.zeros((ncells, len(strips)), dtype=np.int64)
        np.add.at(per_strip, (cell[sel], index), 1)
        keeps &= (per_strip.max(axis=1) >= forward) & ((per_strip > 0).sum(axis=1) >= side)
    return keeps


@dataclass(frozen=True)
class Count:
    """The promise on the area's cells: in the frames alone and in sight."""

    cells: Cells = field(repr=False)
    kept_frames: np.ndarray = field(repr=False)
    kept_sight: np.ndarray = field(repr=False)
    pairs: int
    pairs_hidden: int

    @property
    def promised_frames(self) -> float:
        return float(self.kept_frames.mean())

    @property
    def promised_sight(self) -> float:
        return float(self.kept_sight.mean())

    @property
    def hidden(self) -> float:
        """The share of the area that keeps the promise in the frames but not in sight."""
        return float((self.kept_frames & ~self.kept_sight).mean())


def count(
    gpkg: Path,
    dsm_path: Path,
    area_path: Path,
    camera: Camera | None = None,
    forward: int = 5,
    side: int = 2,
    cell_m: float = 1.0,
    corridor: bool = False,
    area_layer: str | None = None,
) -> Count:
    """The promise of the plan in ``gpkg`` over the DSM, counted with and without occlusion;
    ``corridor``: the legs counted as one pass (a strip is its offset line on every leg)."""
    dsm = Surface(dsm_path)
    camera = camera or camera_of(gpkg)
    st = stations_of(gpkg, dsm.crs)
    cells = cells_of(area_path, dsm, cell_m, area_layer)
    k = scale_factor(dsm.crs, float(cells.x.mean()), float(cells.y.mean()))
    tan_along, tan_across = camera.half_angles()
    station, cell = in_frame_pairs(st, cells, tan_along, tan_across, k)
    visible = seen(st, cells, dsm, station, cell)
    n = len(cells.x)
    return Count(
        cells,
        kept(st, station, cell, n, forward, side, corridor),
        kept(st, station[visible], cell[visible], n, forward, side, corridor),
        len(station),
        int((~visible).sum()),
    )
