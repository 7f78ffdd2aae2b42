"""The plan's model: what a survey asks for (:class:`PlanSettings`) and what the planner
gives (:class:`FlightPlan` with its :class:`Stations`, segments and flights). The stages of
:mod:`.plan` and the ground fit (:mod:`.ground_fit`) pass these; none of them plans."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypedDict

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from . import photogrammetry as pg
from .area import SurveyArea
from .choices import Airframe, LongSide, TerrainMode
from .corridor import Corridor
from .errors import InputError
from .fields import Shell, render
from .imaging import Figures, ImagingSetup, check_field
from .planning.scanlines import ring_edges
from .results import Coverage, PlanSummary
from .terrain import Dem
from .wind import Kinematics, Wind

if TYPE_CHECKING:
    from .ground_control import GroundControl
    from .planning.path_bound import Rows, Strips

#: Height above ground that triggers a warning (m): the common regulatory limit.
DEFAULT_HEIGHT_WARNING_M = 120.0
#: Time lost in each turn (s) unless the user says otherwise.
DEFAULT_TURN_S = 6.0
#: How far beyond what a plan stays inside the ground it keeps out of reaches (m): any path
#: that left would have to cross it.
AROUND_INSIDE_M = 500.0
#: The most camera stations a plan may have; a larger one is refused before it is laid out.
MAX_STATIONS = 5_000_000


@dataclass(frozen=True)
class PlanSettings:
    """The survey's wishes. Exactly one of ``height_m`` and ``gsd_m``."""

    height_m: float | None = None
    gsd_m: float | None = None
    azimuth_deg: float | None = None  # strips' direction from true north; None: the best one
    crosshatch: bool = False
    max_speed_ms: float = 15.0  # the aircraft's limit
    min_speed_ms: float = 0.5  # the slowest it holds on a survey line (a fixed wing's stall margin)
    turn_s: float = DEFAULT_TURN_S  # time lost in each turn (decelerate, turn, accelerate)
    turnaround_m: float = 0.0  # straight run before and after every photo segment
    home_lonlat: tuple[float, float] | None = None
    endurance_min: float | None = None
    reserve: float = 0.20  # share of the endurance kept in reserve
    no_fly: BaseGeometry | None = None  # UTM, in the area's zone
    #: each metre of the path outside the area's outline (its holes filled) counts this much
    #: more than a metre inside when the azimuth and the sensor's side are chosen (their cost
    #: is the flight time); 0: the flight time alone
    outside_weight: float = 1.0
    #: the flight path kept inside the area's outline (its holes may be flown over), but for
    #: the way from a take-off point outside it; the promise is then kept only where stations
    #: inside reach (flightplan_gis.planning.inside)
    stay_inside: bool = False
    #: with ``stay_inside``: what the photos and the path stay in, the area's outline (UTM; the
    #: planner sets it), and the way in from a take-off point outside it, the path's alone
    inside_of: BaseGeometry | None = field(default=None, compare=False, repr=False)
    way_in: BaseGeometry | None = field(default=None, compare=False, repr=False)
    #: where the transits (the turns, the ways between runs, to and from home) keep within
    #: where they can go round (UTM): the outline grown by half a footprint, set by the
    #: planner for each sensor side (:attr:`avoid_transits`); None: anywhere
    reach_of: BaseGeometry | None = field(default=None, compare=False, repr=False)
    height_warning_m: float = DEFAULT_HEIGHT_WARNING_M
    dem: Dem | None = field(default=None, compare=False, repr=False)
    terrain: str = "strip"  # with a DEM: "strip" (one altitude a strip) or "follow"
    terrain_tolerance_m: float = 5.0
    max_climb_ms: float = 3.0
    long_side: str | None = None  # "along", "across", "auto" (the faster); None: the imaging setup's
    #: run ends left to the neighbouring strips where they keep the promise (flightplan_gis.planning.run_ends)
    stagger_ends: bool = True
    #: the flight lines' end stations drawn in towards the area's edge, spaced closer, where
    #: they keep the promise (flightplan_gis.planning.dense_ends); over flat ground, not along
    #: a corridor. False: every line's ends on the lattice of its base
    dense_ends: bool = True
    #: a corridor's legs (flightplan_gis.corridor): strips parallel to each leg on its share
    corridor: Corridor | None = field(default=None, compare=False, repr=False)
    #: how far from its station each photo may be taken (m): the aircraft's position error; the
    #: promise is kept on footprints this much smaller on every side. None: the aircraft's own
    #: (the camera database's ``position_error_m``, else a standalone GNSS's)
    position_error_m: float | None = None
    #: the wind the survey is flown in (flightplan_gis.wind); None: calm air
    wind: Wind | None = None
    #: how the aircraft flies in the wind: a multirotor holds its ground speed, a fixed wing its airspeed
    airframe: str = Airframe.MULTIROTOR
    #: the strongest wind the aircraft flies in (m/s); None: the aircraft's (the camera database's)
    max_wind_ms: float | None = None
    #: the fastest it flies through the air (m/s); None: the aircraft's, else ``max_speed_ms``
    max_airspeed_ms: float | None = None

    @functools.cached_property
    def avoid(self) -> BaseGeometry | None:
        """What the path keeps out of: the no-fly zones, and with ``inside_of`` the ground
        around it and its way in (a ring far enough out that no path goes round it)."""
        return self._around(self.fenced_in)

    @functools.cached_property
    def avoid_transits(self) -> BaseGeometry | None:
        """What the transits are routed round where a way round is found
        (:class:`~flightplan_gis.planning.transits.WithinReach`): :attr:`avoid`, and the ground
        beyond ``reach_of``."""
        if self.reach_of is None or self.inside_of is not None:
            return self.avoid
        return self._around(self.reach_of)

    @functools.cached_property
    def avoid_photos(self) -> BaseGeometry | None:
        """Where no photo is laid out: :attr:`avoid`, and the way in too (it is flown, not
        photographed)."""
        return self._around(self.inside_of)

    @property
    def fenced_in(self) -> BaseGeometry | None:
        """What the path stays in: ``inside_of`` and the way in; None: no such bound."""
        if self.inside_of is None or self.way_in is None:
            return self.inside_of
        return shapely.union(self.inside_of, self.way_in)

    def _around(self, inside: BaseGeometry | None) -> BaseGeometry | None:
        if inside is None:
            return self.no_fly
        reach = self.fenced_in if self.fenced_in is not None else inside
        frame = shapely.box(*reach.bounds).buffer(AROUND_INSIDE_M, join_style="mitre")
        ring = frame.difference(inside)
        nf = self.no_fly
        return ring if nf is None or nf.is_empty else shapely.union(ring, nf)

    def __post_init__(self) -> None:
        if self.corridor is not None and self.crosshatch:
            raise InputError("a corridor is flown along its centreline: leave out ⟦crosshatch⟧")
        if (self.height_m is None) == (self.gsd_m is None):
            raise InputError("give exactly one of ⟦height_m⟧ and ⟦gsd_m⟧")
        if self.height_m is not None:
            check_field("height_m", self.height_m)
        if self.gsd_m is not None:
            check_field("gsd_m", self.gsd_m)
        if self.azimuth_deg is not None:
            check_field("azimuth_deg", self.azimuth_deg)
        check_field("max_speed_ms", self.max_speed_ms)
        check_field("min_speed_ms", self.min_speed_ms)
        if self.min_speed_ms > self.max_speed_ms:
            raise InputError(
                f"⟦min_speed_ms⟧ {self.min_speed_ms:g} m/s is above ⟦max_speed_ms⟧ {self.max_speed_ms:g} m/s; "
                "give the aircraft's slowest and fastest survey speeds"
            )
        check_field("turn_s", self.turn_s)
        check_field("turnaround_m", self.turnaround_m)
        if self.endurance_min is not None:
            check_field("endurance_min", self.endurance_min)
        check_field("reserve", self.reserve)
        check_field("outside_weight", self.outside_weight)
        if self.terrain not in TerrainMode.words():
            raise InputError(f"terrain mode must be strip or follow, got {self.terrain!r}")
        check_field("terrain_tolerance_m", self.terrain_tolerance_m)
        check_field("max_climb_ms", self.max_climb_ms)
        check_field("height_warning_m", self.height_warning_m)
        if self.position_error_m is not None:
            check_field("position_error_m", self.position_error_m)
        if self.airframe not in Airframe.words():
            raise InputError(f"airframe must be multirotor or fixed-wing, got {self.airframe!r}")
        if self.max_wind_ms is not None:
            check_field("max_wind_ms", self.max_wind_ms)
        if self.max_airspeed_ms is not None:
            check_field("max_airspeed_ms", self.max_airspeed_ms)
        if self.long_side is not None and self.long_side not in LongSide.words():
            raise InputError(f"long side must be along, across or auto, got {self.long_side!r}")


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
    pass_no: np.ndarray | None = None  # 1, or 2 for the crosshatch pass
    #: each station's place on its pass's lattice, in bases (Sequence.lattice); None: not kept
    lattice: np.ndarray | None = None
    #: a fixed wing's crab in the wind at each station (deg, its camera turned this much from
    #: the track, clockwise); None: none (calm air, or a multirotor)
    crab_deg: np.ndarray | None = None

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
    #: waypoints along the segment: ((x, y, alt_rel_home_m), ...), start to end
    profile: tuple[tuple[float, float, float], ...] = ()
    lead_in: tuple[float, float] | None = None  # where the straight run-in starts (turnaround)
    lead_out: tuple[float, float] | None = None  # where the run-out ends
    line: int = 0  # the flight line it lies on, counted in flight order (runs of one line: no turn)
    #: the layout's line it lies on: (pass from 1, the line's index among the pass's)
    key: tuple[int, int] = (0, 0)
    #: each profile leg's speed over the ground (m/s), where some leg is flown slower than the
    #: plan's speed (follow mode over steep ground); (): every leg at the plan's speed
    speeds: tuple[float, ...] = ()
    #: the speed of the leg into it from the segment before it on its line (m/s), where that
    #: leg is flown slower than the plan's speed; None: at the plan's speed
    speed_in: float | None = None


