"""DJI WPML waypoint KMZ for DJI Pilot 2: ``wpmz/template.kml`` and ``wpmz/waylines.wpml``.

Shaped as DJI's own sample files (the Payload-SDK waypoint v3 sample and the Mobile SDK V5
sample; copies in ``tests/data/dji_wpml``) and DJI's WPML reference (Cloud API, "DJI WPML"):

- ``missionConfig`` names the aircraft and payload by DJI's enums, from the camera
  database (``dji_payload``, ``dji_aircraft``) and ``--drone``; the take-off reference point
  carries the home's ground elevation (the DEM's, or ``--home-alt``) and is left out when
  it is not known.
- the template's Folder holds the global settings (height, speed, heading, turn mode,
  nadir gimbal) and one Placemark a waypoint with ``height``/``ellipsoidHeight`` and the
  ``useGlobal*`` switches; ``waylines.wpml`` holds the executable wayline with its
  ``distance`` and ``duration``.
- a waypoint at each photo segment's start and end (and the terrain-following ones
  between); at the start an action group photographs at equal distances (the base,
  ``multipleDistance``) until the segment's end; the first waypoint turns the gimbal to
  nadir.

Heights are relative to the take-off point (``relativeToStartPoint``; DJI's samples write
``ellipsoidHeight`` equal to ``height`` in that mode). Written with ElementTree, never by
string formatting.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable
from typing import TYPE_CHECKING

from ..camera import DJI_AIRCRAFT
from ..errors import InputError
from .common import (
    DJI_MAX_SPEED_MS,
    DJI_STYLE,
    NADIR_GIMBAL,
    Do,
    Item,
    MissionOptions,
    Waypoint,
    WpKind,
    home_amsl,
    mission_items,
    mission_speed,
    photo_spans,
    waypoint_speeds,
    write_wpmz,
    yaw_is_track,
)

if TYPE_CHECKING:
    from ..model import FlightPlan

KML_NS = "http://www.opengis.net/kml/2.2"
WPML_NS = "http://www.dji.com/wpmz/1.0.2"
TURN_MODE = "toPointAndStopWithDiscontinuityCurvature"  # stop at each waypoint: square turns, as planned

#: each run of photos by its first waypoint's number: (its last waypoint's, its trigger distance)
_Spans = dict[int, tuple[int, float]]
#: the aircraft's and the payload's enums (:func:`aircraft`)
_Enums = tuple[int, int, int, int]


def aircraft(plan: FlightPlan, drone: str | None) -> _Enums:
    """(droneEnumValue, droneSubEnumValue, payloadEnumValue, payloadSubEnumValue) for the
    plan's camera on ``drone``; a clear error where DJI Pilot 2 cannot fly it."""
    cam = plan.setup.camera
    if cam.dji_payload is None:
        names = ", ".join(v[0].removeprefix("DJI ") for v in DJI_AIRCRAFT.values())
        gs_rtk = "; the Phantom 4 RTK flies DJI GS RTK missions, not WPML" if "Phantom 4" in cam.name else ""
        raise InputError(
            f"DJI WPML needs a camera DJI Pilot 2 flies ({names}); the {cam.name} is not one{gs_rtk}: "
            "write the qgc, wpl or litchi format instead"
        )
    if drone is None:
        if len(cam.dji_aircraft) > 1:
            raise InputError(
                f"the {cam.name} flies on {' and '.join(DJI_AIRCRAFT[c][0] for c in cam.dji_aircraft)}: "
                f"give ⟦drone⟧ {' or ⟦drone⟧ '.join(cam.dji_aircraft)}"
            )
        drone = cam.dji_aircraft[0]
    if drone not in DJI_AIRCRAFT:
        raise InputError(f"unknown DJI aircraft {drone!r}: choose from {', '.join(DJI_AIRCRAFT)}")
    if drone not in cam.dji_aircraft:
        raise InputError(
            f"the {DJI_AIRCRAFT[drone][0]} does not carry the {cam.name}; it flies on "
            f"{', '.join(DJI_AIRCRAFT[c][0] for c in cam.dji_aircraft)} (⟦drone⟧ "
            f"{' or '.join(cam.dji_aircraft)})"
        )
    _, d, dsub = DJI_AIRCRAFT[drone]
    return d, dsub, cam.dji_payload[0], cam.dji_payload[1]


