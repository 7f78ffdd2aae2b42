"""plan_survey(): an area, a camera setup and the survey's wishes in, a FlightPlan out."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from . import layout as lay
from . import photogrammetry as pg
from .area import SurveyArea
from .errors import InputError
from . import terrain as terrain_mod
from .setup import Geometry, ImagingSetup, check_fraction, check_positive

#: Height above ground that triggers a warning (m): the common regulatory limit.
DEFAULT_HEIGHT_WARNING_M = 120.0
#: Time lost in each turn (s) unless the user says otherwise.
DEFAULT_TURN_S = 6.0


@dataclass(frozen=True)
class PlanSettings:
    """The survey's wishes. Exactly one of ``height_m`` and ``gsd_m``."""

    height_m: float | None = None
    gsd_m: float | None = None
    azimuth_deg: float | None = None  # strips' direction from true north; None: the best one
    crosshatch: bool = False
    max_speed_ms: float = 15.0  # the aircraft's limit
    turn_s: float = DEFAULT_TURN_S  # time lost in each turn (decelerate, turn, accelerate)
    turnaround_m: float = 0.0  # straight run before and after every photo segment
    home_lonlat: tuple[float, float] | None = None
    endurance_min: float | None = None
    reserve: float = 0.20  # share of the endurance kept in reserve
    no_fly: BaseGeometry | None = None  # UTM, in the area's zone
    height_warning_m: float = DEFAULT_HEIGHT_WARNING_M
    dem: object = field(default=None, compare=False, repr=False)  # terrain.Dem
    terrain: str = "strip"  # with a DEM: "strip" (one altitude a strip) or "follow"
    terrain_tolerance_m: float = 5.0
    max_climb_ms: float = 3.0

    def __post_init__(self):
        if (self.height_m is None) == (self.gsd_m is None):
            raise InputError("give exactly one of --height M and --gsd CM")
        if self.height_m is not None:
            check_positive("flying height", self.height_m, "metres")
        if self.gsd_m is not None:
            check_positive("ground pixel size", self.gsd_m, "metres")
        if self.azimuth_deg is not None and not (
            isinstance(self.azimuth_deg, (int, float)) and math.isfinite(self.azimuth_deg)
        ):
            raise InputError(f"azimuth must be a number of degrees, got {self.azimuth_deg!r}")
        check_positive("maximum speed", self.max_speed_ms, "m/s")
        if not (math.isfinite(self.turn_s) and self.turn_s >= 0):
            raise InputError(f"turn time must be >= 0 s, got {self.turn_s!r}")
        if not (math.isfinite(self.turnaround_m) and 0 <= self.turnaround_m <= 1000):
            raise InputError(f"turnaround distance must be 0 to 1000 m, got {self.turnaround_m!r}")
        if self.endurance_min is not None:
            check_positive("endurance", self.endurance_min, "minutes")
        check_fraction("reserve", self.reserve, 0.0, 0.9)
        if self.terrain not in ("strip", "follow"):
            raise InputError(f"terrain mode must be strip or follow, got {self.terrain!r}")
        check_positive("terrain tolerance", self.terrain_tolerance_m, "metres")
        check_positive("maximum climb rate", self.max_climb_ms, "m/s")


@dataclass(frozen=True)
class Stations:
    """Every camera station, in flight order (numpy arrays of one length)."""

    seq: np.ndarray  # 1..n
    strip: np.ndarray  # strip number across the area (second pass continues the count)
    segment: np.ndarray  # index into FlightPlan.segments
    flight: np.ndarray  # 1..flights
    x: np.ndarray  # UTM easting (m)
    y: np.ndarray  # UTM northing (m)
    lon: np.ndarray
    lat: np.ndarray
    height_agl_m: np.ndarray
    alt_rel_home_m: np.ndarray  # above the take-off point
    ground_m: np.ndarray | None  # ground elevation (DEM's vertical datum); None without a DEM
    alt_amsl_m: np.ndarray | None  # the station's altitude in the DEM's datum; None without a DEM
    heading_deg: np.ndarray  # direction of flight, clockwise from true north
    grid_heading_deg: np.ndarray  # the same from UTM grid north (footprints are drawn with it)

    def __len__(self) -> int:
        return len(self.seq)