@dataclass(frozen=True)
class Flight:
    number: int
    first: int  # station index
    last: int
    path: tuple[tuple[float, float], ...]  # UTM: home, transits, photo lines, home
    length_m: float
    time_s: float
    #: the battery it draws, in seconds of the calm-air survey's draw (flightplan_gis.wind);
    #: None: its time (calm air)
    battery_s: float | None = None


def footprint_corners(
    x: npt.ArrayLike,
    y: npt.ArrayLike,
    grid_heading_deg: npt.ArrayLike,
    half_along: npt.ArrayLike,
    half_across: npt.ArrayLike,
) -> npt.NDArray[np.float64]:
    """(n, 4, 2) corners of rectangles centred on (x, y), turned to the grid headings, with
    the given half sizes along and across the track (arrays or scalars)."""
    hu, hv = np.asarray(half_along, dtype=float)[..., None], np.asarray(half_across, dtype=float)[..., None]
    a = np.radians(np.asarray(grid_heading_deg, dtype=float))[:, None]
    s, c = np.sin(a), np.cos(a)
    # along unit (s, c), across unit (-c, s)
    du = np.array([1, 1, -1, -1], dtype=float)[None, :] * hu
    dv = np.array([1, -1, -1, 1], dtype=float)[None, :] * hv
    px = np.asarray(x, dtype=float)[:, None] + du * s - dv * c
    py = np.asarray(y, dtype=float)[:, None] + du * c + dv * s
    return np.stack([px, py], axis=-1)


