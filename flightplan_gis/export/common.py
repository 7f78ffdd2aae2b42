"""What the exports share: the waypoints of a flight and the altitude references."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import TYPE_CHECKING, overload

import numpy as np

from ..choices import Airframe, AltFrame, Firmware, LongSide, TerrainMode
from ..planning.transits import free_length

if TYPE_CHECKING:
    from shapely.geometry.base import BaseGeometry

    from ..model import Flight, FlightPlan, FlightSegment


class WpKind(StrEnum):
    """What the camera does at a waypoint (a str, so ``wp.kind == "start"`` reads as before)."""

    LEAD = "lead"  # the run-in or run-out of a turnaround, or a run's approach: camera off
    START = "start"  # a photo segment's first station: trigger on
    FOLLOW = "follow"  # inside a segment (terrain following, a joined run's slow-down): the trigger stays on
    END = "end"  # a segment's last station (or past it, by the overrun): trigger off, one last photo
    SHOT = "shot"  # a run of one station: one photo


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
    #: the speed over the ground on the leg to the next waypoint (m/s), where a slow stretch
    #: sets it (follow mode over steep ground); None: the mission's speed
    speed_ms: float | None = None


#: a waypoint as the exports lay it out, before it is one: (grid x, y, altitude above home,
#: kind, segment number, segment, speed on the leg from it or None)
_Point = tuple[float, float, float, WpKind, int, "FlightSegment", float | None]


@dataclass(frozen=True)
class Style:
    """How a target flies a mission, where the waypoints must allow for it (the guide's
    "Missions as flown" tables, docs/guide/missions.md, give the sources).

    ``approach_m``: each run's first station is approached this far along its line, camera
    off, so the aircraft reaches it on the line and facing along it (a MAVLink autopilot counts
    a waypoint reached up to its acceptance radius before it, and takes the first photo there).
    ``overrun_m``: the trigger is switched off (with one last photo) this far past the run's
    last station, so that a waypoint counted reached early still ends the run at or past its
    last station. ``trigger_rate_hz``: how often the distance trigger compares the distance
    flown; each photo may come up to one check late, and the next is measured from it, so the
    written distance is the base less what the aircraft flies between two checks (0: distances
    flown exactly). ``single_shots``: a run of one station is one waypoint with one photo (DJI
    and Litchi refuse two waypoints at one place)."""

    approach_m: float = 0.0
    overrun_m: float = 0.0
    trigger_rate_hz: float = 0.0
    single_shots: bool = False
    accept_m: float = 0.0  # the acceptance radius written into each waypoint (PX4's param 2); 0: none
    #: the shortest and longest leg between two waypoints the target takes (m, ground); 0: any
    min_leg_m: float = 0.0
    max_leg_m: float = 0.0
    #: a run that goes on along its line at another base or speed (dense line ends, the
    #: ground fit's narrowed stretches) is joined, not stopped and started: the trigger stays
    #: on, and one trigger distance (with a photo at once, where the count restarts) changes it
    #: where the new base begins (:func:`_join`). MAVLink's DO_SET_CAM_TRIGG_DIST does so.
    joins: bool = False
    #: the heading held to each next waypoint is a MAV_CMD_CONDITION_YAW after each waypoint
    #: (ArduPilot's way; PX4 takes each waypoint's yaw, param 4, and rejects a mission with a
    #: CONDITION_YAW in it: FeasibilityChecker's "unsupported command")
    condition_yaw: bool = False


#: MAVLink: PX4 counts a waypoint reached within its param 2 (else NAV_ACC_RAD, 10 m); ArduPilot's
#: Copter within WPNAV_RADIUS (2 m by default). The runs are approached along their line and
#: overrun by that radius. PX4's camera_trigger checks the distance every 50 ms (20 Hz);
#: ArduPilot's AP_Camera at 50 Hz.
ACCEPT_M = 2.0
APPROACH_M = 10.0
PX4_STYLE = Style(APPROACH_M, ACCEPT_M, 20.0, accept_m=ACCEPT_M, joins=True)
ARDUPILOT_STYLE = Style(APPROACH_M, ACCEPT_M, 50.0, accept_m=ACCEPT_M, joins=True, condition_yaw=True)
#: DJI WPML: the aircraft stops at each waypoint; the approach makes it arrive at a run facing along
#: it. Legs of 0.5 to 2000 m: DJI's Mobile SDK waypoint limits (DJIWaypointMission), the ones DJI
#: publishes (its WPML reference gives none).
DJI_STYLE = Style(APPROACH_M, single_shots=True, min_leg_m=0.5, max_leg_m=2000.0)
#: Litchi: stops at each waypoint and turns to each waypoint's heading on the way (Custom heading);
#: legs of 0.6 to 1999 m (Litchi's "DJI SDK limits", forum.flylitchi.com/t/903)
LITCHI_STYLE = Style(single_shots=True, min_leg_m=0.6, max_leg_m=1999.0)
#: DJI's waypoint missions (and Litchi's, flown by DJI's SDK) fly at most this fast (m/s)
DJI_MAX_SPEED_MS = 15.0
#: The most mission items an autopilot stores, home included: PX4 on its flight controllers
#: (NUM_MISSIONS_SUPPORTED, src/modules/navigator/navigation.h); ArduPilot's Copter on a board
#: with 16 KB of storage ((bytes - 4) / 15 per item over its StorageManager mission areas; 1306 on
#: boards with 32 KB or more, and up to 4368 with BRD_SD_MISSION on a microSD card).
MAX_ITEMS = {Firmware.PX4.value: 500, Firmware.ARDUPILOT.value: 650}


def check_items(plan: FlightPlan, firmware: str, style: Style) -> None:
    """Refuses a plan a flight of which has more mission items than the autopilot stores."""
    from ..errors import InputError

    limit = MAX_ITEMS[firmware]
    for f in plan.flights:
        n = len(mission_items(plan, f.number, style)) + 1  # and the home, item 0
        if n > limit:
            name = "PX4" if firmware == Firmware.PX4 else "ArduPilot (a board with 16 KB of storage)"
            drawn = plan.settings.dense_ends and len(plan.segments) > len({(s.flight, s.line) for s in plan.segments})
            raise InputError(
                f"flight {f.number}'s mission has {n} items, more than the {limit} {name} stores: give a shorter "
                "⟦endurance_min⟧ to split the plan into more, shorter flights"
                + (
                    ", or plan with ⟦dense_ends⟧ off (its lines' end stretches take a speed and a trigger "
                    "distance each)"
                    if drawn
                    else ""
                )
            )


def flight_segments(plan: FlightPlan, flight: int | None) -> list[FlightSegment]:
    return [s for s in plan.segments if flight is None or s.flight == flight]


def _crosses(a: tuple[float, float], b: tuple[float, float], no_fly: BaseGeometry | None) -> bool:
    """Whether the straight leg from a to b enters a no-fly zone."""
    if no_fly is None or no_fly.is_empty:
        return False
    import shapely

    crosses: bool = shapely.LineString([a, b]).intersection(no_fly).length > 1e-6
    return crosses


def _unit(s: FlightSegment, plan: FlightPlan) -> tuple[float, float]:
    """A segment's direction on the grid (a run of one station: its station's heading)."""
    dx, dy = s.end[0] - s.start[0], s.end[1] - s.start[1]
    n = float(np.hypot(dx, dy))
    if n > 1e-9:
        return dx / n, dy / n
    a = np.radians(float(plan.stations.grid_heading_deg[s.first]))
    return float(np.sin(a)), float(np.cos(a))


def _detours(
    plan: FlightPlan, segs: list[FlightSegment]
) -> tuple[dict[int, list[tuple[float, float]]], list[tuple[float, float]]]:
    """The route's transit vertices (around the no-fly zones) before each segment (by its
    number in ``segs``) and after the last, home left out: read off the flights' paths, where
    each segment's start and end are vertices."""
    before: dict[int, list[tuple[float, float]]] = {}
    after: list[tuple[float, float]] = []
    by_flight: dict[int, list[int]] = {}
    for n, s in enumerate(segs):
        by_flight.setdefault(s.flight, []).append(n)
    for fl in plan.flights:
        mine = by_flight.get(fl.number)
        if not mine:
            continue
        path = [(x, y) for x, y in fl.path]
        k = 1  # after home
        for n in mine:
            s = segs[n]
            i = next(j for j in range(k, len(path)) if path[j] == tuple(s.start))
            via = [p for p in path[k:i] if p not in (tuple(s.lead_in or ()), tuple(s.start))]
            out_before = segs[n - 1].lead_out
            if n != mine[0] and out_before is not None:
                via = [p for p in via if p != tuple(out_before)]
            before[n] = via
            k = next(j for j in range(i, len(path)) if path[j] == tuple(s.end)) + 1
        last = segs[mine[-1]]
        after = [p for p in path[k:-1] if p != tuple(last.lead_out or ())]
    return before, after


