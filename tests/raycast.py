"""Independent overlap on real ground: rays from every station through its image onto a DEM.

Uses none of the planner's code. The camera looks straight down from each station's
position and altitude (the plan's written stations), turned to the station's grid heading;
the image's long side lies along the strip or across it as the plan says. Rays through
points on the image's border (``EDGE`` a side, corners included) are intersected with the
DEM (bilinear between cell centres, this module's own), and the footprint is the polygon of
those ground points. Overlap of a pair of images is the area they share over each one's
own area; a pair's figure is the smaller of the two.
"""

from __future__ import annotations

import numpy as np
import shapely

EDGE = 9  # rays a side of the image


class Grid:
    """A DEM on a regular grid in the plan's UTM frame: ``z[row, col]`` at cell centres
    ``x0 + (col + 0.5) * dx``, ``y0 - (row + 0.5) * dy``."""

    def __init__(self, z, x0, y0, dx, dy):
        self.z, self.x0, self.y0, self.dx, self.dy = np.asarray(z, float), x0, y0, dx, dy

    def __call__(self, x, y):
        col = (np.asarray(x) - self.x0) / self.dx - 0.5
        row = (self.y0 - np.asarray(y)) / self.dy - 0.5
        return _bilinear(self.z, col, row)


def from_raster(path, epsg: int) -> Grid:
    """A GeoTIFF resampled onto a 2 m grid in ``epsg`` (rasterio and pyproj)."""
    import rasterio
    from pyproj import Transformer

    with rasterio.open(path) as src:
        z = src.read(1).astype(float)
        tr = Transformer.from_crs(epsg, src.crs.to_epsg(), always_xy=True)
        left, bottom, right, top = src.bounds
        corners = Transformer.from_crs(src.crs.to_epsg(), epsg, always_xy=True).transform(
            [left, right, left, right], [bottom, bottom, top, top]
        )
        x0, x1 = min(corners[0]), max(corners[0])
        y0, y1 = min(corners[1]), max(corners[1])
        step = 2.0
        gx, gy = np.meshgrid(np.arange(x0, x1, step) + step / 2, np.arange(y1, y0, -step) - step / 2)
        sx, sy = tr.transform(gx, gy)
        col, row = ~src.transform * (sx, sy)
        zz = _bilinear(z, col - 0.5, row - 0.5)  # from cell corners to cell centres
    return Grid(zz, x0, y1, step, step)


def _bilinear(z, col, row):
    c0 = np.clip(np.floor(col).astype(int), 0, z.shape[1] - 2)
    r0 = np.clip(np.floor(row).astype(int), 0, z.shape[0] - 2)
    fc, fr = np.clip(col - c0, 0, 1), np.clip(row - r0, 0, 1)
    return (
        z[r0, c0] * (1 - fc) * (1 - fr)
        + z[r0, c0 + 1] * fc * (1 - fr)
        + z[r0 + 1, c0] * (1 - fc) * fr
        + z[r0 + 1, c0 + 1] * fc * fr
    )


def image_border(n: int = EDGE):
    """Points on the border of the unit image [-1, 1]², counter-clockwise."""
    t = np.linspace(-1, 1, n)[:-1]
    u = np.concatenate([t, np.ones(n - 1), -t, -np.ones(n - 1)])
    v = np.concatenate([-np.ones(n - 1), t, np.ones(n - 1), -t])
    return u, v


def footprints(x, y, alt, heading_deg, tan_along, tan_across, dem: Grid, iterations: int = 60):
    """Each station's ground footprint: rays through the image border onto ``dem``.

    ``tan_along``/``tan_across``: half the image's extent over the focal length, along and
    across the flight. A ray from (x, y, alt) with ground direction d per metre of depth first
    meets the ground at the least depth t where alt - t <= ground(x + d t): found by stepping
    t a quarter of the grid's cell along the ground at a time, from the depth of the highest
    ground, then bisecting the step it went under in."""
    u, v = image_border()
    h = np.radians(np.asarray(heading_deg))[:, None]
    ax, ay = np.sin(h), np.cos(h)  # along the flight
    cx, cy = np.cos(h), -np.sin(h)  # across, to the right
    dx = u[None, :] * tan_along * ax + v[None, :] * tan_across * cx
    dy = u[None, :] * tan_along * ay + v[None, :] * tan_across * cy
    xc, yc, ac = np.asarray(x)[:, None], np.asarray(y)[:, None], np.asarray(alt)[:, None]
    ac = np.broadcast_to(ac, dx.shape)
    start = np.maximum(ac - dem.z.max(), 0.0)
    end = ac - dem.z.min() + 1.0
    step = 0.25 * min(dem.dx, dem.dy) / np.maximum(np.hypot(dx, dy), 1e-6)
    step = np.minimum(step, end - start)
    lo, hi = start.copy(), end.copy()
    found = np.zeros(dx.shape, dtype=bool)
    t = start.copy()
    while not found.all():
        t = np.minimum(t + step, end)
        under = ac - t <= dem(xc + dx * t, yc + dy * t)
        new = under & ~found
        hi = np.where(new, t, hi)
        lo = np.where(new, t - step, lo)
        found |= under | (t >= end)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        above = ac - mid > dem(xc + dx * mid, yc + dy * mid)  # the ray is still above the ground
        lo = np.where(above, mid, lo)
        hi = np.where(above, hi, mid)
    t = 0.5 * (lo + hi)
    px, py = xc + dx * t, yc + dy * t
    return shapely.polygons(np.stack([px, py], axis=-1))