@dataclass(frozen=True)
class FlightSegment:
    """A photo segment as flown: from its first station to its last (UTM)."""

    flight: int
    strip: int
    first: int  # index of the first station in Stations
    last: int  # index of the last station (inclusive)
    start: tuple[float, float]
    end: tuple[float, float]
    heading_deg: float
    trigger_distance_m: float
    profile: tuple = ()  # waypoints along the segment: ((x, y, alt_rel_home_m), ...), start to end
    lead_in: tuple[float, float] | None = None  # where the straight run-in starts (turnaround)
    lead_out: tuple[float, float] | None = None  # where the run-out ends


@dataclass(frozen=True)
class Flight:
    number: int
    first: int  # station index
    last: int
    path: tuple[tuple[float, float], ...]  # UTM: home, transits, photo lines, home
    length_m: float
    time_s: float


@dataclass(frozen=True)
class FlightPlan:
    area: SurveyArea
    setup: ImagingSetup
    settings: PlanSettings
    geometry: Geometry  # the layout's figures: base, spacing, footprint (0-d arrays)
    target: Geometry  # the figures at the flying height: GSD, accuracies
    height_m: float
    azimuth_deg: float  # strips' direction, clockwise from true north, 0..180
    grid_azimuth_deg: float  # the same from UTM grid north
    strips: int
    stations: Stations
    segments: tuple[FlightSegment, ...]
    flights: tuple[Flight, ...]
    home_xy: tuple[float, float]
    speed_ms: float
    path_length_m: float
    flight_time_s: float
    images_thesis: int
    coverage: dict
    home_ground_m: float | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)

    @property
    def images(self) -> int:
        return len(self.stations)

    @property
    def gsd_m(self) -> float:
        return float(self.target.gsd_m)

    def station_gsd_m(self) -> np.ndarray:
        """Ground pixel size under every station, from its height above ground."""
        cam = self.setup.camera
        return pg.gsd_m(self.stations.height_agl_m, cam.sensor_width_mm, cam.image_width_px, self.setup.focal_mm)

    def footprint_half_sizes(self):
        """Half the footprint along and across the strip at every station (m), from its height."""
        cam = self.setup.camera
        along, across = pg.footprint_m(self.stations.height_agl_m, cam.sensor_width_mm, cam.sensor_height_mm,
                                       self.setup.focal_mm, self.setup.long_side)
        return 0.5 * along, 0.5 * across

    @property
    def home_lonlat(self) -> tuple[float, float]:
        lon, lat = self.area.lonlat([self.home_xy[0]], [self.home_xy[1]])
        return float(lon[0]), float(lat[0])

    def footprint_corners(self) -> np.ndarray:
        """(n, 4, 2) UTM corners of every station's nadir footprint on flat ground."""
        hu, hv = self.footprint_half_sizes()
        hu, hv = hu[:, None], hv[:, None]
        a = np.radians(self.stations.grid_heading_deg)
        s, c = np.sin(a), np.cos(a)
        # along unit (s, c), across unit (-c, s)
        du = np.array([1, 1, -1, -1], dtype=float)[None, :] * hu
        dv = np.array([1, -1, -1, 1], dtype=float)[None, :] * hv
        x = self.stations.x[:, None] + du * s[:, None] - dv * c[:, None]
        y = self.stations.y[:, None] + du * c[:, None] + dv * s[:, None]
        return np.stack([x, y], axis=-1)

    def footprints(self) -> np.ndarray:
        """Footprint polygons (UTM), one per station, in station order (shapely array)."""
        return shapely.polygons(self.footprint_corners())

    def summary(self) -> dict:
        g = self.geometry
        t = self.target
        gsd = self.station_gsd_m()
        within = float(np.mean(np.abs(gsd / float(t.gsd_m) - 1.0) <= 0.10)) if len(gsd) else 0.0
        return {
            "area_name": self.area.name,
            "utm_epsg": self.area.utm_epsg,
            "area_m2": round(self.area.area_m2, 1),
            "camera": self.setup.camera.name,
            "focal_mm": self.setup.focal_mm,
            "long_side": self.setup.long_side,
            "forward_overlap_pct": self.setup.forward * 100,
            "side_overlap_pct": self.setup.side * 100,
            "epoch_s": self.setup.epoch_s,
            "height_m": self.height_m,
            "azimuth_deg": round(self.azimuth_deg, 3),
            "grid_azimuth_deg": round(self.grid_azimuth_deg, 3),
            "crosshatch": self.settings.crosshatch,
            "strips": self.strips,
            "images": self.images,
            "images_thesis": self.images_thesis,
            "base_m": float(g.base_m),
            "line_spacing_m": float(g.line_spacing_m),
            "footprint_along_m": float(g.footprint_along_m),
            "footprint_across_m": float(g.footprint_across_m),
            "path_length_m": round(self.path_length_m, 1),
            "flight_time_min": round(self.flight_time_s / 60.0, 2),
            "flights": len(self.flights),
            "gsd_cm": float(t.gsd_m) * 100,
            "gsd_cm_min": float(gsd.min()) * 100,
            "gsd_cm_max": float(gsd.max()) * 100,
            "gsd_within_10pct": round(within, 4),
            "sigma_xy_mm": float(t.sigma_xy_m) * 1000,
            "sigma_z_mm": float(t.sigma_z_m) * 1000,
            "sigma_z_all_rays_mm": float(t.sigma_z_all_rays_m) * 1000,
            "max_speed_ms": float(g.max_speed_ms),
            "speed_ms": self.speed_ms,
            "shutter_s": float(pg.shutter_s(gsd.min(), self.speed_ms, self.setup.blur_px)),
            "shutter_at_max_speed_s": float(g.shutter_s),
            "terrain": self.settings.terrain if self.settings.dem is not None else None,
            "home_ground_m": self.home_ground_m,
            "home_lonlat": list(self.home_lonlat),
            "coverage": dict(self.coverage),
            "warnings": list(self.warnings),
            "notes": list(self.area.notes),
        }


