"""The missions as flown: every written mission file executed the way its flight software
executes it (:mod:`.readers`, :mod:`.program`), and the promise counted on the photos that
gives by the photo check's own counter (:func:`flightplan_gis.check.check_photos`), with
every footprint shrunk by the position error (the worst any photo off its place by that much
can do), not on the planner's stations.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .. import hooks
from .program import Air, Flown, fly
from .readers import ACCEPT_RADIUS_M, Ground, read_mission

if TYPE_CHECKING:
    from ..model import FlightPlan
    from ..photos import Photo

__all__ = ["ACCEPT_RADIUS_M", "Air", "AsFlown", "Flown", "air_of", "as_flown", "as_flown_by_format", "fly_file"]

#: mission file endings and the targets that fly them
TARGET_OF = {
    ".plan": "QGroundControl .plan",
    ".waypoints": "WPL (ArduPilot)",
    "_litchi.csv": "Litchi",
    "_wpml.kmz": "DJI WPML",
    "_djifly.kmz": "DJI Fly",
}


def fly_file(
    path: str | Path,
    ground: Ground | None = None,
    accept_m: float | None = None,
    air_for: Callable[[float], Air | None] | None = None,
) -> Flown:
    """The photos one mission file takes, flown by its target; ``accept_m``: a MAVLink
    vehicle's acceptance radius (None: the firmware's default, ACCEPT_RADIUS_M); ``air_for``:
    the file's speed -> the wind it is flown in (:func:`air_of`; None: calm air)."""
    hooks.checkpoint("the missions as flown", counts=False)
    m = read_mission(path, ground, accept_m)
    hooks.checkpoint("the missions as flown", counts=False)
    air = air_for(m.speed_ms) if air_for is not None else None
    return replace(fly(m.steps, m.speed_ms, m.target, terrain=m.terrain, air=air), notes=m.notes)


def air_of(plan: FlightPlan, file_speed_ms: float | None = None) -> Air | None:
    """The wind of ``plan`` as its missions meet it (None: calm air): the plan's kinematics
    at the speed its file flies, the crab of a fixed wing, and a camera whose trigger takes a
    photo every trigger interval at the most (the one-off photos, such as a run's last, are
    not held to it)."""
    kin = plan.kinematics
    if kin is None:
        return None
    if file_speed_ms:
        kin = replace(kin, speed_ms=float(file_speed_ms))
    crab = None if kin.holds_ground_speed else kin.crab_deg
    return Air(kin.ground_speed, crab, float(plan.setup.epoch_s))


@dataclass(frozen=True)
class AsFlown:
    """The promise on the photos one format's files take (a plan's flights together)."""

    label: str  # the format and its target: "qgc (PX4)"
    files: int
    photos: int
    promised: float  # share of the area
    position_error_m: float
    notes: tuple[str, ...] = ()
    #: with the camera held to the plan's trigger interval for every photo, one-off photos
    #: (a run's last) as well as the trigger's (:func:`camera_held`), where that takes fewer
    #: photos: how many, and the promise on them (None: it takes them all, or the same ones)
    held_photos: int | None = None
    held_promised: float | None = None
    interval_s: float = 0.0


def _photos(flown: Sequence[Flown]) -> list[Photo]:
    from ..photos import Photo

    t0 = datetime(2020, 1, 1, tzinfo=UTC)
    out: list[Photo] = []
    offset = 0.0
    for f in flown:
        for k in range(len(f)):
            if k % 1024 == 0:
                hooks.checkpoint("the missions as flown", counts=False)
            out.append(
                Photo(
                    path=f"{f.target}-{len(out) + 1}",
                    lon=float(f.lon[k]),
                    lat=float(f.lat[k]),
                    gps_alt_m=None,
                    rel_alt_m=float(f.alt_rel_m[k]),
                    abs_alt_m=None,
                    pitch_deg=-90.0,
                    roll_deg=0.0,
                    yaw_deg=float(f.heading_deg[k]),
                    flight_yaw_deg=float(f.heading_deg[k]),
                    time=t0 + timedelta(seconds=offset + float(f.time_s[k]) + 1e-6 * k),  # in the order taken
                    exposure_s=None,
                    focal_mm=None,
                    make="",
                    model="",
                    attitude_from="gimbal",
                )
            )
        offset += (float(f.time_s[-1]) if len(f) else 0.0) + 600.0  # the next battery
    return out