@dataclass(frozen=True)
class Shots:
    """The camera stations as the photos they take: where each is, at which height, and the
    nadir footprint it sees, before any route or coverage (what the promise is counted on)."""

    area: SurveyArea
    setup: ImagingSetup
    figures: Figures
    stations: Stations
    #: the position error the promise is counted with: every footprint this much smaller on
    #: every side (the planner's count); 0: the footprints as they are (the outputs')
    slack_m: float = 0.0
    #: the footprints turned by each station's crab (the photos as taken); False: on the
    #: track, ``slack_m`` holding the crab (the planner's count, on the rectangle every
    #: turned footprint holds)
    turned: bool = True

    def footprint_half_sizes(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Half the footprint along and across the strip at every station (m), from its
        height, less the slack."""
        cam = self.setup.camera
        along, across = pg.footprint_m(
            self.stations.height_agl_m,
            cam.sensor_width_mm,
            cam.sensor_height_mm,
            self.setup.focal_mm,
            self.setup.long_side,
        )
        return 0.5 * along - self.slack_m, 0.5 * across - self.slack_m

    def footprint_corners(self) -> np.ndarray:
        """(n, 4, 2) UTM corners of every station's nadir footprint on flat ground (ground
        metres turned into grid metres by the scale factor)."""
        hu, hv = self.footprint_half_sizes()
        k = self.area.scale_factor
        hu, hv = hu * k, hv * k
        heading = self.stations.grid_heading_deg
        if self.turned and self.stations.crab_deg is not None:
            heading = heading + self.stations.crab_deg
        return footprint_corners(self.stations.x, self.stations.y, heading, hu, hv)

    def footprints(self) -> np.ndarray:
        """Footprint polygons (UTM), one per station, in station order (shapely array)."""
        polygons: np.ndarray = shapely.polygons(self.footprint_corners())
        return polygons


class _SlowFigures(TypedDict, total=False):
    """A plan's slow stretches, for its summary (none: every leg at the plan's speed)."""

    slowest_ms: float
    slow_share: float


class _WindFigures(TypedDict, total=False):
    """A plan's figures in the wind, for its summary (none: calm air)."""

    wind_ms: float
    wind_from_deg: float
    airframe: str
    ground_speed_min_ms: float
    ground_speed_max_ms: float
    battery_min: float | None