def _climb_limited(pts: list[_Point], speed: float, climb: float, k: float) -> list[_Point]:
    """The waypoints with every leg along a flight line (both ends on one line of one flight:
    the photo legs, the overruns, approaches and legs between the runs of a line) slowed where
    its own slope needs more than ``climb`` m/s at its speed: an approach at the next run's
    height, or an overrun on along the last leg's climb, can be steeper than the ground."""
    out = list(pts)
    for i in range(len(out) - 1):
        a, b = out[i], out[i + 1]
        if a[5].line != b[5].line or a[5].flight != b[5].flight:
            continue
        rise = abs(b[2] - a[2])
        if rise < 1e-3:
            continue
        need = _floor(climb * math.dist(a[:2], b[:2]) / k / rise, 0.01)
        if need < (speed if a[6] is None else a[6]):
            out[i] = (*a[:6], need)
    return out


def _approach_z(pts: list[_Point], s: FlightSegment, lead_in: tuple[float, float], same_line: bool) -> float:
    """A run's approach's altitude: its first station's, or between two runs of one line on
    the straight way up (or down) from the last run's end to it."""
    z = s.profile[0][2]
    if same_line and pts and pts[-1][3] == WpKind.END:
        px, py, pz = pts[-1][:3]
        span = math.dist((px, py), s.start)
        z = pz + (z - pz) * (math.dist((px, py), lead_in) / span if span > 1e-6 else 1.0)
    return z