def unavailable(plan: FlightPlan, drone: str | None = None) -> str | None:
    """Why this plan can have no WPML mission (the camera or aircraft), or None when it can."""
    try:
        aircraft(plan, drone)
    except InputError as exc:
        return exc.message  # said in the words of the shell that shows it
    return None


def _w(parent: ET.Element, tag: str, text: str | float | None = None) -> ET.Element:
    el = ET.SubElement(parent, f"{{{WPML_NS}}}{tag}")
    if text is not None:
        el.text = _num(text) if not isinstance(text, str) else text
    return el


def _num(v: float) -> str:
    if isinstance(v, int):
        return str(v)
    return f"{v:.6f}".rstrip("0").rstrip(".") or "0"


def _mission_config(parent: ET.Element, plan: FlightPlan, enums: _Enums, home_alt: float | None) -> None:
    cfg = _w(parent, "missionConfig")
    _w(cfg, "flyToWaylineMode", "safely")
    _w(cfg, "finishAction", "goHome")
    _w(cfg, "exitOnRCLost", "executeLostAction")
    _w(cfg, "executeRCLostAction", "goBack")
    _w(cfg, "takeOffSecurityHeight", round(max(1.2, min(1500.0, plan.height_m)), 1))
    _w(cfg, "globalTransitionalSpeed", _speed(plan))
    _w(cfg, "globalRTHHeight", round(max(2.0, min(1500.0, plan.height_m)), 1))
    if home_alt is not None:
        lon, lat = plan.home_lonlat
        _w(cfg, "takeOffRefPoint", f"{lat:.8f},{lon:.8f},{home_alt:.2f}")
        _w(cfg, "takeOffRefPointAGLHeight", 0)
    drone = _w(cfg, "droneInfo")
    _w(drone, "droneEnumValue", enums[0])
    _w(drone, "droneSubEnumValue", enums[1])
    payload = _w(cfg, "payloadInfo")
    _w(payload, "payloadEnumValue", enums[2])
    _w(payload, "payloadSubEnumValue", enums[3])
    _w(payload, "payloadPositionIndex", 0)


def _heading_param(parent: ET.Element, tag: str, mode: str, angle: float = 0.0, enable: bool = False) -> None:
    h = _w(parent, tag)
    _w(h, "waypointHeadingMode", mode)
    _w(h, "waypointHeadingAngle", round(angle, 1))
    _w(h, "waypointPoiPoint", "0.000000,0.000000,0.000000")
    if tag == "waypointHeadingParam":
        _w(h, "waypointHeadingAngleEnable", int(enable))
    _w(h, "waypointHeadingPoiIndex", 0)


def _point(parent: ET.Element, wp: Waypoint) -> ET.Element:
    pm = ET.SubElement(parent, f"{{{KML_NS}}}Placemark")
    pt = ET.SubElement(pm, f"{{{KML_NS}}}Point")
    ET.SubElement(pt, f"{{{KML_NS}}}coordinates").text = f"{wp.lon:.8f},{wp.lat:.8f}"
    return pm


def _actions(pm: ET.Element, spans: _Spans, i: int, group: int, kind: WpKind) -> int:
    """The waypoint's action groups (nadir gimbal at the first, equal-distance photos from
    each segment's start to its end, one photo on reaching its end or a run of one station);
    returns the next free group id."""
    if i == 0:
        g = _group(pm, group, 0, 0, "reachPoint")
        a = _action(g, 0, "gimbalRotate")
        for k, v in NADIR_GIMBAL:
            _w(a, k, v)
        group += 1
    if i in spans:
        end, dist = spans[i]
        g = _group(pm, group, i, end, "multipleDistance", dist)
        a = _action(g, 0, "takePhoto")
        _w(a, "payloadPositionIndex", 0)
        _w(a, "useGlobalPayloadLensIndex", 0)
        group += 1
    if kind in (WpKind.END, WpKind.SHOT):
        g = _group(pm, group, i, i, "reachPoint")
        a = _action(g, 0, "takePhoto")
        _w(a, "payloadPositionIndex", 0)
        _w(a, "useGlobalPayloadLensIndex", 0)
        group += 1
    return group


