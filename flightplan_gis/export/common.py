"""What the exports share: the waypoints of a flight and the altitude references."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, StrEnum

import numpy as np

from ..choices import AltFrame, Firmware, LongSide, TerrainMode


class WpKind(StrEnum):
    """What the camera does at a waypoint (a str, so ``wp.kind == "start"`` reads as before)."""

    LEAD = "lead"  # the run-in or run-out of a turnaround: camera off
    START = "start"  # a photo segment's first station: trigger on
    FOLLOW = "follow"  # a terrain-following waypoint inside a segment: the trigger stays on
    END = "end"  # a segment's last station: trigger off


@dataclass(frozen=True)
class Waypoint:
    lon: float
    lat: float
    alt_rel_home_m: float
    kind: WpKind
    strip: int
    heading_deg: float
    segment: int = 0  # index of the segment in the flight
    above_ground_m: float | None = None  # over the DEM's ground under the waypoint; None without a DEM
    yaw_deg: float = 0.0  # the aircraft's heading that lays the image as planned (see camera_yaw)


def flight_segments(plan, flight: int | None):
    return [s for s in plan.segments if flight is None or s.flight == flight]


def strip_waypoints(plan, flight: int | None) -> list[Waypoint]:
    """Per photo segment a waypoint at its first station (trigger on), the terrain-following
    waypoints between (trigger stays on), and its last station (trigger off), in flight order.

    Heights are relative to the home point; with no terrain model the ground is taken as
    flat at the home's elevation, so they equal the height above ground.
    """
    segs = flight_segments(plan, flight)
    pts = []  # (x, y, alt, kind, segment number, segment)
    for n, s in enumerate(segs):
        last = len(s.profile) - 1
        if s.lead_in is not None and s.lead_in != s.start:
            pts.append((*s.lead_in, s.profile[0][2], WpKind.LEAD, n, s))
        for k, (x, y, z) in enumerate(s.profile):
            pts.append((x, y, z, WpKind.START if k == 0 else WpKind.END if k == last else WpKind.FOLLOW, n, s))
        if s.lead_out is not None and s.lead_out != s.end:
            pts.append((*s.lead_out, s.profile[-1][2], WpKind.LEAD, n, s))
    if not pts:
        return []
    x, y = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    lon, lat = plan.area.lonlat(x, y)
    above = [None] * len(pts)
    dem = plan.settings.dem
    if dem is not None and plan.home_ground_m is not None:
        ground = dem.sample_checked(x, y, plan.area.utm_epsg, "waypoints")
        above = (np.array([p[2] for p in pts]) + plan.home_ground_m - ground).tolist()
    return [
        Waypoint(float(lo), float(la), float(z), kind, s.strip, s.heading_deg, n, ag, camera_yaw(plan, s.heading_deg))
        for (_, _, z, kind, n, s), lo, la, ag in zip(pts, lon, lat, above)
    ]


class Do(Enum):
    """What a mission item does, whatever the format that carries it."""

    TAKE_OFF = "take off"  # to the first waypoint's altitude, at home
    SPEED = "speed"  # value: m/s over the ground
    WAYPOINT = "waypoint"  # wp: where to fly
    YAW = "yaw"  # value: the heading to hold to the next waypoint (deg from true north)
    TRIGGER_ON = "trigger on"  # value: photos every this many metres
    TRIGGER_OFF = "trigger off"
    RETURN = "return"  # home, and land


@dataclass(frozen=True)
class Item:
    """One format-neutral mission item; the writers (.plan, WPL, Litchi, WPML) serialise them."""

    do: Do
    wp: Waypoint | None = None
    value: float = 0.0


def mission_items(plan, flight: int | None) -> list[Item]:
    """A flight's mission, once for every format: take-off, speed, then per photo segment its
    waypoints with the trigger on at the first (photos every segment's base) and off at the last, a
    yaw command where the aircraft must be turned to its track, and the return home."""
    wps = strip_waypoints(plan, flight)
    segs = flight_segments(plan, flight)
    items = [Item(Do.TAKE_OFF, wps[0]), Item(Do.SPEED, value=float(plan.speed_ms))]
    turned = not yaw_is_track(plan)
    for wp in wps:
        items.append(Item(Do.WAYPOINT, wp))
        if turned and wp.kind in ("lead", "start", "follow"):
            items.append(Item(Do.YAW, wp, wp.yaw_deg))
        if wp.kind == "start":
            items.append(Item(Do.TRIGGER_ON, wp, float(segs[wp.segment].trigger_distance_m)))  # the segment's base
        elif wp.kind == "end":
            items.append(Item(Do.TRIGGER_OFF, wp))
    items.append(Item(Do.RETURN))
    return items


def photo_spans(items: list[Item]) -> list[tuple[int, int, float]]:
    """(first, last) waypoint numbers (counted from 0 over the WAYPOINT items) of every run of
    photos, and its trigger distance."""
    spans, n, start = [], -1, None
    for it in items:
        if it.do is Do.WAYPOINT:
            n += 1
        elif it.do is Do.TRIGGER_ON:
            start = (n, it.value)
        elif it.do is Do.TRIGGER_OFF and start is not None:
            spans.append((start[0], n, start[1]))
            start = None
    return spans


def camera_yaw(plan, track_deg):
    """The aircraft heading (deg from true north, 0..360) that lays the image as planned, for
    one track or a numpy array of them.

    A drone's nadir camera has its image width (the sensor's long side) across the aircraft,
    so flying forward lays the long side across the strip (``across``, the ground stations'
    "landscape"). A plan with the long side ``along`` the strip (the thesis's) needs the
    aircraft turned 90 degrees to its track; its base and spacing are computed for that.
    """
    return (track_deg + (90.0 if plan.setup.long_side == LongSide.ALONG else 0.0)) % 360.0


def yaw_is_track(plan) -> bool:
    return plan.setup.long_side != LongSide.ALONG


def flight_line_xyz(plan, fl, segs, frame: str = "home") -> np.ndarray:
    """A flight's line in the area's UTM frame with a vertex at every waypoint (the
    terrain-following ones too), ``segs`` its photo runs in order. It starts and ends at home
    on the ground, so the climb and the descent are drawn, and no vertex repeats the one
    before it. Z in the altitude frame: above home, AMSL (the DEM's datum), or above the
    ground under each vertex (the DEM's, or flat ground at the home's level)."""
    path = [tuple(p) for p in fl.path]
    pts: list[tuple[float, float, float]] = [(*path[0], 0.0)]
    k, z = 1, segs[0].profile[0][2]
    for s in segs:
        i = next(j for j in range(k, len(path)) if path[j] == s.start)
        pts += [(*p, z) for p in path[k:i]]
        pts += [tuple(v) for v in s.profile]
        z = s.profile[-1][2]
        k = next(j for j in range(i, len(path)) if path[j] == s.end) + 1
    pts += [(*p, z) for p in path[k:-1]] + [(*path[-1], 0.0)]
    xyz = np.asarray(pts, dtype=float)
    keep = np.ones(len(xyz), dtype=bool)
    keep[1:] = np.any(np.diff(xyz, axis=0) != 0.0, axis=1)
    xyz = xyz[keep]
    if frame == AltFrame.AMSL:
        xyz[:, 2] += plan.home_ground_m
    elif frame == AltFrame.TERRAIN and plan.settings.dem is not None and plan.home_ground_m is not None:
        ground = plan.settings.dem.sample_checked(xyz[:, 0], xyz[:, 1], plan.area.utm_epsg, "flight line")
        xyz[:, 2] += plan.home_ground_m - ground
        xyz[[0, -1], 2] = 0.0  # take-off and landing on the ground
    return xyz


def ground_known(plan) -> bool:
    return plan.stations.ground_m is not None


@dataclass(frozen=True)
class MissionOptions:
    """What the mission files need beyond the plan: the DJI aircraft (a key of
    ``camera.DJI_AIRCRAFT``; None: the camera's only one), the MAVLink autopilot and the
    MAVLink missions' altitude frame (:class:`~flightplan_gis.choices.AltFrame`), the take-off
    point's elevation AMSL where no DEM gives it, and QGroundControl's editable survey."""

    drone: str | None = None
    firmware: str = "px4"
    home_alt_m: float | None = None
    qgc_survey: bool = False
    alt_frame: str = "home"


@dataclass(frozen=True)
class LayerOptions:
    """What the GIS files need beyond the plan: the GeoPackage's CRS (``utm`` or ``wgs84``),
    the KML's footprints (``auto``, ``all``, ``none`` or every Nth) and the GeoPackage's Z
    (None: AMSL over a DEM, else above home)."""

    crs: str = "utm"
    footprints: str = "auto"
    gpkg_frame: str | None = None


#: MAVLink autopilots: name -> QGroundControl's firmwareType (MAV_AUTOPILOT)
FIRMWARE = {Firmware.PX4.value: 12, Firmware.ARDUPILOT.value: 3}


def home_amsl(plan, mission: MissionOptions | None) -> float | None:
    """The take-off point's ground elevation AMSL: the DEM's, else the one given, else unknown."""
    if plan.home_ground_m is not None:
        return float(plan.home_ground_m)
    return mission.home_alt_m if mission is not None else None


#: Altitude frames for MAVLink missions: name -> (MAV_FRAME, QGroundControl AltitudeMode)
ALT_FRAMES = {AltFrame.HOME.value: (3, 1), AltFrame.AMSL.value: (0, 2), AltFrame.TERRAIN.value: (10, 4)}


def mission_altitude(plan, wp: Waypoint, frame: str) -> float:
    """A waypoint's altitude in a MAVLink frame: above home, above the DEM's datum, or above
    the terrain: over a DEM the waypoint's own height above the ground under it (a strip flown
    at one altitude is higher above a valley than above a ridge), on flat ground the height."""
    if frame == AltFrame.HOME:
        return wp.alt_rel_home_m
    if frame == AltFrame.AMSL:
        return wp.alt_rel_home_m + (plan.home_ground_m or 0.0)
    return float(wp.above_ground_m) if wp.above_ground_m is not None else float(plan.height_m)


def check_frame(plan, frame: str) -> None:
    from ..errors import InputError

    if frame not in ALT_FRAMES:
        raise InputError(f"altitude frame must be one of {', '.join(ALT_FRAMES)}, got {frame!r}")
    if frame == AltFrame.AMSL and not ground_known(plan):
        raise InputError("⟦alt_frame⟧ amsl needs the ground elevation: give ⟦dem⟧")


def terrain_frame_flies_the_plan(plan, how: str) -> None:
    """MAV_FRAME 10 (GLOBAL_TERRAIN_ALT), as ArduPilot flies it, holds the height above its
    terrain data between two waypoints, interpolated between theirs. A follow-mode plan's
    heights above the ground stay within the tolerance between its waypoints, and so are
    flown; a strip-mode plan flies one altitude a strip, which the frame meets only at the
    waypoints (over a ridge it climbs and descends with the ground): refused with the way
    out. A plan on level ground (no DEM) is flown at its height above the ground, its own
    assumption."""
    from ..errors import InputError

    if plan.settings.dem is not None and plan.settings.terrain == TerrainMode.STRIP:
        raise InputError(
            f"⟦alt_frame⟧ terrain ({how}) holds a height above the ground between the waypoints, where a "
            "strip-mode plan flies one altitude a strip: use ⟦alt_frame⟧ amsl (or home) for this plan, or plan "
            "it with ⟦terrain⟧ follow"
        )
