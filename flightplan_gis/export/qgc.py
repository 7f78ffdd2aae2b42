"""QGroundControl ``.plan`` (JSON) for PX4 and ArduPilot.

Takeoff, speed, then per photo segment a waypoint at its start, camera trigger distance
on (MAV_CMD_DO_SET_CAM_TRIGG_DIST), a waypoint at its end, trigger off; return to launch.
A plan with the sensor's long side along the strip turns the aircraft 90 degrees to its track
on the photo lines (waypoint yaw, param 4, for PX4; MAV_CMD_CONDITION_YAW for ArduPilot).

Altitudes are relative to home by default (frame 3, AltitudeMode 1): with no terrain model
the plan keeps a constant height above flat ground at the home's elevation. With a DEM,
``amsl`` writes frame 0 (AltitudeMode 2). ``terrain`` writes each waypoint's own height
above the ground: for ArduPilot in the terrain frame (frame 10, AltitudeMode 4); PX4 flies no
terrain frame (QGroundControl offers it for ArduPilot only), so for PX4 it is QGC's
"calculated above terrain" (AltitudeMode 3): frame 0, the AMSL altitude from the DEM.

By default the items are plain SimpleItems, which every loader replays. ``qgc_survey``
wraps the photo lines in QGroundControl's own Survey complex item (version 5), the way QGC
saves one: the area's polygon, the camera calculation (sensor, focal length, image size,
overlaps, height), the planner's angle, turnaround and terrain settings, and the expanded
items. QGC draws it as an editable survey and flies the stored items until the user edits
it (QGC's survey knows no holes: an edit re-plans the outer polygon).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..choices import AltFrame, Firmware, LongSide, TerrainMode
from ..errors import InputError
from . import fence
from .common import (
    ALT_FRAMES,
    ARDUPILOT_STYLE,
    FIRMWARE,
    PX4_STYLE,
    SPEED_TYPE_AIRSPEED,
    Do,
    Item,
    MissionOptions,
    Style,
    Waypoint,
    check_frame,
    home_amsl,
    mission_altitude,
    mission_items,
    speed_type,
    terrain_frame_flies_the_plan,
    yaw_is_track,
)

if TYPE_CHECKING:
    from ..model import FlightPlan

NAV_WAYPOINT, NAV_TAKEOFF, NAV_RTL = 16, 22, 20
DO_CHANGE_SPEED, DO_SET_CAM_TRIGG_DIST = 178, 206
#: MAVLink MAV_TYPE: the vehicle a QGroundControl plan is for
MAV_TYPE_FIXED_WING, MAV_TYPE_QUADROTOR = 1, 2
CONDITION_YAW = 115
FRAME_MISSION, FRAME_AMSL, FRAME_REL_HOME = 2, 0, 3
ALT_CALC_ABOVE_TERRAIN = 3  # QGroundControl's AltitudeMode: AMSL altitudes computed from terrain


def _item(
    jump: int,
    command: int,
    frame: int,
    params: Sequence[float | None],
    alt: float | None = None,
    mode: int | None = None,
    amsl: float | None = None,
) -> dict[str, object]:
    params = [None if (isinstance(p, float) and math.isnan(p)) else p for p in params]
    d = {
        "autoContinue": True,
        "command": command,
        "doJumpId": jump,
        "frame": frame,
        "params": params,
        "type": "SimpleItem",
    }
    if alt is not None:
        d.update(AMSLAltAboveTerrain=amsl, Altitude=alt, AltitudeMode=mode)
    return d


def frame_and_mode(plan: FlightPlan, alt_frame: str, firmware: str) -> tuple[int, int]:
    """The MAV_FRAME and QGroundControl AltitudeMode of the waypoints."""
    check_frame(plan, alt_frame)
    if firmware not in FIRMWARE:
        raise InputError(f"firmware must be one of {', '.join(FIRMWARE)}, got {firmware!r}")
    if alt_frame == AltFrame.TERRAIN and firmware == Firmware.PX4:
        if plan.home_ground_m is None:
            raise InputError(
                "PX4 flies no terrain frame: ⟦alt_frame⟧ terrain for PX4 needs ⟦dem⟧ (the "
                "altitudes are then computed above the DEM's terrain), or use ⟦firmware⟧ ardupilot"
            )
        return FRAME_AMSL, ALT_CALC_ABOVE_TERRAIN
    if alt_frame == AltFrame.TERRAIN:
        terrain_frame_flies_the_plan(plan, "⟦firmware⟧ ardupilot")
    return ALT_FRAMES[alt_frame]


def _waypoint_alt(plan: FlightPlan, wp: Waypoint, alt_frame: str, mode: int) -> tuple[float, float | None, float]:
    """(the item's Altitude, its AMSLAltAboveTerrain, params[6]) in the chosen frame."""
    if mode == ALT_CALC_ABOVE_TERRAIN:
        amsl = round(mission_altitude(plan, wp, "amsl"), 2)
        return round(mission_altitude(plan, wp, "terrain"), 2), amsl, amsl
    a = round(mission_altitude(plan, wp, alt_frame), 2)
    return a, None, a


def style_of(firmware: str) -> Style:
    """How the firmware flies the mission (:class:`~.common.Style`)."""
    return ARDUPILOT_STYLE if firmware == Firmware.ARDUPILOT else PX4_STYLE


def _photo_items(
    plan: FlightPlan, items: list[Item], alt_frame: str, frame: int, mode: int, first_jump: int, accept_m: float
) -> list[dict[str, object]]:
    """The photo lines' items (waypoints, yaw, camera triggers) as SimpleItems numbered from
    ``first_jump``; each waypoint counted reached within ``accept_m`` (param 2, PX4's)."""
    out: list[dict[str, object]] = []
    turned = not yaw_is_track(plan)
    for it in items:
        jump = first_jump + len(out)
        if it.do is Do.WAYPOINT:
            wp = _wp(it)
            alt, amsl, p7 = _waypoint_alt(plan, wp, alt_frame, mode)
            yaw = round(wp.yaw_deg, 2) if turned else None  # param 4: PX4 holds it
            out.append(
                _item(
                    jump,
                    NAV_WAYPOINT,
                    frame,
                    [0, accept_m, 0, yaw, round(wp.lat, 8), round(wp.lon, 8), p7],
                    alt,
                    mode,
                    amsl,
                )
            )
        elif it.do is Do.YAW:  # ArduPilot: the heading to the next waypoint
            out.append(_item(jump, CONDITION_YAW, FRAME_MISSION, [round(it.value, 2), 0, 0, 0, 0, 0, 0]))
        elif it.do is Do.SPEED:  # a slow stretch's speed, or back to the survey's
            out.append(_item(jump, DO_CHANGE_SPEED, FRAME_MISSION, [speed_type(plan), it.value, -1, 0, 0, 0, 0]))
        elif it.do is Do.TRIGGER_ON:  # param 3: the first photo at once
            out.append(_item(jump, DO_SET_CAM_TRIGG_DIST, FRAME_MISSION, [it.value, 0, 1, 0, 0, 0, 0]))
        elif it.do in (Do.TRIGGER_OFF, Do.PHOTO):  # off, and one photo at once (the run's last)
            out.append(_item(jump, DO_SET_CAM_TRIGG_DIST, FRAME_MISSION, [0, 0, 1, 0, 0, 0, 0]))
    return out


def build(plan: FlightPlan, flight: int | None = None, mission: MissionOptions | None = None) -> dict[str, object]:
    mission = mission or MissionOptions()
    alt_frame = mission.alt_frame
    frame, mode = frame_and_mode(plan, alt_frame, mission.firmware)
    style = style_of(mission.firmware)
    steps = mission_items(plan, flight, style)
    wps = [_wp(it) for it in steps if it.do is Do.WAYPOINT]
    home_lon, home_lat = plan.home_lonlat
    h, amsl, p7 = _waypoint_alt(plan, _wp(steps[0]), alt_frame, mode)
    items = [
        _item(1, NAV_TAKEOFF, frame, [0, 0, 0, None, home_lat, home_lon, p7], h, mode, amsl),
        _item(2, DO_CHANGE_SPEED, FRAME_MISSION, [speed_type(plan), steps[1].value, -1, 0, 0, 0, 0]),
    ]
    photo = _photo_items(plan, steps[2:-1], alt_frame, frame, mode, 3, style.accept_m)
    if mission.qgc_survey:
        survey_fits(plan)
        item = corridor_item if plan.settings.corridor is not None else survey_item
        items.append(item(plan, flight, wps, photo, mode))
    else:
        items += photo
    items.append(_item(3 + len(photo), NAV_RTL, FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0]))
    home_alt = home_amsl(plan, mission)
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "flightplan_gis",
        "mission": {
            "version": 2,
            "firmwareType": FIRMWARE[mission.firmware],
            "vehicleType": MAV_TYPE_FIXED_WING if speed_type(plan) == SPEED_TYPE_AIRSPEED else MAV_TYPE_QUADROTOR,
            "cruiseSpeed": steps[1].value,
            "hoverSpeed": steps[1].value,
            "globalPlanAltitudeMode": mode,
            "plannedHomePosition": [round(home_lat, 8), round(home_lon, 8), round(home_alt or 0.0, 2)],
            "items": items,
        },
        "geoFence": fence.geofence(plan),
        "rallyPoints": {"points": [], "version": 2},
    }


