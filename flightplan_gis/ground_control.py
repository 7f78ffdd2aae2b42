"""Ground control points and checkpoints planned with the flight.

The field guides agree on the rules, and each is an option here with its source:

- **How many.** At least 5 control points on a site up to 4 ha (10 acres), one more for
  every further 4 ha (SG Eye UK, "Placing GCPs and CPs"; Sitemark: at least 4, 5 advised for
  0-15 ha); and spread so that no point of the area is farther from one than half the
  greatest spacing, 20,000 image pixels (Clemson drone program, "11 ground control point
  placement strategies": "spacing should be no more than 20,000 pixels").
- **Where.** Around the edges and in the centre (SG Eye UK: "one in each corner and one in
  the centre"), inside the area by at least one flight line (SG Eye UK: "at least one
  flight pass width from the boundary"), out of no-fly zones and holes.
- **Seen.** Each in many photos from more than one strip: 9 photos by default (the usual
  advice is 9-16; 3-4 is the least any guide accepts), from at least 2 strips; counted in
  the photos of one flight, so that no point sits where a split between flights leaves it
  in few photos (SG Eye UK: "no GCPs inside of the overlap between the areas").
- **Checkpoints** apart from the control: at least 3 (Clemson: "at least 3 to 5
  checkpoints"), a third of the control points on larger sites, each placed as far from
  the control points and the other checkpoints as the area allows.

A point is seen by a photo when the ray from the camera to it (on the DEM's ground where
there is one) lies within the image, less the aircraft's position error on every side: the
promise's own rule. A corner the rules cannot serve (no ground there seen well enough) is
said, not filled silently.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
import numpy.typing as npt
import shapely

from . import hooks
from . import photogrammetry as pg
from .errors import InputError

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from .area import SurveyArea
    from .check.verdict import CheckResult
    from .imaging import Figures, ImagingSetup
    from .terrain import Dem

#: SG Eye UK: 5 control points up to 10 acres (4.05 ha), one more each further 10 acres.
BASE_COUNT, BASE_AREA_HA = 5, 4.05
#: Clemson drone program: control points no more than 20,000 image pixels apart.
SPACING_PX = 20_000
#: The photos and strips each point must be seen in (the usual advice: 9-16 photos).
MIN_IMAGES, MIN_STRIPS = 9, 2
#: Clemson drone program: at least 3 checkpoints.
MIN_CHECKPOINTS = 3
#: The most candidate points examined (a grid over the area, coarser on a large one).
MAX_CANDIDATES = 6000


# What of a plan (:class:`flightplan_gis.model.FlightPlan`) the points are placed by, named
# here so that this module needs nothing of the model, which holds its result.


class _Stations(Protocol):
    """The plan's camera stations (:class:`flightplan_gis.model.Stations`)."""

    @property
    def seq(self) -> np.ndarray: ...
    @property
    def strip(self) -> np.ndarray: ...
    @property
    def flight(self) -> np.ndarray: ...
    @property
    def x(self) -> np.ndarray: ...
    @property
    def y(self) -> np.ndarray: ...
    @property
    def height_agl_m(self) -> np.ndarray: ...
    @property
    def alt_amsl_m(self) -> np.ndarray | None: ...
    @property
    def grid_heading_deg(self) -> np.ndarray: ...


class _Settings(Protocol):
    """The plan's settings (:class:`flightplan_gis.model.PlanSettings`)."""

    @property
    def dem(self) -> Dem | None: ...
    @property
    def position_error_m(self) -> float | None: ...
    @property
    def no_fly(self) -> BaseGeometry | None: ...


class Plan(Protocol):
    """A flight plan as ground control is placed by it (:class:`flightplan_gis.model.FlightPlan`)."""

    @property
    def area(self) -> SurveyArea: ...
    @property
    def setup(self) -> ImagingSetup: ...
    @property
    def settings(self) -> _Settings: ...
    @property
    def figures(self) -> Figures: ...
    @property
    def target(self) -> Figures: ...
    @property
    def stations(self) -> _Stations: ...