def camera_held(plan: FlightPlan, file_speed_ms: float | None = None) -> Air:
    """The air of ``plan`` as its missions meet it (:func:`air_of`; in calm air each leg at
    its commanded speed), with a camera that takes no photo sooner than the trigger interval
    after the last, whoever asks for it: the trigger's and the one-off photos alike."""
    air = air_of(plan, file_speed_ms)
    epoch = float(plan.setup.epoch_s)
    if air is None:
        speed = float(file_speed_ms or plan.speed_ms)
        return Air(lambda track: np.full(np.shape(track), speed), None, epoch, one_offs_held=True)
    return replace(air, min_interval_s=epoch, one_offs_held=True)


#: Two photos this close (m) are one photo taken twice: holding the camera to its interval
#: drops one of them and changes nothing the other does not see.
SAME_PLACE_M = 0.05
#: The mean Earth radius (m; IUGG), for centimetres between two photos.
EARTH_R = 6_371_008.8


def as_flown(plan: FlightPlan, files: Sequence[Path], label: str, position_error_m: float | None = None) -> AsFlown:
    """The promise kept by the photos that ``files`` (one format's, every flight of ``plan``)
    take, each footprint shrunk by the position error (the plan's, unless given); and again
    with the camera held to the trigger interval for every photo (:func:`camera_held`), where
    that drops a photo not taken twice at its place."""
    e = plan.settings.position_error_m if position_error_m is None else position_error_m
    ground = _ground(plan)
    flown = [fly_file(p, ground, air_for=lambda v: air_of(plan, v)) for p in files]
    hooks.checkpoint("the missions as flown", counts=False)
    notes = tuple(dict.fromkeys(n for f in flown for n in f.notes))
    promised, photos = _promise_on(plan, flown, float(e or 0.0))
    if not photos:
        return AsFlown(label, len(files), 0, 0.0, float(e or 0.0), notes + ("the missions take no photo",))
    held = [fly_file(p, ground, air_for=lambda v: camera_held(plan, v)) for p in files]
    out = AsFlown(label, len(files), photos, promised, float(e or 0.0), notes, interval_s=float(plan.setup.epoch_s))
    if not _drops_a_place(flown, held):
        return out
    held_promised, held_photos = _promise_on(plan, held, float(e or 0.0))
    return replace(out, held_photos=held_photos, held_promised=held_promised)


def _drops_a_place(flown: Sequence[Flown], held: Sequence[Flown]) -> bool:
    """Whether the photos ``held`` take leave out one of ``flown``'s places: a photo of a
    flight farther than :data:`SAME_PLACE_M` from every photo ``held`` takes on it (holding
    the one-off photos may keep another of the trigger's, so the two need not share their
    photos, nor their count)."""
    import shapely

    for f, h in zip(flown, held):
        if not len(f):
            continue
        if not len(h):
            return True
        # metres on a plane tangent at the flight's mean latitude: ample for centimetres
        lat0 = math.radians(float(np.mean(f.lat)))
        kx = EARTH_R * math.cos(lat0)
        mine = shapely.points(np.radians(f.lon) * kx, np.radians(f.lat) * EARTH_R)
        kept = shapely.points(np.radians(h.lon) * kx, np.radians(h.lat) * EARTH_R)
        _, d = shapely.STRtree(kept).query_nearest(mine, return_distance=True, all_matches=False)
        if len(d) < len(f) or bool((d > SAME_PLACE_M).any()):
            return True
    return False


