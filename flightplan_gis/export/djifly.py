"""DJI Fly waypoint missions (``NAME_djifly.kmz``) for the consumer DJI aircraft that the
DJI Fly app flies on the DJI RC 2 and RC-N2/N3: the Mini 4 Pro, Mini 5 Pro, Air 3 and Air 3S.

What DJI Fly loads, as far as it is known (the guide's "DJI Fly" section, docs/guide/missions.md, gives the evidence
and what is assumed):

- DJI Fly runs only ``reachPoint`` actions: a photo at a waypoint. Photos at equal distances
  or times (``multipleDistance``, ``multipleTiming``) are not taken from the file. So every
  camera station is a waypoint with a ``takePhoto`` action, and the aircraft stops at each
  (``toPointAndStopWithDiscontinuityCurvature``, straight legs: ``useStraightLine`` 1; the
  curved turns of DJI Fly's own files wobble between photos).
- A run is approached along its line from a camera-off waypoint 10 m before it, which also
  turns the gimbal to nadir (``gimbalRotate`` -90) before the first photo of the file.
- The files are shaped as DJI Fly's own: ``wpmz/template.kml`` (the mission's settings, author
  ``fly``) and ``wpmz/waylines.wpml`` (the wayline), the namespace
  ``http://www.uav.com/wpmz/1.0.2``, the aircraft's ``droneEnumValue``/``droneSubEnumValue``
  and no payload block; heights above the take-off point.
- At most :data:`MAX_WAYPOINTS` waypoints a file: the RC 2 freezes or crashes on missions of a
  few hundred waypoints, and DJI Fly crashed loading more than 99 (YMapper #8). A battery's
  flight with more is cut into parts of whole runs (``_p1``, ``_p2``), each a mission from the
  take-off point and back.
- Speeds above 12 m/s are reset by the RC 2 to 2.5 m/s (hotosm/drone-tm): at most
  :data:`MAX_SPEED_MS` is written.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from typing import TYPE_CHECKING

from ..errors import InputError
from .common import (
    DJI_STYLE,
    NADIR_GIMBAL,
    Waypoint,
    WpKind,
    camera_yaw,
    parts_of,
    strip_waypoints,
    waypoint_speeds,
    write_wpmz,
    yaw_is_track,
)

if TYPE_CHECKING:
    from ..model import FlightPlan

KML_NS = "http://www.opengis.net/kml/2.2"
NS = "http://www.uav.com/wpmz/1.0.2"  # the namespace of the missions DJI Fly writes itself
MAX_WAYPOINTS = 99
MAX_SPEED_MS = 12.0
TURN_MODE = "toPointAndStopWithDiscontinuityCurvature"
#: the files' times (epoch ms), fixed so the same plan gives the same bytes: 2020-01-01
FILE_TIME_MS = 1577836800000


def unavailable(plan: FlightPlan) -> str | None:
    """Why this plan can have no DJI Fly mission (its camera), or None when it can."""
    cam = plan.setup.camera
    if cam.dji_fly is None:
        return (
            f"DJI Fly missions are for the cameras of its aircraft (DJI Mini 4 Pro, Mini 5 Pro, Air 3, Air 3S); "
            f"the {cam.name} is not one: write the qgc, wpl, litchi or wpml format instead"
        )
    return None


def check(plan: FlightPlan) -> None:
    """Refuses a plan DJI Fly cannot fly, before any file is written."""
    why = unavailable(plan)
    if why:
        raise InputError(why)


def waypoints(plan: FlightPlan, flight: int | None) -> list[Waypoint]:
    """A flight's waypoints as DJI Fly flies them: the route's camera-off waypoints (the
    approaches, the ways around the no-fly zones) and a waypoint at every camera station."""
    st = plan.stations
    segs = [s for s in plan.segments if flight is None or s.flight == flight]
    out: list[Waypoint] = []
    for wp in strip_waypoints(plan, flight, DJI_STYLE):
        if wp.kind == WpKind.LEAD:
            out.append(wp)
        elif wp.kind in (WpKind.START, WpKind.SHOT):  # the run: its stations, one photo each
            s = segs[wp.segment]
            agl = st.height_agl_m[s.first : s.last + 1] if st.ground_m is not None else [None] * (s.last - s.first + 1)
            for i, ag in zip(range(s.first, s.last + 1), agl):
                out.append(
                    Waypoint(
                        float(st.lon[i]),
                        float(st.lat[i]),
                        float(st.alt_rel_home_m[i]),
                        WpKind.SHOT,
                        s.strip,
                        s.heading_deg,
                        wp.segment,
                        None if ag is None else float(ag),
                        float(camera_yaw(plan, s.heading_deg)),
                    )
                )
    return out


def parts(plan: FlightPlan, flight: int | None) -> int:
    return len(parts_of(waypoints(plan, flight), MAX_WAYPOINTS))


def _w(parent: ET.Element, tag: str, text: str | float | None = None) -> ET.Element:
    el = ET.SubElement(parent, f"{{{NS}}}{tag}")
    if text is not None:
        el.text = text if isinstance(text, str) else _num(text)
    return el


def _num(v: float) -> str:
    if isinstance(v, int):
        return str(v)
    return f"{v:.6f}".rstrip("0").rstrip(".") or "0"


def speed(plan: FlightPlan) -> float:
    """The speed written: the plan's, at most MAX_SPEED_MS (rounded down to the cm/s)."""
    import math

    return math.floor(min(float(plan.speed_ms), MAX_SPEED_MS) * 100 + 1e-9) / 100