@dataclass(frozen=True)
class Rules:
    """How ground control is placed; ``count`` None: by the area and the spacing rule."""

    count: int | None = None
    checkpoints: int | None = None
    min_images: int = MIN_IMAGES
    min_strips: int = MIN_STRIPS
    spacing_px: float = SPACING_PX
    inset_m: float | None = None  # None: one strip spacing

    def __post_init__(self) -> None:
        if self.count is not None and not 3 <= self.count <= 500:
            raise InputError(f"give 3 to 500 control points (⟦gcps⟧), got {self.count}")
        if self.checkpoints is not None and not 0 <= self.checkpoints <= 500:
            raise InputError(f"give 0 to 500 checkpoints, got {self.checkpoints}")
        if not 1 <= self.min_images <= 200:
            raise InputError(f"the photos each point needs must be 1 to 200, got {self.min_images}")


@dataclass(frozen=True)
class Point:
    """One placed point: control or check, where, and the photos that see it."""

    id: str
    role: str  # "control" or "check"
    x: float  # UTM easting (m)
    y: float  # UTM northing (m)
    lon: float
    lat: float
    ground_m: float | None  # the DEM's elevation there (None: no DEM)
    images: tuple[int, ...]  # the seq numbers of the stations whose photos see it
    strips: int
    flights: tuple[int, ...]
    #: the most photos of one flight that see it (the count the rules use)
    images_one_flight: int


@dataclass(frozen=True)
class GroundControl:
    points: tuple[Point, ...]
    rules: Rules
    #: what the rules could not do, each a sentence
    problems: tuple[str, ...] = field(default_factory=tuple)
    #: the accuracy the layout supports at every point (mm): σxy and σz of the thesis
    sigma_xy_mm: float = 0.0
    sigma_z_mm: float = 0.0

    @property
    def control(self) -> tuple[Point, ...]:
        return tuple(p for p in self.points if p.role == "control")

    @property
    def checks(self) -> tuple[Point, ...]:
        return tuple(p for p in self.points if p.role == "check")


def count_for(area_m2: float, rules: Rules) -> int:
    """The control points the area's size asks for (SG Eye UK's rule), or the count given."""
    if rules.count is not None:
        return rules.count
    ha = area_m2 / 1e4
    return BASE_COUNT + max(0, math.ceil((ha - BASE_AREA_HA) / BASE_AREA_HA - 1e-9))


