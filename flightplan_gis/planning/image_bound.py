"""A lower bound on the images any plan of parallel strips needs to keep the promise.

The promise: every point of the area (holes excluded) is seen by ``forward`` images of one
strip and from ``side`` strips. A point seen from ``side`` strips, one of which gives it
``forward`` images, is in at least ``forward + side - 1`` images: that many *views* every
point needs, whatever the plan.

Two counts follow, and the bound is the larger:

* **Area.** An image sees at most one footprint (``along x across``) of the area, so the
  images see at most ``N * along * across`` of it counted with multiplicity, while the area
  needs ``views * A``: ``N >= views * A / (along * across)``. This holds for any plan.
* **Lattice.** Points spaced more than a footprint apart in both directions of the images
  lie in different images, so each needs its own ``views`` images:
  ``N >= views * (points of the lattice inside the area)``. The lattice must follow the
  images' orientation; the plans bounded are those whose images share one orientation
  (parallel strips, any azimuth). Each 1° of azimuth is covered by one lattice whose
  spacing is widened to a footprint turned by up to half a degree, and the bound is the
  least over all of them, so it holds at every azimuth; each lattice takes the best of nine
  phases. This is what bounds narrow and small areas, where a footprint sees much outside
  the area; over more than ``LATTICE_MAX_FOOTPRINTS`` footprints, or beyond
  ``LATTICE_BUDGET`` points tested, it is left to the area count.

Neither count knows the overlaps asked for: a plan that flies every strip at the forward
overlap pays about ``1 / ((1 - forward)(1 - side))`` views a point (12.5 at 80 % and 60 %)
where the promise alone needs ``views`` (6), so the ratio of a plan to this bound says how
much of its cost the overlaps buy beyond the promise and the edges.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

#: Azimuth step of the lattices (degrees): 180 lattices cover every azimuth.
STEP_DEG = 1.0
#: Lattice phases tried in each direction.
PHASES = 3
#: Over an area of more footprints than this the lattice is not counted: its points are about
#: as many as the footprints the area holds, so it adds little to the area count there.
LATTICE_MAX_FOOTPRINTS = 30
#: The most lattice points tested over all azimuths and phases; beyond it (large areas, where
#: the area count is the larger anyway, and long diagonal outlines) the lattice is not counted.
LATTICE_BUDGET = 2_000_000


def views(forward: int, side: int) -> int:
    """The images that see each point where the promise holds, at the least."""
    return int(forward) + int(side) - 1


def area_count(area_m2: float, along_m: float, across_m: float, forward: int, side: int) -> int:
    """The area count: ``ceil(views * A / (along * across))``."""
    return int(math.ceil(views(forward, side) * area_m2 / (along_m * across_m) - 1e-9))


def lattice_count(
    poly: BaseGeometry, along: float, across: float, step_deg: float = STEP_DEG, phases: int = PHASES
) -> int | None:
    """The fewest lattice points inside ``poly`` over all azimuths (each the best of
    ``phases``² phases), the lattice spaced just over a footprint ``along x across`` (the
    polygon's units) turned by up to half of ``step_deg``: any image at that azimuth, within
    half a step, holds at most one of the points. None when the lattices would hold more than
    ``LATTICE_BUDGET`` points in all."""
    half = math.radians(0.5 * step_deg)
    # a footprint turned by up to `half` spans at most this much along and across the lattice
    sa = (along + across * math.sin(half)) * (1 + 1e-9) + 1e-6
    sc = (across + along * math.sin(half)) * (1 + 1e-9) + 1e-6
    xy = shapely.get_coordinates(poly)
    cx, cy = xy.mean(axis=0)
    x0, y0 = xy[:, 0] - cx, xy[:, 1] - cy
    grids = []
    for deg in np.arange(0.0, 180.0, step_deg):
        t = math.radians(deg)
        ua = (math.sin(t), math.cos(t))  # along the strips (azimuth from grid north)
        uc = (math.cos(t), -math.sin(t))  # across them
        a, c = x0 * ua[0] + y0 * ua[1], x0 * uc[0] + y0 * uc[1]
        ka = np.arange(math.floor(a.min() / sa) - 1, math.ceil(a.max() / sa) + 1)
        kc = np.arange(math.floor(c.min() / sc) - 1, math.ceil(c.max() / sc) + 1)
        grids.append((ua, uc, ka, kc))
    sizes = np.array([len(g[2]) * len(g[3]) for g in grids]) * phases * phases
    if int(sizes.sum()) > LATTICE_BUDGET:
        return None
    # every lattice of every azimuth and phase in one array, tested in one call
    xs, ys, label = [], [], []
    for b, (ua, uc, ka, kc) in enumerate(grids):
        pa, pc = np.meshgrid(np.arange(phases), np.arange(phases), indexing="ij")
        a = (ka[None, :, None] + pa.ravel()[:, None, None] / phases) * sa
        c = (kc[None, None, :] + pc.ravel()[:, None, None] / phases) * sc
        xs.append((cx + a * ua[0] + c * uc[0]).ravel())
        ys.append((cy + a * ua[1] + c * uc[1]).ravel())
        label.append(b * phases * phases + np.repeat(np.arange(phases * phases), len(ka) * len(kc)))
    shapely.prepare(poly)
    hit = shapely.intersects_xy(poly, np.concatenate(xs), np.concatenate(ys))
    counts = np.bincount(np.concatenate(label)[hit], minlength=len(grids) * phases * phases)
    # the best phase at each azimuth, the least azimuth
    return int(counts.reshape(len(grids), phases * phases).max(axis=1).min())


def images_lower_bound(
    poly: BaseGeometry, area_m2: float, along_m: float, across_m: float, forward: int, side: int, scale: float = 1.0
) -> int:
    """The larger of the area and lattice counts for ``poly`` (a polygon or multipolygon in grid metres, ``scale`` of
    them to a ground metre) with a footprint ``along_m x across_m`` (ground metres)."""
    n = area_count(area_m2, along_m, across_m, forward, side)
    if area_m2 > LATTICE_MAX_FOOTPRINTS * along_m * across_m:
        return n  # the lattice counts no more than the area's footprints and its edges
    pts = lattice_count(poly, along_m * scale, across_m * scale)
    return n if pts is None else max(n, views(forward, side) * pts)