def _speed_on(segs: list[FlightSegment], n: int) -> float | None:
    """The speed on from segment ``n``'s end: the next segment's way in, where it is on the
    same line of the same flight and slow (None: the mission's)."""
    nxt = segs[n + 1] if n + 1 < len(segs) else None
    if nxt is None or nxt.line != segs[n].line or nxt.flight != segs[n].flight:
        return None
    return nxt.speed_in


def _slower(a: float | None, b: float | None) -> float | None:
    """The slower of two leg speeds (None: the mission's)."""
    return b if a is None else a if b is None else min(a, b)


class Join(Enum):
    """How a run goes on into the next run of its line where the target joins them
    (``Style.joins``): the trigger stays on across, and one trigger distance, with its photo
    at once, switches to the next run's base."""

    #: the gap to the next run is its own base: switched at this run's last station, so the
    #: next photos fall a base on, on the next run's stations
    AT_END = "at end"
    #: the gap is no wider than this run's base: this run's trigger runs on through it, and
    #: the next run's first station switches (slowed down for it at this run's last station)
    THROUGH = "through"


def _join(
    plan: FlightPlan, segs: list[FlightSegment], n: int, before: dict[int, list[tuple[float, float]]], style: Style
) -> Join | None:
    """How segment ``n`` goes on into segment ``n + 1`` (None: stopped and started): joined
    where the target joins runs, both lie straight on one line of one flight at one height,
    nothing is flown between them, and the gap is the next run's base or no wider than this
    run's."""
    if not style.joins or n + 1 >= len(segs):
        return None
    s, t = segs[n], segs[n + 1]
    if t.line != s.line or t.flight != s.flight or before.get(n + 1) or s.first == s.last or t.first == t.last:
        return None
    if (s.lead_out is not None and s.lead_out != s.end) or (t.lead_in is not None and t.lead_in != t.start):
        return None
    if abs(s.profile[-1][2] - t.profile[0][2]) > 0.01 or abs(s.profile[-2][2] - s.profile[-1][2]) > 0.01:
        return None
    u, v = _unit(s, plan), _unit(t, plan)
    gx, gy = t.start[0] - s.end[0], t.start[1] - s.end[1]
    g = math.hypot(gx, gy)
    if g < 1e-6 or u[0] * v[0] + u[1] * v[1] < 1.0 - 1e-9 or abs(u[0] * gy - u[1] * gx) > 1e-6 * g + 1e-6:
        return None
    if gx * u[0] + gy * u[1] <= 0:
        return None
    g /= plan.area.scale_factor  # ground metres, as the bases
    tol = 1e-4 * g
    if abs(g - float(t.trigger_distance_m)) <= tol:
        return Join.AT_END
    if g <= float(s.trigger_distance_m) + tol:
        return Join.THROUGH
    return None


def _slows(plan: FlightPlan, s: FlightSegment, t: FlightSegment, style: Style) -> bool:
    """Whether run ``t``, joined on from ``s``, is flown slower than ``s``'s end."""
    if t.speed_in is not None:
        return True
    cs, ct = segment_cap(plan, s, style), segment_cap(plan, t, style)
    return ct is not None and (cs is None or ct < cs)


def _along_zone(plan: FlightPlan, no_fly: BaseGeometry | None) -> BaseGeometry | None:
    """What an approach along its line stops short of: the no-fly zones, and the ground beyond
    the transits' reach where the plan keeps them within it (the path's turns do; a run's
    approach, tens of metres before its first photo, must too; its overrun, a metre or two
    past the last, is the trigger's and stops short of the no-fly zones alone)."""
    wide = plan.settings.avoid_transits
    return no_fly if wide is None or wide.is_empty else wide


def _lead_in(
    plan: FlightPlan, segs: list[FlightSegment], n: int, pts: list[_Point], style: Style, no_fly: BaseGeometry | None
) -> tuple[float, float] | None:
    """Where segment ``n``'s run-in starts: its turnaround's, or an approach the target's
    ``approach_m`` along its line (shorter between two runs of a line, and kept out of the
    no-fly zones, as is the way to it); None: none."""
    s = segs[n]
    lead_in = s.lead_in if s.lead_in is not None and s.lead_in != s.start else None
    if style.approach_m <= 0 or (lead_in is not None and math.dist(lead_in, s.start) >= style.approach_m):
        return lead_in
    u = _unit(s, plan)
    a = style.approach_m
    if n > 0 and segs[n - 1].line == s.line and segs[n - 1].flight == s.flight:  # runs of one line
        a = min(a, 0.5 * math.dist(segs[n - 1].end, s.start))
    a = free_length(s.start, (-u[0], -u[1]), a, _along_zone(plan, no_fly))
    prev = pts[-1][:2] if pts else None
    while a > 0.05 and prev is not None and _crosses(prev, (s.start[0] - u[0] * a, s.start[1] - u[1] * a), no_fly):
        a *= 0.5  # the way to the approach would cut a zone: a shorter one
    return (s.start[0] - u[0] * a, s.start[1] - u[1] * a) if a > 0.05 else lead_in