def survey_fits(plan: FlightPlan) -> None:
    """Refuses a plan that QGroundControl's Survey item cannot hold: a plan whose segments
    have trigger distances of their own (the ground fit's narrowed stretches, dense line ends) or speeds of
    their own (follow mode's slow stretches). A corridor is
    written as QGC's Corridor Scan item."""
    distances = {round(s.trigger_distance_m, 3) for s in plan.segments}
    if len(distances) > 1:
        why = (
            "the lines' ends are drawn in on a narrower base (⟦dense_ends⟧)"
            if plan.settings.dense_ends
            else "the ground needs a narrower base on some stretches"
        )
        raise InputError(
            f"{why} (trigger distances {min(distances):g} to "
            f"{max(distances):g} m), and QGroundControl's Survey item holds one and re-plans with it when edited: "
            "leave out ⟦qgc_survey⟧ (the plain waypoints carry each segment's own)"
            + (", or plan with ⟦dense_ends⟧ off" if plan.settings.dense_ends else "")
        )
    if any(s.speeds for s in plan.segments):
        raise InputError(
            "the plan flies slower over steep ground than elsewhere, and QGroundControl's Survey item holds one "
            "speed and re-plans with it when edited: leave out ⟦qgc_survey⟧ (the plain waypoints change the speed "
            "where the ground needs it)"
        )