# --- the planner ------------------------------------------------------------------------------


def _resolve_height(setup: ImagingSetup, settings: PlanSettings) -> float:
    return float(settings.height_m) if settings.height_m is not None else setup.height_for_gsd(settings.gsd_m)


def choose_azimuth(area_utm, g: Geometry, speed: float, turn_s: float, no_fly=None, shortlist: int = 6) -> float:
    """The azimuth (grid) of least flight time.

    Every edge direction and a 5-degree sweep are screened with a quick estimate from the
    strip lines; the best ``shortlist`` are laid out exactly, and the best of those is
    refined in half-degree steps. Ties (within 0.1 s) go to the direction closest to one of
    the area's edges, so a rectangle is flown along its sides.
    """
    base, spacing, along = float(g.base_m), float(g.line_spacing_m), float(g.footprint_along_m)
    centre = (area_utm.centroid.x, area_utm.centroid.y)
    edges = lay.candidate_azimuths(area_utm, sweep_deg=None)
    flown = area_utm.difference(no_fly) if no_fly is not None and not no_fly.is_empty else area_utm
    edges_xy = lay.ring_edges(flown)

    def quick(az):
        u0, v0 = lay.turn(edges_xy[:, 0], edges_xy[:, 1], az, *centre)
        u1, v1 = lay.turn(edges_xy[:, 2], edges_xy[:, 3], az, *centre)
        e = np.column_stack([u0, v0, u1, v1])
        bounds = (min(u0.min(), u1.min()), min(v0.min(), v1.min()), max(u0.max(), u1.max()), max(v0.max(), v1.max()))
        return lay.quick_estimate(e, bounds, spacing, along, speed, turn_s)

    def edge_distance(az):
        return round(float(np.abs((edges - az + 90.0) % 180.0 - 90.0).min()), 6) if len(edges) else 0.0

    def exact(az):
        p = lay.layout_pass(area_utm, az, base, spacing, along, no_fly, centre)
        return (round(lay.estimate_time(p, speed, turn_s), 1), edge_distance(az), float(az))

    coarse = lay.candidate_azimuths(area_utm, sweep_deg=5.0)
    ranked = sorted((round(quick(a), 1), edge_distance(a), float(a)) for a in coarse)
    best = min(exact(q[2]) for q in ranked[:shortlist])
    fine = (best[2] + np.arange(-2.0, 2.5, 0.5)) % 180.0
    best = min([best] + [exact(a) for a in fine if abs(a - best[2]) > 1e-9])
    return best[2]