def _run_end(
    plan: FlightPlan, segs: list[FlightSegment], n: int, join: Join | None, style: Style, no_fly: BaseGeometry | None
) -> list[_Point]:
    """The waypoint past segment ``n``'s last station by the target's overrun (reached at
    it): the trigger off there, or, joined on into the next run (``join``), that run's base
    switched on there (:attr:`Join.AT_END`), or its slow-down there (:attr:`Join.THROUGH`)."""
    s = segs[n]
    u = _unit(s, plan)
    last = len(s.profile) - 1
    o = style.overrun_m
    if s.lead_out is not None and s.lead_out != s.end:
        o = min(o, 0.5 * math.dist(s.end, s.lead_out))
    if n + 1 < len(segs) and segs[n + 1].line == s.line:
        o = min(o, 0.5 * math.dist(s.end, segs[n + 1].start))
    o = free_length(s.end, u, o, no_fly)
    x, y, z = s.profile[last]
    if last > 0 and o > 0:  # on along the last leg's climb, so the last station is flown at its height
        px, py, pz = s.profile[last - 1]
        run = math.dist((px, py), (x, y))
        z += (z - pz) / run * o if run > 1e-6 else 0.0
    past = (x + u[0] * o, y + u[1] * o, z)
    if join is Join.AT_END:  # the next run's base on from this last station
        t = segs[n + 1]
        return [(*past, WpKind.START, n + 1, t, t.speeds[0] if t.speeds else None)]
    if join is Join.THROUGH:  # the trigger on through the gap, slowed here for the next run
        t = segs[n + 1]
        if not _slows(plan, s, t, style):
            return []
        # this run's trigger distance is on over the gap: no faster there than this run's last
        # leg and its cap (a dense end's stretch flown into its line's next run is slower than
        # the gap's own speed, its trigger distance shorter)
        own = _slower(s.speeds[-1] if s.speeds else None, segment_cap(plan, s, style))
        return [(*past, WpKind.FOLLOW, n + 1, t, _slower(t.speed_in, own))]
    return [(*past, WpKind.END, n, s, _speed_on(segs, n))]


def strip_waypoints(plan: FlightPlan, flight: int | None, style: Style | None = None) -> list[Waypoint]:
    """Per photo segment a waypoint at its first station (trigger on), the terrain-following
    waypoints between (trigger stays on), and its last station (trigger off), in flight order;
    where the target needs them (``style``), an approach before the first and the last moved on
    by the overrun, both kept out of the no-fly zones.

    Heights are relative to the home point; with no terrain model the ground is taken as
    flat at the home's elevation, so they equal the height above ground.
    """
    style = style or Style()
    segs = flight_segments(plan, flight)
    no_fly = plan.settings.avoid
    routed = plan.settings.avoid_transits  # the transits' detours: round the zones, within reach
    before, after = _detours(plan, segs) if routed is not None and not routed.is_empty else ({}, [])
    joins = [_join(plan, segs, n, before, style) for n in range(len(segs))]
    pts: list[_Point] = []  # (x, y, alt, kind, segment number, segment, speed on the leg from it or None)
    for n, s in enumerate(segs):
        same_line = n > 0 and segs[n - 1].line == s.line and segs[n - 1].flight == s.flight
        joined = joins[n - 1] if n > 0 else None  # how the run before goes on into this one
        into = s.speed_in if same_line else None  # from the last run's end on this line
        # the approach at the slower of that and the run's first leg's speed
        first_speed = _slower(into, s.speeds[0] if s.speeds else None)
        pts += [(*p, s.profile[0][2], WpKind.LEAD, n, s, None) for p in before.get(n, ())]
        if joined is None:  # flown into on its line with the trigger on: no approach
            lead_in = _lead_in(plan, segs, n, pts, style, no_fly)
            if lead_in is not None:
                pts.append((*lead_in, _approach_z(pts, s, lead_in, same_line), WpKind.LEAD, n, s, first_speed))
        if style.single_shots and s.first == s.last:
            pts.append((*s.start, s.profile[0][2], WpKind.SHOT, n, s, None))
        else:
            for k, (x, y, z) in enumerate(s.profile[:-1]):
                if k == 0 and joined is Join.AT_END:
                    continue  # its base was switched on at the last run's end
                leg = s.speeds[k] if s.speeds else None
                pts.append((x, y, z, WpKind.START if k == 0 else WpKind.FOLLOW, n, s, leg))
            pts += _run_end(plan, segs, n, joins[n], style, no_fly)
        if s.lead_out is not None and s.lead_out != s.end:
            pts.append((*s.lead_out, s.profile[-1][2], WpKind.LEAD, n, s, None))
    if segs:
        pts += [(*p, segs[-1].profile[-1][2], WpKind.LEAD, len(segs) - 1, segs[-1], None) for p in after]
    if not pts:
        return []
    pts = _capped(plan, pts, style)
    pts = _fit_legs(pts, style, plan.area.scale_factor)
    if plan.settings.dem is not None and plan.settings.terrain == TerrainMode.FOLLOW:
        pts = _climb_limited(pts, float(plan.speed_ms), float(plan.settings.max_climb_ms), plan.area.scale_factor)
    return _waypoints(plan, pts)