def _group(pm: ET.Element, gid: int, start: int, end: int, trigger: str, param: float | None = None) -> ET.Element:
    g = _w(pm, "actionGroup")
    _w(g, "actionGroupId", gid)
    _w(g, "actionGroupStartIndex", start)
    _w(g, "actionGroupEndIndex", end)
    _w(g, "actionGroupMode", "sequence")
    t = _w(g, "actionTrigger")
    _w(t, "actionTriggerType", trigger)
    if param is not None:
        _w(t, "actionTriggerParam", param)
    return g


def _action(group: ET.Element, aid: int, func: str) -> ET.Element:
    a = _w(group, "action")
    _w(a, "actionId", aid)
    _w(a, "actionActuatorFunc", func)
    return _w(a, "actionActuatorFuncParam")


def _template_folder(doc: ET.Element, plan: FlightPlan, wps: list[Waypoint], spans: _Spans) -> None:
    folder = ET.SubElement(doc, f"{{{KML_NS}}}Folder")
    _w(folder, "templateType", "waypoint")
    _w(folder, "templateId", 0)
    cs = _w(folder, "waylineCoordinateSysParam")
    _w(cs, "coordinateMode", "WGS84")
    _w(cs, "heightMode", "relativeToStartPoint")
    _w(cs, "positioningType", "GPS")
    top = _speed(plan)
    _w(folder, "autoFlightSpeed", top)
    _w(folder, "globalHeight", round(plan.height_m, 2))
    _w(folder, "caliFlightEnable", 0)
    _w(folder, "gimbalPitchMode", "manual")
    _heading_param(folder, "globalWaypointHeadingParam", "followWayline")
    _w(folder, "globalWaypointTurnMode", TURN_MODE)
    _w(folder, "globalUseStraightLine", 1)
    track = yaw_is_track(plan)
    group = 0
    speeds = waypoint_speeds(wps, top)
    for i, wp in enumerate(wps):
        pm = _point(folder, wp)
        _w(pm, "index", i)
        h = round(wp.alt_rel_home_m, 2)
        _w(pm, "ellipsoidHeight", h)
        _w(pm, "height", h)
        _w(pm, "useGlobalHeight", int(math.isclose(h, round(plan.height_m, 2))))
        if speeds[i] < top:  # a slow stretch's
            _w(pm, "waypointSpeed", speeds[i])
        _w(pm, "useGlobalSpeed", int(speeds[i] >= top))
        _w(pm, "useGlobalHeadingParam", int(track))
        _w(pm, "useGlobalTurnParam", 1)
        _w(pm, "useStraightLine", 1)
        if not track:
            _heading_param(pm, "waypointHeadingParam", "smoothTransition", _signed(wp.yaw_deg), True)
        group = _actions(pm, spans, i, group, wp.kind)


def _waylines_folder(doc: ET.Element, plan: FlightPlan, wps: list[Waypoint], spans: _Spans) -> None:
    folder = ET.SubElement(doc, f"{{{KML_NS}}}Folder")
    _w(folder, "templateId", 0)
    _w(folder, "executeHeightMode", "relativeToStartPoint")
    _w(folder, "waylineId", 0)
    distance, duration = wayline_length(plan, wps)
    _w(folder, "distance", round(distance, 2))
    _w(folder, "duration", round(duration, 1))
    top = _speed(plan)
    _w(folder, "autoFlightSpeed", top)
    track = yaw_is_track(plan)
    group = 0
    speeds = waypoint_speeds(wps, top)
    for i, wp in enumerate(wps):
        pm = _point(folder, wp)
        _w(pm, "index", i)
        _w(pm, "executeHeight", round(wp.alt_rel_home_m, 2))
        _w(pm, "waypointSpeed", speeds[i])
        if track:
            _heading_param(pm, "waypointHeadingParam", "followWayline")
        else:
            _heading_param(pm, "waypointHeadingParam", "smoothTransition", _signed(wp.yaw_deg), True)
        turn = _w(pm, "waypointTurnParam")
        _w(turn, "waypointTurnMode", TURN_MODE)
        _w(turn, "waypointTurnDampingDist", 0)
        _w(pm, "useStraightLine", 1)
        group = _actions(pm, spans, i, group, wp.kind)


