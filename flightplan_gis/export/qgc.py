"""QGroundControl ``.plan`` (JSON) for PX4 and ArduPilot, as plain SimpleItems.

Takeoff, speed, then per photo segment a waypoint at its start, camera trigger distance
on (MAV_CMD_DO_SET_CAM_TRIGG_DIST), a waypoint at its end, trigger off; return to launch.
A plan with the sensor's long side along the strip turns the aircraft 90 degrees to its track
on the photo lines (waypoint yaw, param 4, for PX4; MAV_CMD_CONDITION_YAW for ArduPilot).
Altitudes are relative to home by default (frame 3, AltitudeMode 1): with no terrain model
the plan keeps a constant height above flat ground at the home's elevation. With a DEM,
``amsl`` writes frame 0 (AltitudeMode 2) and ``terrain`` frame 10 (AltitudeMode 4).
"""

from __future__ import annotations

import json
import math

from .common import ALT_FRAMES, check_frame, mission_altitude, strip_waypoints, yaw_is_track

NAV_WAYPOINT, NAV_TAKEOFF, NAV_RTL = 16, 22, 20
DO_CHANGE_SPEED, DO_SET_CAM_TRIGG_DIST = 178, 206
CONDITION_YAW = 115
FRAME_MISSION, FRAME_REL_HOME = 2, 3


def _item(jump, command, frame, params, alt=None, mode=None):
    params = [None if (isinstance(p, float) and math.isnan(p)) else p for p in params]
    d = {"autoContinue": True, "command": command, "doJumpId": jump, "frame": frame, "params": params,
         "type": "SimpleItem"}
    if alt is not None:
        d.update(AMSLAltAboveTerrain=None, Altitude=alt, AltitudeMode=mode)
    return d


def build(plan, flight: int | None = None, firmware: int = 12, alt_frame: str = "home") -> dict:
    check_frame(plan, alt_frame)
    frame, mode = ALT_FRAMES[alt_frame]
    wps = strip_waypoints(plan, flight)
    home_lon, home_lat = plan.home_lonlat
    items = []
    jump = 1

    def add(cmd, frame, params, alt=None, mode=None):
        nonlocal jump
        items.append(_item(jump, cmd, frame, params, alt, mode))
        jump += 1

    h = round(mission_altitude(plan, wps[0], alt_frame), 2)
    add(NAV_TAKEOFF, frame, [0, 0, 0, None, home_lat, home_lon, h], h, mode)
    add(DO_CHANGE_SPEED, FRAME_MISSION, [1, round(plan.speed_ms, 2), -1, 0, 0, 0, 0])
    turned = not yaw_is_track(plan)
    for wp in wps:
        alt = round(mission_altitude(plan, wp, alt_frame), 2)
        yaw = round(wp.yaw_deg, 2) if turned else None  # param 4: PX4 holds it
        add(NAV_WAYPOINT, frame, [0, 0, 0, yaw, round(wp.lat, 8), round(wp.lon, 8), alt], alt, mode)
        if turned and wp.kind in ("lead", "start", "follow"):  # ArduPilot: the heading to the next waypoint
            add(CONDITION_YAW, FRAME_MISSION, [round(wp.yaw_deg, 2), 0, 0, 0, 0, 0, 0])
        if wp.kind in ("follow", "lead"):
            continue
        dist = round(float(plan.geometry.base_m), 3) if wp.kind == "start" else 0
        add(DO_SET_CAM_TRIGG_DIST, FRAME_MISSION, [dist, 0, 1 if wp.kind == "start" else 0, 0, 0, 0, 0])
    add(NAV_RTL, FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0])
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "flightplan_gis",
        "mission": {
            "version": 2,
            "firmwareType": firmware,
            "vehicleType": 2,
            "cruiseSpeed": round(plan.speed_ms, 2),
            "hoverSpeed": round(plan.speed_ms, 2),
            "globalPlanAltitudeMode": mode,
            "plannedHomePosition": [round(home_lat, 8), round(home_lon, 8), round(plan.home_ground_m or 0.0, 2)],
            "items": items,
        },
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }


def write(plan, path, flight: int | None = None, alt_frame: str = "home") -> None:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(build(plan, flight, alt_frame=alt_frame), fh, indent=1, allow_nan=False)