def _capped(plan: FlightPlan, pts: list[_Point], style: Style) -> list[_Point]:
    """The points with the legs of each narrowed segment (its approach, its photo legs) no
    faster than its cap (:func:`segment_cap`)."""
    caps = {id(s): segment_cap(plan, s, style) for s in {id(p[5]): p[5] for p in pts}.values()}
    if not any(c is not None for c in caps.values()):
        return pts
    out: list[_Point] = []
    for i, (x, y, z, kind, n, s, v) in enumerate(pts):
        cap = caps[id(s)]
        # the approach: the point just before the segment's first station
        approach = kind == WpKind.LEAD and i + 1 < len(pts) and pts[i + 1][3] == WpKind.START and pts[i + 1][4] == n
        if cap is not None and (approach or kind in (WpKind.START, WpKind.FOLLOW)):
            v = cap if v is None else min(v, cap)
        out.append((x, y, z, kind, n, s, v))
    return out


def _waypoints(plan: FlightPlan, pts: list[_Point]) -> list[Waypoint]:
    """The points (grid x, y, altitude above home, kind, segment number, segment, leg speed)
    as waypoints, with their height above the DEM's ground where there is one."""
    x, y = np.array([p[0] for p in pts]), np.array([p[1] for p in pts])
    lon, lat = plan.area.lonlat(x, y)
    above = [None] * len(pts)
    dem = plan.settings.dem
    if dem is not None and plan.home_ground_m is not None:
        ground = dem.sample_checked(x, y, plan.area.utm_epsg, "waypoints")
        above = (np.array([p[2] for p in pts]) + plan.home_ground_m - ground).tolist()
    return [
        Waypoint(
            float(lo), float(la), float(z), kind, s.strip, s.heading_deg, n, ag, camera_yaw(plan, s.heading_deg), v
        )
        for (_, _, z, kind, n, s, v), lo, la, ag in zip(pts, lon, lat, above)
    ]


def _fit_legs(pts: list[_Point], style: Style, k: float) -> list[_Point]:
    """The waypoints with no leg shorter or longer than the target takes (``k``: the grid's
    scale factor): a camera-off waypoint too close to the one before is left out, and a long leg
    is cut into equal ones (inside a run by terrain-following waypoints, the trigger on)."""
    if style.min_leg_m > 0:
        kept = [pts[0]]
        for p in pts[1:]:
            if p[3] == WpKind.LEAD and math.dist(p[:2], kept[-1][:2]) < style.min_leg_m * k:
                continue
            if kept[-1][3] == WpKind.LEAD and math.dist(p[:2], kept[-1][:2]) < style.min_leg_m * k:
                kept[-1] = p
                continue
            kept.append(p)
        pts = kept
    if style.max_leg_m <= 0:
        return pts
    longest = 0.999 * style.max_leg_m * k
    out = [pts[0]]
    for p in pts[1:]:
        q = out[-1]
        d = math.dist(p[:2], q[:2])
        if d > longest:
            pieces = int(math.ceil(d / longest))
            inside = p[3] in (WpKind.FOLLOW, WpKind.END)  # a run's: the trigger stays on
            for j in range(1, pieces):
                f = j / pieces
                out.append(
                    (
                        q[0] + (p[0] - q[0]) * f,
                        q[1] + (p[1] - q[1]) * f,
                        q[2] + (p[2] - q[2]) * f,
                        WpKind.FOLLOW if inside else WpKind.LEAD,
                        p[4],
                        p[5],
                        q[6],  # on the leg from q: its speed
                    )
                )
        out.append(p)
    return out


class Do(Enum):
    """What a mission item does, whatever the format that carries it."""

    TAKE_OFF = "take off"  # to the first waypoint's altitude, at home
    SPEED = "speed"  # value: m/s over the ground
    WAYPOINT = "waypoint"  # wp: where to fly
    YAW = "yaw"  # value: the heading to hold to the next waypoint (deg from true north)
    TRIGGER_ON = "trigger on"  # value: photos every this many metres, the first at once
    TRIGGER_OFF = "trigger off"  # with one last photo
    PHOTO = "photo"  # one photo here
    RETURN = "return"  # home, and land


@dataclass(frozen=True)
class Item:
    """One format-neutral mission item; the writers (.plan, WPL, Litchi, WPML) serialise them."""

    do: Do
    wp: Waypoint | None = None
    value: float = 0.0