def survey_item(
    plan: FlightPlan, flight: int | None, wps: list[Waypoint], photo: list[dict[str, object]], mode: int
) -> dict[str, object]:
    """QGroundControl's Survey complex item (version 5, TransectStyleComplexItem version 2,
    CameraCalc version 2) over the plan's photo lines, as QGC's SurveyComplexItem saves it."""
    # the survey's polygon: the area's largest part (QGC's survey has no holes or parts)
    parts = list(getattr(plan.area.wgs84, "geoms", [plan.area.wgs84]))
    outer = max(parts, key=lambda p: p.area).exterior.coords[:-1]
    return {
        "TransectStyleComplexItem": _transect(plan, flight, wps, photo, mode),
        "angle": round(float(plan.azimuth_deg) % 360.0, 3),
        "complexItemType": "survey",
        "entryLocation": 0,
        "flyAlternateTransects": False,
        "polygon": [[round(lat, 8), round(lon, 8)] for lon, lat in outer],
        "splitConcavePolygons": False,
        "type": "ComplexItem",
        "version": 5,
    }


def corridor_item(
    plan: FlightPlan, flight: int | None, wps: list[Waypoint], photo: list[dict[str, object]], mode: int
) -> dict[str, object]:
    """QGroundControl's Corridor Scan complex item (version 2, as QGC's CorridorScanComplexItem
    saves it): the centreline as its polyline, the corridor's width, and the plan's photo
    lines as the stored items, which QGC flies until the corridor is edited (an edit lays
    ceil(width / spacing) offset lines of its own)."""
    c = plan.settings.corridor
    assert c is not None  # the item of a corridor's plan
    pts = [c.legs[0].start] + [leg.end for leg in c.legs]
    lon, lat = plan.area.lonlat([p[0] for p in pts], [p[1] for p in pts])
    return {
        "CorridorWidth": round(float(c.width_m), 3),
        "EntryPoint": 0,
        "TransectStyleComplexItem": _transect(plan, flight, wps, photo, mode),
        "complexItemType": "CorridorScan",
        "polyline": [[round(float(a), 8), round(float(o), 8)] for a, o in zip(lat, lon)],
        "type": "ComplexItem",
        "version": 2,
    }