@dataclass(frozen=True)
class FlightPlan:
    area: SurveyArea
    setup: ImagingSetup
    settings: PlanSettings
    figures: Figures  # the layout's figures: base, spacing, footprint (0-d arrays)
    target: Figures  # the figures at the flying height: GSD, accuracies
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
    coverage: Coverage
    home_ground_m: float | None = None
    warnings: tuple[str, ...] = field(default_factory=tuple)
    images_own_bands: int = 0  # the fewest images with each strip keeping the promise on its own band
    images_laid_out: int = 0  # the stations laid out before run ends were left to neighbouring strips
    #: the fewest any plan of parallel strips needs to keep the promise here (flightplan_gis.planning.image_bound)
    images_promise_bound: int | None = None
    promise_gaps: BaseGeometry | None = field(default=None, compare=False, repr=False)  # UTM; None: no gap
    #: what the plan did that the figures do not show, each a sentence
    notes: tuple[str, ...] = ()
    #: how the aircraft goes over the ground in the plan's wind; None: calm air
    kinematics: Kinematics | None = field(default=None, compare=False, repr=False)
    #: how much smaller on every side the promise counted each footprint for a fixed wing's crab (m)
    crab_slack_m: float = 0.0
    #: the ground control points and checkpoints placed with the plan (flightplan_gis.ground_control)
    ground_control: GroundControl | None = field(default=None, compare=False, repr=False)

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

    @property
    def home_lonlat(self) -> tuple[float, float]:
        lon, lat = self.area.lonlat([self.home_xy[0]], [self.home_xy[1]])
        return float(lon[0]), float(lat[0])

    @property
    def shots(self) -> Shots:
        """The plan's stations as the photos they take."""
        return Shots(self.area, self.setup, self.figures, self.stations)

    def footprint_half_sizes(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Half the footprint along and across the strip at every station (m), from its height."""
        return self.shots.footprint_half_sizes()

    def footprint_corners(self) -> np.ndarray:
        """(n, 4, 2) UTM corners of every station's nadir footprint (:meth:`Shots.footprint_corners`)."""
        return self.shots.footprint_corners()

    def footprints(self) -> np.ndarray:
        """Footprint polygons (UTM), one per station, in station order (shapely array)."""
        return self.shots.footprints()

    def summary(self, shell: Shell = Shell.CLI) -> PlanSummary:
        """The plan's figures; its warnings and notes name the options as ``shell`` does."""
        g = self.figures
        t = self.target
        gsd = self.station_gsd_m()
        within = float(np.mean(np.abs(gsd / float(t.gsd_m) - 1.0) <= 0.10)) if len(gsd) else 0.0
        out_m, far_m = self.outside_figures()
        return PlanSummary(
            area_name=self.area.name,
            utm_epsg=self.area.utm_epsg,
            area_m2=round(self.area.area_m2, 1),
            camera=self.setup.camera.name,
            focal_mm=self.setup.focal_mm,
            long_side=self.setup.long_side,
            long_side_auto=self.settings.long_side == LongSide.AUTO,
            forward_overlap_pct=self.setup.forward * 100,
            side_overlap_pct=self.setup.side * 100,
            epoch_s=self.setup.epoch_s,
            height_m=self.height_m,
            azimuth_deg=round(self.azimuth_deg, 3),
            grid_azimuth_deg=round(self.grid_azimuth_deg, 3),
            crosshatch=self.settings.crosshatch,
            strips=self.strips,
            images=self.images,
            images_thesis=self.images_thesis,
            images_own_bands=self.images_own_bands,
            images_laid_out=self.images_laid_out,
            images_promise_bound=self.images_promise_bound,
            base_m=float(g.base_m),
            line_spacing_m=float(g.line_spacing_m),
            footprint_along_m=float(g.footprint_along_m),
            footprint_across_m=float(g.footprint_across_m),
            path_length_m=round(self.path_length_m, 1),
            flight_time_min=round(self.flight_time_s / 60.0, 2),
            flights=len(self.flights),
            gsd_cm=float(t.gsd_m) * 100,
            gsd_cm_min=float(gsd.min()) * 100,
            gsd_cm_max=float(gsd.max()) * 100,
            gsd_within_10pct=round(within, 4),
            sigma_xy_mm=float(t.sigma_xy_m) * 1000,
            sigma_z_mm=float(t.sigma_z_m) * 1000,
            sigma_z_all_rays_mm=float(t.sigma_z_all_rays_m) * 1000,
            max_speed_ms=float(g.max_speed_ms),
            speed_ms=self.speed_ms,
            shutter_s=float(pg.shutter_s(gsd.min(), self.fastest_ms, self.setup.blur_px)),
            shutter_at_max_speed_s=float(g.shutter_s),
            terrain=self.settings.terrain if self.settings.dem is not None else None,
            home_ground_m=self.home_ground_m,
            home_lonlat=self.home_lonlat,
            coverage=self.coverage,
            warnings=tuple(render(w, shell) for w in self.warnings),
            notes=tuple(render(n, shell) for n in tuple(self.area.notes) + tuple(self.notes)),
            position_error_m=self.settings.position_error_m,
            outside_m=round(out_m, 1),
            farthest_out_m=round(far_m, 2 if far_m < 0.1 else 1),
            path_promise_bound_m=None if self.path_promise_bound_m is None else round(self.path_promise_bound_m, 1),
            outside_weight=self.settings.outside_weight,
            **self._wind_figures(),
            **self._slow_figures(),
        )

    @functools.cached_property
    def path_promise_bound_m(self) -> float | None:
        """The shortest path (ground metres) any plan of these strips flies to keep the promise
        where this one keeps it, from its home and back (:mod:`flightplan_gis.planning.path_bound`).
        None over a DEM (the footprints are not the flat ones it counts on) and along a
        corridor (its strips bend)."""
        s = self.settings
        if s.dem is not None or s.corridor is not None or not len(self.stations):
            return None
        from .planning import path_bound as pb

        k, g, cell = self.area.scale_factor, self.figures, self.coverage.cell_m
        slack = (s.position_error_m or 0.0) + self.crab_slack_m
        st = self.stations
        passes = pb.strips_of(
            st.x, st.y, st.strip, st.pass_no if st.pass_no is not None else np.ones(len(st)), st.grid_heading_deg
        )
        # a zone kept out of cuts the lines at its own edges, not at the cells': on the ground
        kept_out = s.avoid is not None and not s.avoid.is_empty
        rows = None if kept_out else self._counted_rows(passes)
        region = self.area.utm
        if rows is None:  # the ground a half cell's diagonal in, each footprint a cell larger
            if self.promise_gaps is not None and not self.promise_gaps.is_empty:
                region = shapely.difference(region, self.promise_gaps)
            region = shapely.buffer(region, -cell * pb.HALF_DIAGONAL) if cell > 0 else region
        grown = cell if rows is None else 0.0
        found = pb.path_bound(
            region,
            passes,
            (float(g.footprint_along_m) - 2.0 * slack) * k + grown,
            (float(g.footprint_across_m) - 2.0 * slack) * k + grown,
            float(g.base_m) * k,
            pg.promised_views(self.setup.forward),
            pg.promised_views(self.setup.side),
            self.home_xy,
            s.avoid,
            rows,
        )
        return None if found is None else found / k

    def _counted_rows(self, passes: list[Strips]) -> Rows | None:
        """The centres of the cells this plan's promise is counted and kept on, as the path
        bound's rows (:func:`~flightplan_gis.planning.path_bound.cell_rows`): one pass, its
        cells those the count used. None otherwise (the bound then takes the ground a half
        cell in and the footprints a cell larger)."""
        from .planning import cells
        from .planning import path_bound as pb
        from .planning.layout import unturn

        if len(passes) != 1:
            return None
        g = self.figures
        r = cells.raster(self.area.utm, self.grid_azimuth_deg, float(g.base_m), float(g.line_spacing_m))
        if abs(r.cell - self.coverage.cell_m) > 1e-9 * r.cell:
            return None
        kept = r.inside
        if self.promise_gaps is not None and not self.promise_gaps.is_empty:
            rr, cc = np.nonzero(kept)
            u, v = r.minu + (cc + 0.5) * r.cell, r.minv + (rr + 0.5) * r.cell
            x, y = unturn(u, v, r.az_deg, *r.centre)
            kept = kept.copy()
            kept[rr, cc] = ~shapely.dwithin(self.promise_gaps, shapely.points(x, y), 1e-6)
        return pb.cell_rows(kept, r.minu, r.minv, r.cell, (r.az_deg, *r.centre), passes[0])

    @functools.cached_property
    def _outside(self) -> np.ndarray:
        """The pieces of the flight path outside the area's outline (grid metres), leg by leg: a
        leg flown out and back again counts twice (an overlay of the whole path would merge
        them)."""
        legs = [np.stack([p[:-1], p[1:]], axis=1) for p in (np.asarray(f.path, dtype=float) for f in self.flights)]
        legs = [g for g in legs if len(g)]
        if not legs:
            return np.empty(0, dtype=object)
        return outside_pieces(np.concatenate(legs), self.area.outline, self.area.outline_edges)

    def outside_length_m(self) -> float:
        """Metres of the flight path outside the area's outline (its holes are inside), as the
        flights' paths are: take-off, transits, photo lines."""
        return float(shapely.length(self._outside).sum()) / self.area.scale_factor

    def outside_figures(self) -> tuple[float, float]:
        """:meth:`outside_length_m` and the farthest the path goes out (m)."""
        length = self.outside_length_m()
        if length <= 0.0:
            return 0.0, 0.0
        far = _farthest_out(self._outside, self.area.outline, self.area.outline_edges[1])
        return length, far / self.area.scale_factor

    def _slow_figures(self) -> _SlowFigures:
        slow = [s for s in self.segments if s.speeds]
        if not slow:
            return {}
        lengths, flown_slow = 0.0, 0.0
        for s in self.segments:
            p = np.asarray(s.profile, dtype=float)[:, :2]
            legs = np.hypot(*np.diff(p, axis=0).T) if len(p) > 1 else np.zeros(0)
            lengths += float(legs.sum())
            if s.speeds:
                flown_slow += float(legs[np.asarray(s.speeds) < self.speed_ms - 1e-9].sum())
        return {
            "slowest_ms": min(min(s.speeds) for s in slow),
            "slow_share": round(flown_slow / lengths, 4) if lengths > 0 else 0.0,
        }

    def station_speed_ms(self) -> np.ndarray:
        """The speed over the ground at which each station is photographed (m/s): the plan's,
        slower on a follow-mode plan's slow stretches (at a stretch's end the slower)."""
        st = self.stations
        out = np.full(len(st), float(self.speed_ms))
        for s in self.segments:
            if not s.speeds:
                continue
            p = np.asarray(s.profile, dtype=float)[:, :2]
            cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
            sl = slice(s.first, s.last + 1)
            d = np.hypot(st.x[sl] - p[0, 0], st.y[sl] - p[0, 1])
            v = np.asarray(s.speeds, dtype=float)
            i = np.clip(np.searchsorted(cum, d, side="right") - 1, 0, len(v) - 1)
            at_vertex = (np.abs(cum[i] - d) < 1e-6) & (i > 0)
            out[sl] = np.where(at_vertex, np.minimum(v[i], v[np.maximum(i - 1, 0)]), v[i])
        return out

    @property
    def fastest_ms(self) -> float:
        """The fastest the camera moves over the ground while it takes photos (m/s): the
        plan's speed, or in the wind the most any station's track gives (a fixed wing's
        downwind ground speed); the shutter is set for it."""
        if self.kinematics is None or not len(self.stations):
            return self.speed_ms
        return max(self.speed_ms, float(self.kinematics.ground_speed(self.stations.heading_deg).max()))

    def _wind_figures(self) -> _WindFigures:
        kin = self.kinematics
        if kin is None:
            return {}
        gs = kin.ground_speed(self.stations.heading_deg) if len(self.stations) else np.array([kin.speed_ms])
        return {
            "wind_ms": kin.wind.speed_ms,
            "wind_from_deg": kin.wind.from_deg,
            "airframe": str(kin.airframe),
            "ground_speed_min_ms": round(float(gs.min()), 2),
            "ground_speed_max_ms": round(float(gs.max()), 2),
            # a fixed wing's battery is its time: said only where the power follows the wind
            "battery_min": (
                round(sum(f.battery_s or f.time_s for f in self.flights) / 60.0, 2) if kin.holds_ground_speed else None
            ),
        }


#: A piece of a leg this close (m) to the outline is along it, not outside: the line ends slid
#: to the edge lie on it rounded down by a millionth of a base, and an area read in another
#: CRS a millimetre or two off the same ground (a hop along the edge then flipped between
#: inside and outside, and the order with it).
ON_EDGE_M = 0.01


def outside_pieces(
    legs: np.ndarray, shape: BaseGeometry, edges: tuple[np.ndarray, shapely.STRtree] | None = None
) -> np.ndarray:
    """The pieces of the straight legs ``legs`` ((n, 2, 2) segments) outside the polygons
    ``shape`` (its boundary counts as inside), as linestrings, leg by leg: each leg cut where
    it meets the rings' edges (found in a tree of them) and each piece kept whose middle lies
    outside, so that an outline of many vertices costs what the legs that cross it do, not a
    polygon overlay a leg. ``edges``: the rings' edges and their tree
    (:attr:`.SurveyArea.outline_edges`), else made here."""
    legs = np.asarray(legs, dtype=float).reshape(-1, 2, 2)
    if edges is None:
        ring = ring_edges(shape).reshape(-1, 2, 2)
        edges = ring, shapely.STRtree(shapely.linestrings(ring))
    segs, tree = edges
    shapely.prepare(shape)
    leg_i, edge_j = tree.query(shapely.linestrings(legs), predicate="intersects")
    p, r = legs[leg_i, 0], legs[leg_i, 1] - legs[leg_i, 0]
    q, e = segs[edge_j, 0], segs[edge_j, 1] - segs[edge_j, 0]
    cross = r[:, 0] * e[:, 1] - r[:, 1] * e[:, 0]
    qp = q - p
    rr = np.maximum((r * r).sum(axis=1), 1e-300)
    crossing = np.abs(cross) > 1e-12 * np.sqrt(rr * np.maximum((e * e).sum(axis=1), 1e-300))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cross = (qp[:, 0] * e[:, 1] - qp[:, 1] * e[:, 0]) / cross
    # along a leg: where it crosses an edge, or (an edge along it) where the edge's ends lie
    t_ends = np.stack([(qp * r).sum(axis=1), ((qp + e) * r).sum(axis=1)], axis=1) / rr[:, None]
    cuts_i = np.concatenate(
        [leg_i[crossing], np.repeat(leg_i[~crossing], 2), np.arange(len(legs)), np.arange(len(legs))]
    )
    cuts_t = np.concatenate([t_cross[crossing], t_ends[~crossing].ravel(), np.zeros(len(legs)), np.ones(len(legs))])
    cuts_t = np.clip(cuts_t, 0.0, 1.0)
    order = np.lexsort((cuts_t, cuts_i))
    ci, ct = cuts_i[order], cuts_t[order]
    piece = (ci[1:] == ci[:-1]) & (ct[1:] > ct[:-1] + 1e-12)
    i, t0, t1 = ci[:-1][piece], ct[:-1][piece], ct[1:][piece]
    a, d = legs[i, 0], legs[i, 1] - legs[i, 0]
    real = np.hypot(d[:, 0], d[:, 1]) * (t1 - t0) > 1e-9  # a leg of no length has no piece
    i, t0, t1, a, d = i[real], t0[real], t1[real], a[real], d[real]
    mid = a + 0.5 * (t0 + t1)[:, None] * d
    # a piece along an edge is on the boundary (inside), to within ON_EDGE_M of it
    out = ~shapely.intersects_xy(shape, mid[:, 0], mid[:, 1])
    out[out] = ~shapely.dwithin(shape, shapely.points(mid[out]), ON_EDGE_M)
    ends = np.stack([a[out] + t0[out, None] * d[out], a[out] + t1[out, None] * d[out]], axis=1)
    pieces: np.ndarray = shapely.linestrings(ends) if len(ends) else np.empty(0, dtype=object)
    return pieces


def _farthest_out(out: np.ndarray, shape: BaseGeometry, tree: shapely.STRtree | None = None) -> float:
    """The farthest from ``shape`` (polygons) of the points every metre along
    the lines ``out`` outside it (grid metres), walking only the lines that can hold it: the
    distance to a shape changes by no more than the distance moved, so no point of a line lies
    farther out than its farthest vertex by more than half its length, and a line that falls
    short of the farthest vertex of all is passed over. Outside a polygon the distance to it is
    the distance to the nearest edge of its rings, found in a tree of their edges."""
    parts = shapely.get_parts(out)
    parts = parts[~shapely.is_empty(parts)]
    if not len(parts):
        return 0.0
    edges = shapely.STRtree(shapely.linestrings(ring_edges(shape).reshape(-1, 2, 2))) if tree is None else tree

    def away(xy: np.ndarray) -> np.ndarray:
        _, metres = edges.query_nearest(shapely.points(xy), return_distance=True, all_matches=False)
        return np.asarray(metres, dtype=float)

    xy, part = shapely.get_coordinates(parts, return_index=True)
    at_vertex = away(xy)
    vertex_most = np.full(len(parts), -np.inf)
    np.maximum.at(vertex_most, part, at_vertex)
    farthest = float(at_vertex.max())
    could = parts[vertex_most + 0.5 * shapely.length(parts) >= farthest]
    pts = shapely.get_coordinates(shapely.segmentize(could, 1.0))
    return max(farthest, float(away(pts).max())) if len(pts) else farthest