def _floor(v: float, step: float) -> float:
    """``v`` rounded down to a multiple of ``step`` (a written figure never above the plan's)."""
    return math.floor(round(v / step, 6)) * step


def mission_speed(plan: FlightPlan, segs: Sequence[FlightSegment], style: Style) -> float:
    """The speed written (m/s, rounded down to the cm/s): the plan's, or, where the trigger is
    checked at intervals, the speed at which a photo every trigger interval, each up to one
    check late, still comes within the narrowest base of the segments flown at it: base /
    (interval + check). A segment the ground fit narrowed is flown slower on its own
    (:func:`segment_cap`), not the whole flight."""
    v = float(plan.speed_ms)
    if style.trigger_rate_hz > 0 and segs:
        wide = [s for s in segs if not narrowed(plan, s)] or list(segs)
        b = min(float(s.trigger_distance_m) for s in wide)
        # a fixed wing's speed is its airspeed: downwind its ground speed is this much more
        tail = plan.fastest_ms - v
        v = min(v, b / (plan.setup.epoch_s + 1.0 / style.trigger_rate_hz) - tail)
    return round(_floor(v, 0.01), 2)


def narrowed(plan: FlightPlan, s: FlightSegment) -> bool:
    """Whether the ground fit narrowed the segment's base below the layout's."""
    return float(s.trigger_distance_m) < float(plan.figures.base_m) * (1.0 - 1e-9)


def segment_cap(plan: FlightPlan, s: FlightSegment, style: Style) -> float | None:
    """The most a narrowed segment is flown at where the trigger is checked at intervals (m/s,
    rounded down to the cm/s): a photo every trigger interval, each up to one check late,
    within its own base; None for a segment not narrowed or a trigger not checked so."""
    if style.trigger_rate_hz <= 0 or not narrowed(plan, s):
        return None
    tail = plan.fastest_ms - float(plan.speed_ms)
    v = float(s.trigger_distance_m) / (plan.setup.epoch_s + 1.0 / style.trigger_rate_hz) - tail
    return round(_floor(v, 0.01), 2)


#: MAV_CMD_DO_CHANGE_SPEED's speed types (MAVLink common.xml, SPEED_TYPE)
SPEED_TYPE_AIRSPEED, SPEED_TYPE_GROUNDSPEED = 0, 1


def speed_type(plan: FlightPlan) -> int:
    """The speed a mission's DO_CHANGE_SPEED sets: a multirotor's over the ground, a fixed
    wing's through the air."""
    return SPEED_TYPE_AIRSPEED if plan.settings.airframe == "fixed-wing" else SPEED_TYPE_GROUNDSPEED


def leg_speed(wp: Waypoint, speed: float) -> float:
    """The speed written for the leg from ``wp`` to the next (m/s, rounded down to the cm/s):
    its slow stretch's, else the mission's ``speed``."""
    if wp.speed_ms is None:
        return speed
    return round(min(speed, _floor(wp.speed_ms, 0.01)), 2)


def waypoint_speeds(wps: list[Waypoint], speed: float) -> list[float]:
    """The speed written at each waypoint of a format that carries one a waypoint (Litchi, DJI
    WPML, DJI Fly; m/s): the slower of the legs into and out of it (:func:`leg_speed`), so that
    a slow leg is flown slow whether the aircraft takes a waypoint's speed for the leg to it
    or the leg from it."""
    out = [leg_speed(wp, speed) for wp in wps]
    return [min(v, out[i - 1]) if i else v for i, v in enumerate(out)]


def trigger_distance(base: float, speed: float, style: Style) -> float:
    """The trigger distance written for a segment's base (m, rounded down to the millimetre):
    less what the aircraft flies between two checks of the trigger, so that no two photos are
    more than a base apart."""
    late = speed / style.trigger_rate_hz if style.trigger_rate_hz > 0 else 0.0
    return round(_floor(base - late, 0.001), 3)


def mission_items(plan: FlightPlan, flight: int | None, style: Style | None = None) -> list[Item]:
    """A flight's mission, once for every format: take-off, speed, then per photo segment its
    waypoints with the trigger on at the first (photos every segment's base, written so that
    none falls further apart) and off at the last with one last photo, a yaw command after every
    waypoint where the aircraft must be turned to its track (the heading of the leg that
    follows), and the return home."""
    style = style or Style()
    wps = strip_waypoints(plan, flight, style)
    segs = flight_segments(plan, flight)
    speed = mission_speed(plan, segs, style)
    items = [Item(Do.TAKE_OFF, wps[0]), Item(Do.SPEED, value=speed)]
    turned = style.condition_yaw and not yaw_is_track(plan)
    now = speed
    for i, wp in enumerate(wps):
        items.append(Item(Do.WAYPOINT, wp))
        if wp.kind == WpKind.START:
            seg = segs[wp.segment]
            cap = segment_cap(plan, seg, style)
            fastest = speed if cap is None else min(speed, cap)  # the late distance at its own speed
            items.append(Item(Do.TRIGGER_ON, wp, trigger_distance(float(seg.trigger_distance_m), fastest, style)))
        elif wp.kind == WpKind.END:
            items.append(Item(Do.TRIGGER_OFF, wp))
        elif wp.kind == WpKind.SHOT:
            items.append(Item(Do.PHOTO, wp))
        leg = leg_speed(wp, speed)
        if i + 1 < len(wps) and leg != now:  # the next leg's speed, before a yaw holds the commands
            items.append(Item(Do.SPEED, wp, leg))
            now = leg
        if turned and i + 1 < len(wps):  # after the camera: ArduPilot holds the commands after a yaw
            items.append(Item(Do.YAW, wp, wps[i + 1].yaw_deg))
    items.append(Item(Do.RETURN))
    return items