def _mission_config(doc: ET.Element, plan: FlightPlan) -> None:
    cfg = _w(doc, "missionConfig")
    _w(cfg, "flyToWaylineMode", "safely")
    _w(cfg, "finishAction", "goHome")
    _w(cfg, "exitOnRCLost", "executeLostAction")
    _w(cfg, "executeRCLostAction", "goBack")
    _w(cfg, "globalTransitionalSpeed", speed(plan))
    drone = _w(cfg, "droneInfo")
    assert plan.setup.camera.dji_fly is not None  # refused before (check)
    enum, sub = plan.setup.camera.dji_fly
    _w(drone, "droneEnumValue", int(enum))
    _w(drone, "droneSubEnumValue", int(sub))


def _document(author: bool) -> tuple[ET.Element, ET.Element]:
    ET.register_namespace("", KML_NS)
    ET.register_namespace("wpml", NS)
    root = ET.Element(f"{{{KML_NS}}}kml")
    doc = ET.SubElement(root, f"{{{KML_NS}}}Document")
    if author:
        _w(doc, "author", "fly")
        _w(doc, "createTime", FILE_TIME_MS)
        _w(doc, "updateTime", FILE_TIME_MS)
    return root, doc


def _group(pm: ET.Element, gid: int, index: int) -> ET.Element:
    g = _w(pm, "actionGroup")
    _w(g, "actionGroupId", gid)
    _w(g, "actionGroupStartIndex", index)
    _w(g, "actionGroupEndIndex", index)
    _w(g, "actionGroupMode", "sequence")  # the gimbal turned before the photo
    t = _w(g, "actionTrigger")
    _w(t, "actionTriggerType", "reachPoint")
    return g


def _action(g: ET.Element, aid: int, func: str) -> ET.Element:
    a = _w(g, "action")
    _w(a, "actionId", aid)
    _w(a, "actionActuatorFunc", func)
    return _w(a, "actionActuatorFuncParam")


def _placemark(folder: ET.Element, plan: FlightPlan, wp: Waypoint, index: int, ids: list[int], v: float) -> None:
    pm = ET.SubElement(folder, f"{{{KML_NS}}}Placemark")
    pt = ET.SubElement(pm, f"{{{KML_NS}}}Point")
    ET.SubElement(pt, f"{{{KML_NS}}}coordinates").text = f"{wp.lon:.8f},{wp.lat:.8f}"
    _w(pm, "index", index)
    _w(pm, "executeHeight", round(wp.alt_rel_home_m, 2))
    _w(pm, "waypointSpeed", v)
    h = _w(pm, "waypointHeadingParam")
    turned = not yaw_is_track(plan)
    _w(h, "waypointHeadingMode", "smoothTransition" if turned else "followWayline")
    _w(h, "waypointHeadingAngle", round((wp.yaw_deg + 180.0) % 360.0 - 180.0, 1) if turned else 0)
    _w(h, "waypointPoiPoint", "0.000000,0.000000,0.000000")
    _w(h, "waypointHeadingAngleEnable", int(turned))
    _w(h, "waypointHeadingPoiIndex", 0)
    t = _w(pm, "waypointTurnParam")
    _w(t, "waypointTurnMode", TURN_MODE)
    _w(t, "waypointTurnDampingDist", 0)
    _w(pm, "useStraightLine", 1)
    if index == 0 or wp.kind == WpKind.SHOT:
        g = _group(pm, ids[0], index)
        ids[0] += 1
        if index == 0:  # the gimbal to nadir before any photo
            p = _action(g, ids[1], "gimbalRotate")
            ids[1] += 1
            for k, val in (("gimbalHeadingYawBase", "aircraft"), *NADIR_GIMBAL):  # as DJI Fly's own
                _w(p, k, val)
        if wp.kind == WpKind.SHOT:
            p = _action(g, ids[1], "takePhoto")
            ids[1] += 1
            _w(p, "payloadPositionIndex", 0)
            _w(p, "useGlobalPayloadLensIndex", 0)


def documents(plan: FlightPlan, flight: int | None = None, part: int = 0) -> tuple[bytes, bytes]:
    """``template.kml`` and ``waylines.wpml`` of one part of one flight, as UTF-8 bytes."""
    check(plan)
    allw = waypoints(plan, flight)
    a, b = parts_of(allw, MAX_WAYPOINTS)[part]
    template, tdoc = _document(author=True)
    _mission_config(tdoc, plan)
    waylines, wdoc = _document(author=False)
    _mission_config(wdoc, plan)
    folder = ET.SubElement(wdoc, f"{{{KML_NS}}}Folder")
    _w(folder, "templateId", 0)
    _w(folder, "executeHeightMode", "relativeToStartPoint")
    _w(folder, "waylineId", 0)
    _w(folder, "distance", 0)  # as DJI Fly writes its own
    _w(folder, "duration", 0)
    _w(folder, "autoFlightSpeed", speed(plan))
    ids = [1, 1]  # the next action group's and action's ids, counted over the file
    mine = allw[a:b]
    for n, (wp, v) in enumerate(zip(mine, waypoint_speeds(mine, speed(plan)))):
        _placemark(folder, plan, wp, n, ids, v)
    out = []
    for root in (template, waylines):
        ET.indent(root, space="  ")
        out.append(ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n")
    return out[0], out[1]


def write(plan: FlightPlan, path: str | os.PathLike[str], flight: int | None = None, part: int = 0) -> None:
    write_wpmz(path, *documents(plan, flight, part))