def _speed(plan: FlightPlan) -> float:
    return mission_speed(plan, plan.segments, DJI_STYLE)


def check_limits(plan: FlightPlan) -> None:
    """Refuses a plan DJI's waypoint missions cannot fly, before any file is written."""
    if plan.speed_ms > DJI_MAX_SPEED_MS + 1e-9:
        raise InputError(
            f"the plan flies {plan.speed_ms:.1f} m/s and DJI's waypoint missions fly at most {DJI_MAX_SPEED_MS:g} "
            f"m/s: give ⟦max_speed_ms⟧ {DJI_MAX_SPEED_MS:g}"
        )


def _signed(deg: float) -> float:
    """A heading as WPML counts it, -180..180 degrees from true north."""
    return (deg + 180.0) % 360.0 - 180.0


def wayline_length(plan: FlightPlan, wps: list[Waypoint]) -> tuple[float, float]:
    """The wayline's length (m, along the ellipsoid and through the height changes) and its
    duration (s): each leg at its speed, plus the plan's turn time at every stop-and-turn
    waypoint between the first and the last."""
    from pyproj import Geod

    if len(wps) < 2:
        return 0.0, 0.0
    lon = [w.lon for w in wps]
    lat = [w.lat for w in wps]
    _, _, d = Geod(ellps="WGS84").inv(lon[:-1], lat[:-1], lon[1:], lat[1:])
    dz = [b.alt_rel_home_m - a.alt_rel_home_m for a, b in zip(wps[:-1], wps[1:])]
    legs = [math.hypot(a, b) for a, b in zip(d, dz)]
    speeds = waypoint_speeds(wps, _speed(plan))
    turns = sum(1 for a, b in zip(wps[:-1], wps[1:]) if a.segment != b.segment)
    # each leg at the slower of its two waypoints' speeds (whichever the aircraft takes)
    duration = sum(m / min(u, v) for m, u, v in zip(legs, speeds[:-1], speeds[1:]))
    return float(sum(legs)), duration + turns * float(plan.settings.turn_s)


def _document(
    build_folder: Callable[[ET.Element, FlightPlan, list[Waypoint], _Spans], None],
    plan: FlightPlan,
    route: tuple[list[Waypoint], _Spans],
    enums: _Enums,
    home_alt: float | None,
    author: bool,
) -> bytes:
    ET.register_namespace("", KML_NS)
    ET.register_namespace("wpml", WPML_NS)
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = ET.SubElement(root, f"{{{KML_NS}}}Document")
    if author:
        _w(doc, "author", "flightplan_gis")
    _mission_config(doc, plan, enums, home_alt)
    build_folder(doc, plan, *route)
    ET.indent(root, space="  ")
    text: bytes = ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"
    return text


def documents(
    plan: FlightPlan, flight: int | None = None, mission: MissionOptions | None = None
) -> tuple[bytes, bytes]:
    """``template.kml`` and ``waylines.wpml`` of one flight, as UTF-8 bytes."""
    mission = mission or MissionOptions()
    enums = aircraft(plan, mission.drone)
    check_limits(plan)
    items = mission_items(plan, flight, DJI_STYLE)
    wps = [_wp(it) for it in items if it.do is Do.WAYPOINT]
    spans = {first: (last, dist) for first, last, dist in photo_spans(items)}  # photos from first to last
    home_alt = home_amsl(plan, mission)
    return (
        _document(_template_folder, plan, (wps, spans), enums, home_alt, author=True),
        _document(_waylines_folder, plan, (wps, spans), enums, home_alt, author=False),
    )


def write(
    plan: FlightPlan, path: str | os.PathLike[str], flight: int | None = None, mission: MissionOptions | None = None
) -> None:
    write_wpmz(path, *documents(plan, flight, mission))


def _wp(item: Item) -> Waypoint:
    """A waypoint item's waypoint (every WAYPOINT item carries one)."""
    assert item.wp is not None, item
    return item.wp