def _transect(
    plan: FlightPlan, flight: int | None, wps: list[Waypoint], photo: list[dict[str, object]], mode: int
) -> dict[str, object]:
    """The TransectStyleComplexItem (version 2) of a Survey or Corridor Scan item: the camera
    calculation, the stored items and the transects' settings."""
    cam, s, st = plan.setup.camera, plan.settings, plan.stations
    mine = (st.flight == flight) if flight is not None else slice(None)
    inner = [
        {k: v for k, v in it.items() if k not in ("Altitude", "AltitudeMode", "AMSLAltAboveTerrain")} for it in photo
    ]
    if mode == ALT_FRAMES["amsl"][1] and s.dem is not None and s.terrain == TerrainMode.FOLLOW:
        mode = ALT_CALC_ABOVE_TERRAIN  # AMSL altitudes that follow the DEM: QGC's terrain-following survey
    transect = {
        "CameraCalc": {
            "AdjustedFootprintFrontal": round(float(plan.figures.base_m), 3),
            "AdjustedFootprintSide": round(float(plan.figures.line_spacing_m), 3),
            "CameraName": "Custom Camera",
            "DistanceMode": mode,
            "DistanceToSurface": round(float(plan.height_m), 2),
            "FixedOrientation": True,
            "FocalLength": round(float(plan.setup.focal_mm), 3),
            "FrontalOverlap": round(plan.setup.forward * 100, 2),
            "ImageDensity": round(float(plan.figures.gsd_m) * 100, 3),
            "ImageHeight": cam.image_height_px,
            "ImageWidth": cam.image_width_px,
            "Landscape": plan.setup.long_side != LongSide.ALONG,
            "MinTriggerInterval": float(cam.min_interval_s or 0.0),
            "SensorHeight": cam.sensor_height_mm,
            "SensorWidth": cam.sensor_width_mm,
            "SideOverlap": round(plan.setup.side * 100, 2),
            "ValueSetIsDistance": True,
            "version": 2,
        },
        "CameraShots": int(len(st.seq[mine])),
        "CameraTriggerInTurnAround": False,
        "HoverAndCapture": False,
        "Items": inner,
        "Refly90Degrees": bool(s.crosshatch),
        "TurnAroundDistance": float(s.turnaround_m),
        "VisualTransectPoints": [[round(w.lat, 8), round(w.lon, 8)] for w in wps if w.kind in ("start", "end")],
        "version": 2,
    }
    if mode == ALT_CALC_ABOVE_TERRAIN:
        transect.update(
            TerrainAdjustMaxClimbRate=float(s.max_climb_ms),
            TerrainAdjustMaxDescentRate=float(s.max_climb_ms),
            TerrainAdjustTolerance=float(s.terrain_tolerance_m),
            TerrainFlightSpeed=round(plan.speed_ms, 2),
        )
    return transect


def write(
    plan: FlightPlan, path: str | os.PathLike[str], flight: int | None = None, mission: MissionOptions | None = None
) -> None:
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(build(plan, flight, mission=mission), fh, indent=1, allow_nan=False)


def _wp(item: Item) -> Waypoint:
    """The waypoint of an item that carries one (the take-off, and every WAYPOINT item)."""
    assert item.wp is not None, item
    return item.wp