def best_extent(area: SurveyArea, setup: ImagingSetup, height_m: float):
    """Dx (along the strips) and Dy (across) of the area at its best azimuth, and the azimuth."""
    g = setup.at(height_m)
    az = choose_azimuth(area.utm, g, float(g.max_speed_ms), DEFAULT_TURN_S)
    dx, dy = lay.extent(area.utm, az)
    return dx, dy, az


def area_options(area: SurveyArea, setup: ImagingSetup, min_height_m: float, step_m: float = 5.0, count: int = 8):
    """The options table for a real area: Dx, Dy along and across its best azimuth, and an
    ``images`` column with the count the layout really plans at each height."""
    from .options import flight_options

    dx, dy, az_grid = best_extent(area, setup, min_height_m)
    az = az_grid + area.convergence_deg

    def planned(h):
        return plan_survey(area, setup, PlanSettings(height_m=h, azimuth_deg=az)).images

    return flight_options(setup, dx, dy, min_height_m, step_m, count, planned_images=planned)


def _stations_of_pass(p: lay.Pass, order, strip_offset: int):
    """Arrays of one pass's stations in flight order (strip frame), vectorised per segment."""
    counts = np.array([p.segments[i].stations for i, _ in order], dtype=int)
    seg_of = np.repeat(np.arange(len(order)), counts)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]) if len(counts) else np.zeros(0, int)
    k = np.arange(counts.sum()) - np.repeat(starts, counts)  # index within the segment
    j0 = np.array([p.segments[i].j0 for i, _ in order])
    j1 = np.array([p.segments[i].j1 for i, _ in order])
    rev = np.array([r for _, r in order], dtype=bool)
    j = np.where(rev[seg_of], j1[seg_of] - k, j0[seg_of] + k)
    u = p.x0 + j * p.base
    v = np.array([p.segments[i].v for i, _ in order])[seg_of]
    strip = np.array([p.segments[i].strip for i, _ in order])[seg_of] + strip_offset
    heading = np.where(rev[seg_of], (p.azimuth_deg + 180.0) % 360.0, p.azimuth_deg % 360.0)
    return u, v, strip, heading, seg_of, counts


