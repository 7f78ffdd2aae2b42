"""DJI WPML waypoint KMZ for DJI Pilot 2: ``wpmz/template.kml`` and ``wpmz/waylines.wpml``.

A waypoint at each photo segment's start and end; at the start an action group photographs
at equal distances (multipleDistance, the base) until the segment's end. Heights relative
to the take-off point (executeHeightMode relativeToStartPoint).
"""

from __future__ import annotations

import zipfile
from xml.sax.saxutils import escape

from .common import strip_waypoints, yaw_is_track

KML_NS = "http://www.opengis.net/kml/2.2"
WPML_NS = "http://www.dji.com/wpmz/1.0.2"


def _mission_config(plan, home_lon, home_lat) -> str:
    return f"""  <wpml:missionConfig>
    <wpml:flyToWaylineMode>safely</wpml:flyToWaylineMode>
    <wpml:finishAction>goHome</wpml:finishAction>
    <wpml:exitOnRCLost>executeLostAction</wpml:exitOnRCLost>
    <wpml:executeRCLostAction>goBack</wpml:executeRCLostAction>
    <wpml:takeOffSecurityHeight>{max(1.2, min(1500.0, plan.height_m)):.1f}</wpml:takeOffSecurityHeight>
    <wpml:globalTransitionalSpeed>{plan.speed_ms:.2f}</wpml:globalTransitionalSpeed>
    <wpml:globalRTHHeight>{plan.height_m:.1f}</wpml:globalRTHHeight>
    <wpml:takeOffRefPoint>{home_lat:.8f},{home_lon:.8f},0</wpml:takeOffRefPoint>
    <wpml:droneInfo><wpml:droneEnumValue>77</wpml:droneEnumValue><wpml:droneSubEnumValue>0</wpml:droneSubEnumValue></wpml:droneInfo>
    <wpml:payloadInfo><wpml:payloadEnumValue>66</wpml:payloadEnumValue><wpml:payloadPositionIndex>0</wpml:payloadPositionIndex></wpml:payloadInfo>
  </wpml:missionConfig>
"""


def _heading(plan, wp) -> str:
    """Along the wayline; or, with the sensor's long side along the strip, turned 90 degrees
    to it (a fixed heading, -180..180 as WPML counts it)."""
    if yaw_is_track(plan):
        return ("<wpml:waypointHeadingParam><wpml:waypointHeadingMode>followWayline</wpml:waypointHeadingMode>"
                "</wpml:waypointHeadingParam>")
    angle = (wp.yaw_deg + 180.0) % 360.0 - 180.0
    return ("<wpml:waypointHeadingParam><wpml:waypointHeadingMode>smoothTransition</wpml:waypointHeadingMode>"
            f"<wpml:waypointHeadingAngle>{angle:.1f}</wpml:waypointHeadingAngle></wpml:waypointHeadingParam>")


def _placemarks(plan, wps, with_actions: bool) -> str:
    out = []
    group = 0
    for i, wp in enumerate(wps):
        action = ""
        if with_actions and wp.kind == "start":
            end = next(k for k in range(i, len(wps)) if wps[k].kind == "end")
            action = f"""
      <wpml:actionGroup>
        <wpml:actionGroupId>{group}</wpml:actionGroupId>
        <wpml:actionGroupStartIndex>{i}</wpml:actionGroupStartIndex>
        <wpml:actionGroupEndIndex>{end}</wpml:actionGroupEndIndex>
        <wpml:actionGroupMode>sequence</wpml:actionGroupMode>
        <wpml:actionTrigger>
          <wpml:actionTriggerType>multipleDistance</wpml:actionTriggerType>
          <wpml:actionTriggerParam>{float(plan.geometry.base_m):.3f}</wpml:actionTriggerParam>
        </wpml:actionTrigger>
        <wpml:action>
          <wpml:actionId>0</wpml:actionId>
          <wpml:actionActuatorFunc>takePhoto</wpml:actionActuatorFunc>
          <wpml:actionActuatorFuncParam><wpml:payloadPositionIndex>0</wpml:payloadPositionIndex></wpml:actionActuatorFuncParam>
        </wpml:action>
      </wpml:actionGroup>"""
            group += 1
        out.append(f"""    <Placemark>
      <Point><coordinates>{wp.lon:.8f},{wp.lat:.8f}</coordinates></Point>
      <wpml:index>{i}</wpml:index>
      <wpml:executeHeight>{wp.alt_rel_home_m:.2f}</wpml:executeHeight>
      <wpml:waypointSpeed>{plan.speed_ms:.2f}</wpml:waypointSpeed>
      {_heading(plan, wp)}
      <wpml:waypointTurnParam><wpml:waypointTurnMode>toPointAndStopWithDiscontinuityCurvature</wpml:waypointTurnMode><wpml:waypointTurnDampingDist>0</wpml:waypointTurnDampingDist></wpml:waypointTurnParam>{action}
    </Placemark>""")
    return "\n".join(out)


def documents(plan, flight: int | None = None) -> tuple[str, str]:
    wps = strip_waypoints(plan, flight)
    home_lon, home_lat = plan.home_lonlat
    cfg = _mission_config(plan, home_lon, home_lat)
    name = escape(plan.area.name)
    template = f"""<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="{KML_NS}" xmlns:wpml="{WPML_NS}">
<Document>
  <wpml:author>flightplan_gis</wpml:author>
{cfg}  <Folder>
    <name>{name}</name>
    <wpml:templateType>waypoint</wpml:templateType>
    <wpml:templateId>0</wpml:templateId>
    <wpml:waylineCoordinateSysParam><wpml:coordinateMode>WGS84</wpml:coordinateMode><wpml:heightMode>relativeToStartPoint</wpml:heightMode></wpml:waylineCoordinateSysParam>
    <wpml:autoFlightSpeed>{plan.speed_ms:.2f}</wpml:autoFlightSpeed>
    <wpml:globalHeight>{plan.height_m:.2f}</wpml:globalHeight>
{_placemarks(plan, wps, with_actions=True)}
  </Folder>
</Document>
</kml>
"""
    waylines = f"""<?xml version="1.0" encoding="UTF-8"?>
<kml xmlns="{KML_NS}" xmlns:wpml="{WPML_NS}">
<Document>
{cfg}  <Folder>
    <wpml:templateId>0</wpml:templateId>
    <wpml:executeHeightMode>relativeToStartPoint</wpml:executeHeightMode>
    <wpml:waylineId>0</wpml:waylineId>
    <wpml:autoFlightSpeed>{plan.speed_ms:.2f}</wpml:autoFlightSpeed>
{_placemarks(plan, wps, with_actions=True)}
  </Folder>
</Document>
</kml>
"""
    return template, waylines


def write(plan, path, flight: int | None = None) -> None:
    template, waylines = documents(plan, flight)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as z:
        for name, text in (("wpmz/template.kml", template), ("wpmz/waylines.wpml", waylines)):
            info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text)