def parts_of(wps: list[Waypoint], most: int) -> list[tuple[int, int]]:
    """The waypoint ranges of a mission's parts: at most ``most`` waypoints each, cut between
    segments where they allow (Litchi's 99 a mission, DJI Fly's budget)."""
    out, i = [], 0
    while i < len(wps):
        j = min(len(wps), i + most)
        if j < len(wps):
            cuts = [k for k in range(i + 1, j + 1) if wps[k].segment != wps[k - 1].segment]
            if cuts:
                j = cuts[-1]
        out.append((i, j))
        i = j
    return out or [(0, 0)]


#: WPML's gimbalRotate to nadir: its parameters in the order DJI's samples write them
NADIR_GIMBAL = (
    ("gimbalRotateMode", "absoluteAngle"),
    ("gimbalPitchRotateEnable", 1),
    ("gimbalPitchRotateAngle", -90),
    ("gimbalRollRotateEnable", 0),
    ("gimbalRollRotateAngle", 0),
    ("gimbalYawRotateEnable", 0),
    ("gimbalYawRotateAngle", 0),
    ("gimbalRotateTimeEnable", 0),
    ("gimbalRotateTime", 0),
    ("payloadPositionIndex", 0),
)


def write_wpmz(path: str | os.PathLike[str], template: bytes, waylines: bytes) -> None:
    """A WPML KMZ: ``wpmz/template.kml`` and ``wpmz/waylines.wpml``, with fixed times (the
    same plan gives the same bytes)."""
    import zipfile

    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, data in (("wpmz/template.kml", template), ("wpmz/waylines.wpml", waylines)):
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, data)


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


@overload
def camera_yaw(plan: FlightPlan, track_deg: float) -> float: ...
@overload
def camera_yaw(plan: FlightPlan, track_deg: np.ndarray) -> np.ndarray: ...
def camera_yaw(plan: FlightPlan, track_deg: float | np.ndarray) -> float | np.ndarray:
    """The aircraft heading (deg from true north, 0..360) that lays the image as planned, for
    one track or a numpy array of them.

    A drone's nadir camera has its image width (the sensor's long side) across the aircraft,
    so flying forward lays the long side across the strip (``across``, the ground stations'
    "landscape"). A plan with the long side ``along`` the strip (the thesis's) needs the
    aircraft turned 90 degrees to its track; its base and spacing are computed for that.
    A fixed wing flies its track, its camera as mounted (the long side that plan gives).
    """
    return (track_deg + (0.0 if yaw_is_track(plan) else 90.0)) % 360.0


def yaw_is_track(plan: FlightPlan) -> bool:
    """Whether the aircraft's heading is its track: for a fixed wing always (it cannot turn
    off it), for a multirotor unless the long side is laid along the strip."""
    return plan.settings.airframe == Airframe.FIXED_WING or plan.setup.long_side != LongSide.ALONG


def flight_line_xyz(plan: FlightPlan, fl: Flight, segs: list[FlightSegment], frame: str = "home") -> np.ndarray:
    """A flight's line in the area's UTM frame with a vertex at every waypoint (the
    terrain-following ones too), ``segs`` its photo runs in order. It starts and ends at home
    on the ground, so the climb and the descent are drawn, and no vertex repeats the one
    before it. Z in the altitude frame: above home, AMSL (the DEM's datum), or above the
    ground under each vertex (the DEM's, or flat ground at the home's level)."""
    path = [(x, y) for x, y in fl.path]
    pts: list[tuple[float, float, float]] = [(*path[0], 0.0)]
    k, z = 1, segs[0].profile[0][2]
    for s in segs:
        i = next(j for j in range(k, len(path)) if path[j] == s.start)
        pts += [(*p, z) for p in path[k:i]]
        pts += [(vx, vy, vz) for vx, vy, vz in s.profile]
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


def ground_known(plan: FlightPlan) -> bool:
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


def home_amsl(plan: FlightPlan, mission: MissionOptions | None) -> float | None:
    """The take-off point's ground elevation AMSL: the DEM's, else the one given, else unknown."""
    if plan.home_ground_m is not None:
        return float(plan.home_ground_m)
    return mission.home_alt_m if mission is not None else None


#: Altitude frames for MAVLink missions: name -> (MAV_FRAME, QGroundControl AltitudeMode)
ALT_FRAMES = {AltFrame.HOME.value: (3, 1), AltFrame.AMSL.value: (0, 2), AltFrame.TERRAIN.value: (10, 4)}