def pair_overlap(fa, fb) -> np.ndarray:
    """For pairs of footprints, the shared area over each one's area; the smaller."""
    inter = shapely.area(shapely.intersection(fa, fb))
    return np.minimum(inter / shapely.area(fa), inter / shapely.area(fb))


def grid_scale(plan) -> float:
    """The UTM grid's scale factor at the area's centre, from PROJ (grid metres per ground
    metre): a footprint's ground extent is this much longer on the grid the stations are in."""
    from pyproj import Proj

    lon, lat = float(np.mean(plan.stations.lon)), float(np.mean(plan.stations.lat))
    return float(Proj(f"EPSG:{plan.area.utm_epsg}").get_factors(lon, lat).parallel_scale)


def plan_footprints(plan, dem: Grid):
    """A written plan's footprints on ``dem``, from its stations alone."""
    st = plan.stations
    cam, s = plan.setup.camera, plan.setup
    along_mm, across_mm = (
        (cam.sensor_width_mm, cam.sensor_height_mm)
        if s.long_side == "along"
        else (cam.sensor_height_mm, cam.sensor_width_mm)
    )
    f = s.focal_mm / grid_scale(plan)
    alt = st.alt_amsl_m if st.alt_amsl_m is not None else st.height_agl_m + dem(st.x, st.y)
    return footprints(st.x, st.y, alt, st.grid_heading_deg, along_mm / 2 / f, across_mm / 2 / f, dem)


def plan_overlaps(plan, dem: Grid):
    """(forward overlaps of consecutive photos of a run, side overlaps of each photo with the
    nearest photo of the neighbouring strip) of a written plan, from its stations alone."""
    st = plan.stations
    fps = plan_footprints(plan, dem)
    same = st.segment[1:] == st.segment[:-1]
    fwd = pair_overlap(fps[:-1][same], fps[1:][same])
    side = []
    pass_no = st.pass_no if st.pass_no is not None else np.ones(len(st.x), int)
    for p in np.unique(pass_no):
        for k in np.unique(st.strip[pass_no == p]):
            a = np.flatnonzero((st.strip == k) & (pass_no == p))
            b = np.flatnonzero((st.strip == k + 1) & (pass_no == p))
            if len(a) == 0 or len(b) == 0:
                continue
            d = np.hypot(st.x[a][:, None] - st.x[b][None, :], st.y[a][:, None] - st.y[b][None, :])
            near = b[d.argmin(axis=1)]
            # beside it: across the strip (not past the neighbour's end, where other photos see the ground)
            h = np.radians(st.grid_heading_deg[a])
            along = np.abs((st.x[near] - st.x[a]) * np.sin(h) + (st.y[near] - st.y[a]) * np.cos(h))
            ok = (d.min(axis=1) < 1.5 * plan.figures.line_spacing_m) & (along < 0.5 * plan.figures.base_m)
            side.append(pair_overlap(fps[a[ok]], fps[near[ok]]))
    return fwd, np.concatenate(side) if side else np.array([])


def promise_by_projection(plan, dem: Grid, points: int = 40_000, seed: int = 7) -> float:
    """The share of random ground points of the area (at the DEM's height) seen by
    floor(1/(1-forward)) images of one strip and from floor(1/(1-side)) strips, each image
    seeing a point when the point projects inside it (a pin-hole nadir camera at the
    station, turned to its heading; no footprint outline, no occlusion)."""
    rng = np.random.default_rng(seed)
    area = plan.area.utm
    x0, y0, x1, y1 = area.bounds
    px, py = np.empty(0), np.empty(0)
    while len(px) < points:
        cx, cy = rng.uniform(x0, x1, points), rng.uniform(y0, y1, points)
        keep = shapely.contains_xy(area, cx, cy)
        px, py = np.concatenate([px, cx[keep]]), np.concatenate([py, cy[keep]])
    px, py = px[:points], py[:points]
    pz = dem(px, py)
    st, cam, s = plan.stations, plan.setup.camera, plan.setup
    along_mm, across_mm = (
        (cam.sensor_width_mm, cam.sensor_height_mm)
        if s.long_side == "along"
        else (cam.sensor_height_mm, cam.sensor_width_mm)
    )
    ta, tc = along_mm / 2 / s.focal_mm, across_mm / 2 / s.focal_mm
    k = grid_scale(plan)
    fwd, side = int(1 / (1 - s.forward) + 1e-9), int(1 / (1 - s.side) + 1e-9)
    strips = np.unique(st.strip)
    best = np.zeros(points, dtype=int)
    distinct = np.zeros(points, dtype=int)
    for j in strips:
        idx = np.flatnonzero(st.strip == j)
        h = np.radians(st.grid_heading_deg[idx])[:, None]
        dx, dy = (px[None, :] - st.x[idx][:, None]) / k, (py[None, :] - st.y[idx][:, None]) / k
        depth = st.alt_amsl_m[idx][:, None] - pz[None, :]
        u = dx * np.sin(h) + dy * np.cos(h)
        v = dx * np.cos(h) - dy * np.sin(h)
        count = np.sum((depth > 0) & (np.abs(u) <= ta * depth) & (np.abs(v) <= tc * depth), axis=0)
        best = np.maximum(best, count)
        distinct += count > 0
    return float(np.mean((best >= fwd) & (distinct >= side)))