def plan_survey(area: SurveyArea, setup: ImagingSetup, settings: PlanSettings) -> FlightPlan:
    """Lay out strips and camera stations over ``area`` and predict what the survey gives."""
    height = _resolve_height(setup, settings)
    target = setup.at(height)
    dem = settings.dem
    follow = dem is not None and settings.terrain == "follow"
    tol = settings.terrain_tolerance_m
    if follow and tol >= height:
        raise InputError(
            f"a terrain tolerance of {tol:g} m at {height:g} m above ground would let the aircraft touch the ground; "
            "use a smaller --terrain-tolerance"
        )
    # base and spacing for the smallest footprint: the overlap never drops below the target
    g = setup.at(height - tol) if follow else target
    warnings = []
    if height > settings.height_warning_m:
        warnings.append(
            f"flying height {height:.0f} m is above {settings.height_warning_m:g} m above ground: check the "
            "airspace rules"
        )
    vmax = float(g.max_speed_ms)
    speed = min(vmax, settings.max_speed_ms)
    if vmax > settings.max_speed_ms:
        warnings.append(
            f"speed limited to {settings.max_speed_ms:g} m/s by the aircraft (the trigger interval allows "
            f"{vmax:.1f} m/s)"
        )
    base, spacing, along = float(g.base_m), float(g.line_spacing_m), float(g.footprint_along_m)
    utm = area.utm
    no_fly = settings.no_fly
    if no_fly is not None and not no_fly.is_empty:
        mapped = utm.difference(no_fly)
        if mapped.area < 1e-6 * utm.area:
            raise InputError("the no-fly zones cover the whole survey area: nothing can be flown")
    centre = (utm.centroid.x, utm.centroid.y)
    if settings.azimuth_deg is not None:
        az = (float(settings.azimuth_deg) - area.convergence_deg) % 180.0
    else:
        az = choose_azimuth(utm, g, speed, settings.turn_s, no_fly)
    passes = [lay.layout_pass(utm, az, base, spacing, along, no_fly, centre)]
    if settings.crosshatch:
        passes.append(lay.layout_pass(utm, (az + 90.0) % 360.0, base, spacing, along, no_fly, centre))
    if not any(p.segments for p in passes):
        raise InputError("no photo segment could be laid out (is the area inside a no-fly zone?)")

    # home: the given point, else the first station of the plan
    home_xy = None
    if settings.home_lonlat is not None:
        hx, hy = area.xy([settings.home_lonlat[0]], [settings.home_lonlat[1]])
        home_xy = (float(hx[0]), float(hy[0]))
        if no_fly is not None and not no_fly.is_empty and no_fly.contains(shapely.Point(home_xy)):
            raise InputError("the home point lies inside a no-fly zone; take off elsewhere")

    xs, ys, strips_, heads, segids = [], [], [], [], []
    seg_records = []  # (strip, first, last, heading, start_xy, end_xy)
    strip_offset = 0
    n_done = 0
    pos_xy = home_xy
    for p in passes:
        pcx, pcy = p.centre
        start_uv = lay.turn(pos_xy[0], pos_xy[1], p.azimuth_deg, pcx, pcy) if pos_xy is not None else None
        order = lay.order_segments(list(p.segments), start_uv)
        u, v, strip, heading, seg_of, counts = _stations_of_pass(p, order, strip_offset)
        x, y = lay.unturn(u, v, p.azimuth_deg, pcx, pcy)
        ends = np.cumsum(counts) - 1
        firsts = ends - counts + 1
        for si in range(len(order)):
            f, l = int(firsts[si]), int(ends[si])
            seg_records.append((int(strip[f]), n_done + f, n_done + l, float(heading[f]),
                                (float(x[f]), float(y[f])), (float(x[l]), float(y[l]))))
        xs.append(x), ys.append(y), strips_.append(strip), heads.append(heading)
        segids.append(seg_of + (len(seg_records) - len(order)))
        n_done += len(u)
        strip_offset += p.strips
        pos_xy = (float(x[-1]), float(y[-1]))
    x = np.concatenate(xs)
    y = np.concatenate(ys)
    strip = np.concatenate(strips_).astype(int)
    heading = np.concatenate(heads)
    segment = np.concatenate(segids).astype(int)
    n = len(x)
    if home_xy is None:
        home_xy = (float(x[0]), float(y[0]))

    seg_start = np.array([r[1] for r in seg_records])
    seg_len = np.array([math.dist(r[4], r[5]) for r in seg_records])
    offset_in_seg = np.hypot(x - x[seg_start[segment]], y - y[seg_start[segment]])

    # altitudes: flat ground, or fitted to the DEM
    ground = alt_amsl = None
    home_ground = None
    profiles = [(np.array([0.0, L]), np.array([height, height])) for L in seg_len]  # (s, alt_rel_home)
    agl = np.full(n, height)
    alt_rel = agl
    if dem is not None:
        epsg = area.utm_epsg
        ground = dem.sample_checked(x, y, epsg, "camera stations")
        home_ground = float(dem.sample_checked([home_xy[0]], [home_xy[1]], epsg, "home point")[0])
        step = terrain_mod.profile_step(dem)
        alt_amsl = np.empty(n)
        zprof = []
        if not follow:
            half = 0.5 * float(g.footprint_across_m)
            strip_top: dict[int, float] = {}
            for r in seg_records:
                a_rad = math.radians(r[3])
                nx, ny = -math.cos(a_rad), math.sin(a_rad)  # across the strip
                top = -math.inf
                for off in (-1.0, -0.5, 0.0, 0.5, 1.0):
                    sx, sy = r[4][0] + off * half * nx, r[4][1] + off * half * ny
                    ex, ey = r[5][0] + off * half * nx, r[5][1] + off * half * ny
                    top = max(top, float(terrain_mod.strip_profile(dem, (sx, sy), (ex, ey), epsg, step)[3].max()))
                strip_top[r[0]] = max(strip_top.get(r[0], -math.inf), top)
            for k, r in enumerate(seg_records):
                z = strip_top[r[0]] + height
                alt_amsl[r[1] : r[2] + 1] = z
                zprof.append((np.array([0.0, seg_len[k]]), np.array([z, z])))
        else:
            steepest = 0.0
            for k, r in enumerate(seg_records):
                sd, _, _, gz = terrain_mod.strip_profile(dem, r[4], r[5], epsg, step)
                want = gz + height
                keep = terrain_mod.douglas_peucker(sd, want, 0.8 * tol)
                ws, wz = sd[keep], want[keep]
                if len(ws) > 1:
                    steepest = max(steepest, float(np.max(np.abs(np.diff(wz) / np.maximum(np.diff(ws), 1e-9)))))
                alt_amsl[r[1] : r[2] + 1] = np.interp(offset_in_seg[r[1] : r[2] + 1], ws, wz)
                zprof.append((ws, wz))
            if steepest > 0 and speed * steepest > settings.max_climb_ms:
                slow = settings.max_climb_ms / steepest
                warnings.append(
                    f"speed lowered to {slow:.2f} m/s so that following the terrain (slopes up to "
                    f"{math.degrees(math.atan(steepest)):.0f} deg) needs no more than {settings.max_climb_ms:g} m/s climb"
                )
                speed = slow
        agl = alt_amsl - ground
        if np.any(agl <= 0):
            raise InputError("at this height the aircraft would be below the ground somewhere; fly higher")
        alt_rel = alt_amsl - home_ground
        profiles = [(ps, pz - home_ground) for ps, pz in zprof]

    # the route: path distance at every station, transits around no-fly zones
    router = lay.Router(no_fly)
    lead = settings.turnaround_m

    def leads(p0, p1, grid_heading):
        a = math.radians(grid_heading)
        dx, dy = lead * math.sin(a), lead * math.cos(a)
        return (p0[0] - dx, p0[1] - dy), (p1[0] + dx, p1[1] + dy)

    transits = []
    prev_end = home_xy
    for r in seg_records:
        li, lo = leads(r[4], r[5], r[3])
        transits.append(router.path(prev_end, li))
        prev_end = lo
    transit_len = np.array([lay.polyline_length(t) for t in transits])
    # cumulative distance at each segment's first station (the out leg from home excluded)
    t_before = lead + np.concatenate([[0.0], np.cumsum(transit_len[1:] + seg_len[:-1] + 2 * lead)]) \
        if len(seg_records) else np.zeros(0)
    dist = t_before[segment] + offset_in_seg
    turns = segment.astype(float)  # turns flown before each station: one a segment change
    t_station = dist / speed + turns * settings.turn_s

    flights_idx = _split_flights(x, y, t_station, home_xy, speed, settings, router)
    flight = np.zeros(n, dtype=int)
    flights: list[Flight] = []
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        flight[i0 : i1 + 1] = fnum
    segments: list[FlightSegment] = []
    for k, r in enumerate(seg_records):
        strip_no, f, l, hd, p0, p1 = r
        ps, pz = profiles[k]
        # a flight boundary may cut a segment: split it there
        cuts = [f] + [i0 for (i0, _) in flights_idx if f < i0 <= l] + [l + 1]
        for a, b in zip(cuts[:-1], cuts[1:]):
            sa, sb = offset_in_seg[a], offset_in_seg[b - 1]
            inner = (ps > sa + 1e-6) & (ps < sb - 1e-6)
            svals = np.concatenate([[sa], ps[inner], [sb]])
            zvals = np.concatenate([[alt_rel[a]], pz[inner], [alt_rel[b - 1]]])
            L = seg_len[k] if seg_len[k] > 0 else 1.0
            prof = tuple((float(p0[0] + (p1[0] - p0[0]) * sv / L), float(p0[1] + (p1[1] - p0[1]) * sv / L),
                          float(zv)) for sv, zv in zip(svals, zvals))
            start, end = (float(x[a]), float(y[a])), (float(x[b - 1]), float(y[b - 1]))
            li, lo = leads(start, end, hd)
            segments.append(FlightSegment(int(flight[a]), strip_no, a, b - 1, start, end, hd, base, prof, li, lo))
    total_len = 0.0
    total_t = 0.0
    for fnum, (i0, i1) in enumerate(flights_idx, start=1):
        segs = [s for s in segments if s.flight == fnum]
        path = list(router.path(home_xy, segs[0].lead_in))
        for s_prev, s in zip([None] + segs[:-1], segs):
            if s_prev is not None:
                path.extend(router.path(s_prev.lead_out, s.lead_in)[1:])
            for pt in (s.start, s.end, s.lead_out):
                if pt != path[-1]:
                    path.append(pt)
        path.extend(router.path(segs[-1].lead_out, home_xy)[1:])
        length = lay.polyline_length(path)
        time_s = length / speed + settings.turn_s * (len(segs) - 1)
        flights.append(Flight(fnum, i0, i1, tuple(path), length, time_s))
        total_len += length
        total_t += time_s
    if no_fly is not None and not no_fly.is_empty:
        for fl in flights:
            line = shapely.LineString(fl.path)
            if no_fly.intersection(line).length > 1e-3:
                raise InputError(
                    f"flight {fl.number} cannot reach every segment without crossing a no-fly zone; "
                    "move the home point or split the area"
                )

    lon, lat = area.lonlat(x, y)
    conv = area.convergence_deg
    stations = Stations(
        seq=np.arange(1, n + 1), strip=strip, segment=segment, flight=flight, x=x, y=y, lon=lon, lat=lat,
        height_agl_m=agl, alt_rel_home_m=alt_rel, ground_m=ground, alt_amsl_m=alt_amsl,
        heading_deg=(heading + conv) % 360.0, grid_heading_deg=heading,
    )
    segments = [replace(s, heading_deg=(s.heading_deg + conv) % 360.0) for s in segments]
    images_thesis = int(pg.images_thesis(*lay.extent(area.utm, az), base, spacing)[2])
    strips_total = sum(p.strips for p in passes)
    plan = FlightPlan(
        area=area, setup=setup, settings=settings, geometry=g, target=target, height_m=height,
        azimuth_deg=float((az + area.convergence_deg) % 180.0), grid_azimuth_deg=float(az),
        strips=strips_total, stations=stations, segments=tuple(segments), flights=tuple(flights),
        home_xy=home_xy, speed_ms=speed, path_length_m=total_len, flight_time_s=total_t,
        images_thesis=images_thesis, coverage={}, home_ground_m=home_ground, warnings=tuple(warnings),
    )
    return replace(plan, coverage=coverage(plan, az))