def mission_altitude(plan: FlightPlan, wp: Waypoint, frame: str) -> float:
    """A waypoint's altitude in a MAVLink frame: above home, above the DEM's datum, or above
    the terrain: over a DEM the waypoint's own height above the ground under it (a strip flown
    at one altitude is higher above a valley than above a ridge), on flat ground the height."""
    if frame == AltFrame.HOME:
        return wp.alt_rel_home_m
    if frame == AltFrame.AMSL:
        return wp.alt_rel_home_m + (plan.home_ground_m or 0.0)
    return float(wp.above_ground_m) if wp.above_ground_m is not None else float(plan.height_m)


def check_frame(plan: FlightPlan, frame: str, option: str = "alt_frame") -> None:
    """``frame`` fits ``plan``; ``option``: the field that gave it (for the message)."""
    from ..errors import InputError

    if frame not in ALT_FRAMES:
        raise InputError(f"⟦{option}⟧ must be one of {', '.join(ALT_FRAMES)}, got {frame!r}")
    if frame == AltFrame.AMSL and not ground_known(plan):
        raise InputError(f"⟦{option}⟧ amsl needs the ground elevation: give ⟦dem⟧")


def terrain_frame_flies_the_plan(plan: FlightPlan, how: str) -> None:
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


def terrain_frame_warning(plan: FlightPlan) -> str | None:
    """What ArduPilot's terrain frame does to a plan over a DEM, when it takes the photos out
    of the plan's height tolerance: it holds the height above ArduPilot's own terrain grid,
    not above this DEM (:func:`heights_on_autopilot_terrain`); None within it, or without a
    DEM."""
    if plan.settings.dem is None:
        return None
    lo, hi, climb = heights_on_autopilot_terrain(plan)
    target, tol = float(plan.height_m), float(plan.settings.terrain_tolerance_m)
    limit = float(plan.settings.max_climb_ms)
    out_of_tolerance = not (target - tol - 0.05 <= lo and hi <= target + tol + 0.05)
    if not out_of_tolerance and climb <= limit + 0.005:
        return None
    from ..flown.terrain_grid import TERRAIN_SPACING_M

    steep = ""
    if climb > limit:
        steep = f"; its climbs need up to {climb:.2f} m/s against the {limit:g} m/s the plan allows"
    return (
        f"ArduPilot's terrain frame (⟦alt_frame⟧ terrain) holds the height above its own terrain grid (points "
        f"{TERRAIN_SPACING_M:g} m apart, TERRAIN_SPACING, bilinear between them), not above this DEM: modelled on "
        f"this DEM, the photos are taken {lo:.1f} to {hi:.1f} m above the ground for {target:g} ± {tol:g} m{steep}; "
        "⟦alt_frame⟧ amsl flies this DEM's altitudes"
    )


def heights_on_autopilot_terrain(plan: FlightPlan) -> tuple[float, float, float]:
    """The lowest and highest height above this DEM's ground at which the stations are
    photographed when a terrain-frame mission is flown over ArduPilot's terrain grid
    (:mod:`..flown.terrain_grid`, sampled on this DEM): each station's own height above the
    ground, plus how much more the grid rises from home there than the DEM does; and the
    fastest climb or descent (m/s) holding that height from station to station of a strip
    takes at the speed flown there (the faster of the two stations')."""
    from ..flown.terrain_grid import AutopilotTerrain

    dem, area = plan.settings.dem, plan.area
    assert dem is not None  # the plan is over a DEM

    def ground(lon: float, lat: float) -> float:
        x, y = area.xy([lon], [lat])
        return float(np.asarray(dem.sample(np.asarray(x), np.asarray(y), area.utm_epsg))[0])

    grid = AutopilotTerrain(ground)
    hlon, hlat = plan.home_lonlat
    st = plan.stations
    rise_grid = grid.many(st.lon, st.lat) - grid(hlon, hlat)
    rise_dem = np.asarray(dem.sample(st.x, st.y, area.utm_epsg), dtype=float) - ground(hlon, hlat)
    flown = np.asarray(st.height_agl_m, dtype=float) + rise_grid - rise_dem
    # the altitude flown: the height above the grid plus the grid's rise; from station to
    # station of one strip, at the plan's speed
    alt = np.asarray(st.height_agl_m, dtype=float) + rise_grid
    same = (np.diff(st.strip) == 0) & (np.diff(st.flight) == 0)
    run = np.hypot(np.diff(st.x), np.diff(st.y))
    v = plan.station_speed_ms()
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = np.abs(np.diff(alt)) / run * np.maximum(v[:-1], v[1:])
    rate = rate[same & (run > 0) & np.isfinite(rate)]
    climb = float(rate.max()) if rate.size else 0.0
    flown = flown[np.isfinite(flown)]
    if not flown.size:
        return float(plan.height_m), float(plan.height_m), climb
    return float(flown.min()), float(flown.max()), climb