def _promise_on(plan: FlightPlan, flown: Sequence[Flown], slack_m: float) -> tuple[float, int]:
    """The share of the area that keeps the promise on the photos ``flown`` take, and how many
    they are."""
    from ..check import check_photos

    mount = _mount_deg(plan)
    if mount:  # the camera's yaw as its photos record it: turned on the airframe as mounted
        flown = [replace(f, heading_deg=(f.heading_deg + mount) % 360.0) for f in flown]
    photos = _photos(flown)
    hooks.checkpoint("the missions as flown", counts=False)
    if not photos:
        return 0.0, 0
    # the plan's own heights are not "too high": over a DEM a strip flies one altitude, higher
    # above the valleys than the target
    planned = max(float(plan.height_m), float(np.max(plan.stations.height_agl_m)))
    with hooks.part_of("the missions as flown"):
        r = check_photos(
            photos,
            plan.area,
            plan.setup,
            planned,
            dem=plan.settings.dem,
            home_ground_m=plan.home_ground_m,
            crosshatch=plan.settings.crosshatch,
            slack_m=slack_m,
            strips=_strips(plan, photos),
            cell_m=_cell(plan),
        )
    hooks.checkpoint("the missions as flown", counts=False)
    return float(r.promised), len(photos)


def _mount_deg(plan: FlightPlan) -> float:
    """How far a fixed wing's camera is turned from a drone camera's on its airframe: a
    quarter turn where the plan lays the long side along the strip (a drone's camera has its
    image width across the aircraft, and the photo check reads a photo's yaw so; a fixed
    wing cannot turn to its track, so its camera is mounted turned instead)."""
    from ..choices import Airframe, LongSide

    fixed = plan.settings.airframe == Airframe.FIXED_WING
    return 90.0 if fixed and plan.setup.long_side == LongSide.ALONG else 0.0


def as_flown_by_format(plan: FlightPlan, files: Sequence[Path]) -> list[AsFlown]:
    """:func:`as_flown` for each mission format among ``files`` (the other files left out)."""
    out = []
    for end, label in TARGET_OF.items():
        mine = sorted(Path(f) for f in files if str(f).endswith(end) and not str(f).endswith("_fence.waypoints"))
        if not mine:
            continue
        if end == ".plan":
            import json

            fw = json.loads(mine[0].read_text(encoding="utf-8"))["mission"].get("firmwareType")
            label = f"{label} ({'ArduPilot' if fw == 3 else 'PX4'})"
        out.append(as_flown(plan, mine, label))
    return out


#: the most cells the count rasters an area into (as the planner's count does)
MAX_CELLS = 4_000_000


def _cell(plan: FlightPlan) -> float:
    """The count's cell (m): an eighth of the base or spacing, coarser where the area would
    take more than MAX_CELLS (a 100 km² plan is counted in seconds, not minutes)."""
    import math

    g = plan.figures
    return max(min(float(g.base_m), float(g.line_spacing_m)) / 8.0, math.sqrt(plan.area.area_m2 / MAX_CELLS))


def _strips(plan: FlightPlan, photos: Sequence[Photo]) -> dict[str, int]:
    """Each photo's strip: its nearest station's (a strip is the plan's notion: a corridor's
    offset line through its bends is one). Where a photo is taken is the file's, not this."""
    import shapely

    st = plan.stations
    x, y = plan.area.xy([p.lon for p in photos], [p.lat for p in photos])
    tree = shapely.STRtree(shapely.points(st.x, st.y))
    nearest = tree.nearest(shapely.points(np.asarray(x), np.asarray(y)))
    return {p.path: int(st.strip[i]) for p, i in zip(photos, nearest)}


def _ground(plan: FlightPlan) -> Ground | None:
    """The DEM's ground under a point, for a terrain-frame mission (None without a DEM)."""
    dem = plan.settings.dem
    if dem is None or plan.home_ground_m is None:
        return None
    area = plan.area

    def ground(lon: float, lat: float) -> float:
        x, y = area.xy([lon], [lat])
        return float(np.asarray(dem.sample_checked(np.asarray(x), np.asarray(y), area.utm_epsg, "mission"))[0])

    return ground