def _split_flights(x, y, t_station, home_xy, speed, settings: PlanSettings, router):
    """Station index ranges of the flights that each fit a battery (with the reserve)."""
    n = len(x)
    if settings.endurance_min is None:
        return [(0, n - 1)]
    usable = settings.endurance_min * 60.0 * (1.0 - settings.reserve)
    back = np.hypot(x - home_xy[0], y - home_xy[1]) / speed
    out = []
    i0 = 0
    while i0 < n:
        t_out = back[i0]
        total = t_out + (t_station[i0:] - t_station[i0]) + back[i0:]
        ok = total <= usable
        if not ok[0]:
            raise InputError(
                f"a {settings.endurance_min:g} min battery ({(1 - settings.reserve) * 100:.0f} % usable) cannot "
                "fly out to the area and back: move the home point closer or raise --endurance-min"
            )
        bad = np.flatnonzero(~ok)
        i1 = i0 + (int(bad[0]) - 1 if len(bad) else n - 1 - i0)
        out.append((i0, i1))
        i0 = i1 + 1
        if len(out) > 10000:
            raise InputError("more than 10000 flights: raise --endurance-min")
    return out


def coverage(plan: FlightPlan, az: float, max_cells: int = 4_000_000) -> dict:
    """Share of the area seen by at least one and at least two images (from the footprints).

    Rasterised in the first pass's strip frame, where every footprint (of either pass) is an
    axis-aligned rectangle: a 2D difference array counts them exactly at each cell centre.
    """
    st = plan.stations
    area = plan.area.utm
    g = plan.geometry
    c = area.centroid
    a = lay.turn_geom(area, az, c.x, c.y)
    minu, minv, maxu, maxv = a.bounds
    cell = max(math.sqrt(area.area / max_cells * 1.0), min(float(g.base_m), float(g.line_spacing_m)) / 8.0)
    cell = max(cell, math.sqrt((maxu - minu) * (maxv - minv) / max_cells))
    nu = max(1, int(math.ceil((maxu - minu) / cell)))
    nv = max(1, int(math.ceil((maxv - minv) / cell)))
    u, v = lay.turn(st.x, st.y, az, c.x, c.y)
    hu, hv = plan.footprint_half_sizes()
    rel = (np.asarray(st.grid_heading_deg) - az) % 180.0
    crossed = np.abs(rel - 90.0) < 45.0  # second pass: the footprint is turned by 90 degrees
    eu = np.where(crossed, hv, hu)
    ev = np.where(crossed, hu, hv)
    # cell centres at min + (i + 0.5) * cell; rectangle covers centres i0..i1
    i0 = np.clip(np.ceil((u - eu - minu) / cell - 0.5), 0, nu).astype(int)
    i1 = np.clip(np.floor((u + eu - minu) / cell - 0.5), -1, nu - 1).astype(int)
    j0 = np.clip(np.ceil((v - ev - minv) / cell - 0.5), 0, nv).astype(int)
    j1 = np.clip(np.floor((v + ev - minv) / cell - 0.5), -1, nv - 1).astype(int)
    keep = (i1 >= i0) & (j1 >= j0)
    i0, i1, j0, j1 = i0[keep], i1[keep], j0[keep], j1[keep]
    diff = np.zeros((nv + 1, nu + 1), dtype=np.int32)
    np.add.at(diff, (j0, i0), 1)
    np.add.at(diff, (j0, i1 + 1), -1)
    np.add.at(diff, (j1 + 1, i0), -1)
    np.add.at(diff, (j1 + 1, i1 + 1), 1)
    count = diff.cumsum(axis=0).cumsum(axis=1)[:nv, :nu]
    # the area's cells by a scanline through the cell centres (even-odd rule)
    cv = minv + (np.arange(nv) + 0.5) * cell
    row, ua, ub = lay.scanline(lay.ring_edges(a), cv)
    ia = np.clip(np.ceil((ua - minu) / cell - 0.5), 0, nu).astype(int)
    ib = np.clip(np.ceil((ub - minu) / cell - 0.5), 0, nu).astype(int)
    mark = np.zeros((nv, nu + 1), dtype=np.int32)
    np.add.at(mark, (row, ia), 1)
    np.add.at(mark, (row, ib), -1)
    inside = mark.cumsum(axis=1)[:, :nu] > 0
    cells = int(inside.sum())
    if cells == 0:
        return {"seen_1": 0.0, "seen_2": 0.0, "cell_m": cell, "cells": 0}
    seen = count[inside]
    return {
        "seen_1": round(float((seen >= 1).mean()), 6),
        "seen_2": round(float((seen >= 2).mean()), 6),
        "cell_m": round(cell, 3),
        "cells": cells,
    }