def seen_by(plan: Plan, x: npt.ArrayLike, y: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """The (point, station) pairs where the station's photo sees the ground point (x, y):
    the ray from the camera to the point, on the DEM's ground where there is one, within the
    image less the position error on every side."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    st = plan.stations
    k = plan.area.scale_factor
    dem = plan.settings.dem
    s, cam = plan.setup, plan.setup.camera
    tan_along, tan_across = pg.half_angles(cam.sensor_width_mm, cam.sensor_height_mm, s.focal_mm, s.long_side)
    slack = float(plan.settings.position_error_m or 0.0)
    if dem is not None:
        z = dem.sample(x, y, plan.area.utm_epsg)
        alt = np.asarray(st.alt_amsl_m, dtype=float)
        reach = float(np.nanmax(alt) - np.nanmin(z)) * math.hypot(tan_along, tan_across) * k
    else:
        z = np.zeros(len(x))
        alt = np.asarray(st.height_agl_m, dtype=float)
        reach = float(alt.max()) * math.hypot(tan_along, tan_across) * k
    tree = shapely.STRtree(shapely.points(st.x, st.y))
    pi, si = tree.query(shapely.points(x, y), predicate="dwithin", distance=reach + 1.0)
    h = np.radians(np.asarray(st.grid_heading_deg, dtype=float))[si]
    dx, dy = (x[pi] - st.x[si]) / k, (y[pi] - st.y[si]) / k
    ok = pg.in_image(dx, dy, alt[si] - z[pi], h, tan_along, tan_across, slack)
    return pi[ok], si[ok]


def _counts(plan: Plan, pi: np.ndarray, si: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Per point: the photos of the one flight that sees it most, and that flight's strips."""
    st = plan.stations
    fl = np.asarray(st.flight)[si]
    strip = np.asarray(st.strip)[si]
    best_images = np.zeros(n, dtype=int)
    best_strips = np.zeros(n, dtype=int)
    for f in np.unique(fl) if len(fl) else []:
        hooks.checkpoint("placing ground control", counts=False)  # a flight at a time
        m = fl == f
        imgs = np.bincount(pi[m], minlength=n)
        pairs = np.unique(np.column_stack([pi[m], strip[m]]), axis=0)
        strips = np.bincount(pairs[:, 0], minlength=n) if len(pairs) else np.zeros(n, dtype=int)
        better = imgs > best_images
        best_images = np.where(better, imgs, best_images)
        best_strips = np.where(better, strips, best_strips)
    return best_images, best_strips


def _grid(region: BaseGeometry, step: float) -> np.ndarray:
    minx, miny, maxx, maxy = region.bounds
    xs = np.arange(minx + step / 2, maxx, step)
    ys = np.arange(miny + step / 2, maxy, step)
    gx, gy = np.meshgrid(xs, ys)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    if not len(pts):
        return pts
    inside = shapely.contains_xy(region, pts[:, 0], pts[:, 1])
    kept: np.ndarray = pts[inside]
    return kept


def _far_first(cands: np.ndarray, chosen: list[int], count: int, also: np.ndarray | None = None) -> list[int]:
    """Greedy farthest-point picks among ``cands`` (indices into it) from ``chosen`` and the
    points ``also``: each pick the candidate farthest from everything picked."""
    picked = list(chosen)
    d = np.full(len(cands), np.inf)
    for q in [cands[i] for i in picked] + ([] if also is None else list(also)):
        hooks.checkpoint("placing ground control", counts=False)
        d = np.minimum(d, np.hypot(cands[:, 0] - q[0], cands[:, 1] - q[1]))
    out: list[int] = []
    while len(out) < count and len(picked) + len(out) < len(cands):
        hooks.checkpoint("placing ground control", counts=False)  # a pick at a time
        if np.all(d <= 0):
            break
        i = int(np.argmax(d))
        out.append(i)
        d = np.minimum(d, np.hypot(cands[:, 0] - cands[i, 0], cands[:, 1] - cands[i, 1]))
    return out


def place(plan: Plan, rules: Rules | None = None, candidates_xy: np.ndarray | None = None) -> GroundControl:
    """Control points and checkpoints for ``plan`` by ``rules``: among ``candidates_xy`` (UTM,
    the user's own points) or a grid over the area inset by a strip spacing."""
    hooks.checkpoint("placing ground control", counts=False)
    rules = rules or Rules()
    area = plan.area
    problems: list[str] = []
    region, inner, step = _regions(plan, rules, problems)
    own = candidates_xy is not None
    cands = np.asarray(candidates_xy, dtype=float).reshape(-1, 2) if own else _grid(inner, step)
    if not len(cands):
        raise InputError("no candidate point for ground control lies in the area: give points inside it")
    pi, si = seen_by(plan, cands[:, 0], cands[:, 1])
    hooks.checkpoint("placing ground control", counts=False)
    images, strips = _counts(plan, pi, si, len(cands))
    good = (images >= rules.min_images) & (strips >= rules.min_strips)
    if own:
        good &= _own_kept(inner, cands, images, strips, good, problems)
    valid = np.flatnonzero(good)
    if not len(valid):
        raise InputError(
            f"no ground in the area is seen by {rules.min_images} photos of one flight from {rules.min_strips} strips: "
            "fly with more overlap, or ask for fewer photos a point"
        )
    vc = cands[valid]
    want = count_for(area.area_m2, rules)
    radius = 0.5 * rules.spacing_px * float(plan.target.gsd_m) * area.scale_factor
    seeds = _seeds(plan, inner, vc, radius, own, problems)
    if rules.count is not None:
        seeds = seeds[:want]
    chosen = seeds + _far_first(vc, seeds, max(0, want - len(seeds)))
    if rules.count is None:  # more until no point of the area is farther than half the spacing rule from one
        chosen = _cover(region, vc, chosen, radius, step)
    if len(chosen) < want:
        problems.append(f"only {len(chosen)} places in the area are seen well enough: {want} control points asked for")
    n_check = rules.checkpoints if rules.checkpoints is not None else max(MIN_CHECKPOINTS, math.ceil(len(chosen) / 3))
    taken = set(chosen)
    rest = [i for i in range(len(vc)) if i not in taken]
    checks = [rest[i] for i in _far_first(vc[rest], [], n_check, also=vc[chosen])] if n_check and rest else []
    hooks.checkpoint("placing ground control", counts=False)
    if len(checks) < n_check:
        problems.append(f"only {len(checks)} checkpoints could be placed apart from the control: {n_check} asked for")
    return GroundControl(
        tuple(_point(plan, k, "control", vc[i], pi, si, valid[i], images, strips) for k, i in enumerate(chosen, 1))
        + tuple(_point(plan, k, "check", vc[i], pi, si, valid[i], images, strips) for k, i in enumerate(checks, 1)),
        rules,
        tuple(problems),
        float(plan.target.sigma_xy_m) * 1000,
        float(plan.target.sigma_z_m) * 1000,
    )


def _regions(plan: Plan, rules: Rules, problems: list[str]) -> tuple[BaseGeometry, BaseGeometry, float]:
    """The area less its no-fly zones, the same inset by the rules' margin (where points go),
    and the candidates' grid step (grid metres)."""
    area, g = plan.area, plan.figures
    inset = (rules.inset_m if rules.inset_m is not None else float(g.line_spacing_m)) * area.scale_factor
    region = area.utm
    nf = plan.settings.no_fly
    if nf is not None and not nf.is_empty:
        region = region.difference(nf)
    inner = region.buffer(-inset)
    if inner.is_empty:
        problems.append(
            f"the area is narrower than twice the {inset / area.scale_factor:.0f} m inset: points placed up to its edge"
        )
        inner = region
    step = max(
        min(float(g.base_m), float(g.line_spacing_m)) * area.scale_factor, math.sqrt(inner.area / MAX_CANDIDATES)
    )
    return region, inner, step


def _own_kept(
    inner: BaseGeometry,
    cands: np.ndarray,
    images: np.ndarray,
    strips: np.ndarray,
    good: np.ndarray,
    problems: list[str],
) -> np.ndarray:
    """Which of the user's candidates lie where points may go; each one left out said, with why."""
    outside: np.ndarray = ~shapely.contains_xy(inner, cands[:, 0], cands[:, 1])
    for i in np.flatnonzero(outside | ~good):
        why = (
            "outside the area less its inset, or in a no-fly zone"
            if outside[i]
            else f"seen by {images[i]} photos of one flight from {strips[i]} strip(s)"
        )
        problems.append(f"candidate {i + 1} left out: {why}")
    return ~outside


def _seeds(plan: Plan, inner: BaseGeometry, vc: np.ndarray, radius: float, own: bool, problems: list[str]) -> list[int]:
    """The first picks: nearest the corners of the inner area's bounding rectangle, then its
    centre; a corner with no well-seen ground near it said."""
    area = plan.area
    spacing = float(plan.figures.line_spacing_m) * area.scale_factor
    seeds: list[int] = []
    for cx, cy in np.asarray(shapely.minimum_rotated_rectangle(inner).exterior.coords)[:4]:
        d = np.hypot(vc[:, 0] - cx, vc[:, 1] - cy)
        i = int(np.argmin(d))
        if d[i] > max(radius, 2 * spacing) and not own:
            problems.append(
                f"no ground within {d[i] / area.scale_factor:.0f} m of the corner at "
                f"{_ll(area, cx, cy)} is seen well enough for a control point: that corner is controlled from afar"
            )
        if i not in seeds:
            seeds.append(i)
    centre = inner.point_on_surface()
    i = int(np.argmin(np.hypot(vc[:, 0] - centre.x, vc[:, 1] - centre.y)))
    if i not in seeds:
        seeds.append(i)
    return seeds


def _cover(region: BaseGeometry, vc: np.ndarray, chosen: list[int], radius: float, step: float) -> list[int]:
    """``chosen`` and more picks until every point of the region is within ``radius`` of one."""
    sample = _grid(region, max(step, math.sqrt(region.area / MAX_CANDIDATES)))
    chosen = list(chosen)
    if not len(sample):
        return chosen
    # each sample's distance to its nearest pick, brought down by each new pick alone
    d = np.min(np.hypot(sample[:, None, 0] - vc[chosen, 0], sample[:, None, 1] - vc[chosen, 1]), axis=1)
    while d.max() > radius and len(chosen) < len(vc):
        hooks.checkpoint("placing ground control", counts=False)
        extra = _far_first(vc, chosen, 1)
        if not extra:
            break
        chosen += extra
        q = vc[extra[0]]
        d = np.minimum(d, np.hypot(sample[:, 0] - q[0], sample[:, 1] - q[1]))
    return chosen


def _ll(area: SurveyArea, x: float, y: float) -> str:
    lon, lat = area.lonlat([x], [y])
    return f"{float(lat[0]):.5f}, {float(lon[0]):.5f}"


def _point(
    plan: Plan,
    k: int,
    role: str,
    xy: np.ndarray,
    pi: np.ndarray,
    si: np.ndarray,
    cand: int,
    images: np.ndarray,
    strips: np.ndarray,
) -> Point:
    st = plan.stations
    mine = si[pi == cand]
    lon, lat = plan.area.lonlat([xy[0]], [xy[1]])
    dem = plan.settings.dem
    z = float(dem.sample(np.array([xy[0]]), np.array([xy[1]]), plan.area.utm_epsg)[0]) if dem is not None else None
    return Point(
        id=f"{'GCP' if role == 'control' else 'CHK'}{k}",
        role=role,
        x=float(xy[0]),
        y=float(xy[1]),
        lon=float(lon[0]),
        lat=float(lat[0]),
        ground_m=z,
        images=tuple(int(v) for v in np.sort(st.seq[mine])),
        strips=int(strips[cand]),
        flights=tuple(int(v) for v in np.unique(np.asarray(st.flight)[mine])),
        images_one_flight=int(images[cand]),
    )


def parse_gcps(text: str) -> tuple[int | None, str | None]:
    """``--gcps``: ``auto``, a count, or a file of the user's candidate points."""
    t = (text or "").strip()
    if t.lower() == "auto":
        return None, None
    if t.isdigit():
        return int(t), None
    return None, t


def summary_lines(gc: GroundControl) -> list[str]:
    c, k = gc.control, gc.checks
    lines = []
    if gc.points:
        least = min(p.images_one_flight for p in gc.points)
        fewest = min(p.strips for p in gc.points)
        lines.append(
            f"Ground control {len(c)} control points, {len(k)} checkpoints: each seen by ≥{least} photos of one flight "
            f"from ≥{fewest} strips (the rules ask {gc.rules.min_images} and {gc.rules.min_strips}); "
            f"σxy {gc.sigma_xy_mm:.1f} mm, σz {gc.sigma_z_mm:.1f} mm at each"
        )
    for p in gc.problems:
        lines.append(f"Ground control note: {p}")
    return lines


@dataclass(frozen=True)
class Found:
    """A surveyed point after the flight: the photos whose footprints (as taken, over the
    DEM where there is one) hold it, and whether that is too few."""

    name: str
    x: float
    y: float
    photos: tuple[str, ...]  # the photos' file names, in time order
    strips: int
    too_few: bool


def found_in_photos(
    result: CheckResult,
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    names: Iterable[str],
    min_images: int = MIN_IMAGES,
    min_strips: int = MIN_STRIPS,
) -> list[Found]:
    """For each point (UTM ``x``, ``y``), the usable photos of a photo check's ``result`` whose
    footprints hold it and their strips; a point seen by fewer than ``min_images`` photos or
    from fewer than ``min_strips`` strips is flagged."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    usable = np.flatnonzero(result.usable)
    fps = np.asarray(result.footprints, dtype=object)[usable]
    tree = shapely.STRtree(fps)
    pi, fi = tree.query(shapely.points(x, y), predicate="within")
    out = []
    for k, name in enumerate(names):
        mine = usable[fi[pi == k]]
        mine = np.sort(mine)
        strips = len(np.unique(np.asarray(result.strip)[mine])) if len(mine) else 0
        out.append(
            Found(
                str(name),
                float(x[k]),
                float(y[k]),
                tuple(Path(result.photos[i].path).name for i in mine),
                strips,
                len(mine) < min_images or strips < min_strips,
            )
        )
    return out


def found_lines(found: list[Found], min_images: int, min_strips: int) -> list[str]:
    """The points after the flight, a line each, the flagged ones said so."""
    lines = []
    for f in found:
        mark = f"  TOO FEW (the rules ask {min_images} photos from {min_strips} strips)" if f.too_few else ""
        lines.append(f"Point {f.name:<8} in {len(f.photos)} photos from {f.strips} strip(s){mark}")
    return lines
