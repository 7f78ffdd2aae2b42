"""MAVLink waypoint file ``QGC WPL 110`` for Mission Planner and ArduPilot.

Tab-separated, 12 fields a line: index, current, frame, command, p1..p4, lat, lon, alt,
autocontinue. Row 0 is home (frame 0, AMSL: the DEM's ground there, or ``--home-alt``, or 0 where
the elevation is unknown; Mission Planner replaces it with the vehicle's home). Mission items
are relative to home (frame 3) by default, or AMSL (frame 0) or terrain (frame 10).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from ..choices import AltFrame
from .common import (
    ALT_FRAMES,
    ARDUPILOT_STYLE,
    Do,
    Item,
    MissionOptions,
    Waypoint,
    check_frame,
    home_amsl,
    mission_altitude,
    mission_items,
    speed_type,
    terrain_frame_flies_the_plan,
    yaw_is_track,
)
from .qgc import CONDITION_YAW, DO_CHANGE_SPEED, DO_SET_CAM_TRIGG_DIST, NAV_RTL, NAV_TAKEOFF, NAV_WAYPOINT

if TYPE_CHECKING:
    from ..model import FlightPlan


def rows(plan: FlightPlan, flight: int | None = None, mission: MissionOptions | None = None) -> list[list[float]]:
    alt_frame = (mission or MissionOptions()).alt_frame
    check_frame(plan, alt_frame)
    if alt_frame == AltFrame.TERRAIN:
        terrain_frame_flies_the_plan(plan, "WPL's frame 10")
    frame = ALT_FRAMES[alt_frame][0]
    home_lon, home_lat = plan.home_lonlat
    out = [[0, 1, 0, NAV_WAYPOINT, 0, 0, 0, 0, home_lat, home_lon, float(home_amsl(plan, mission) or 0.0), 1]]
    items = mission_items(plan, flight, ARDUPILOT_STYLE)
    out.append(
        [
            len(out),
            0,
            frame,
            NAV_TAKEOFF,
            0,
            0,
            0,
            0,
            home_lat,
            home_lon,
            mission_altitude(plan, _wp(items[0]), alt_frame),
            1,
        ]
    )
    out.append([len(out), 0, 3, DO_CHANGE_SPEED, speed_type(plan), items[1].value, -1, 0, 0, 0, 0, 1])
    turned = not yaw_is_track(plan)
    for it in items[2:-1]:
        if it.do is Do.WAYPOINT:
            wp = _wp(it)
            out.append(
                [
                    len(out),
                    0,
                    frame,
                    NAV_WAYPOINT,
                    0,
                    ARDUPILOT_STYLE.accept_m,
                    0,
                    round(wp.yaw_deg, 2) if turned else 0,
                    wp.lat,
                    wp.lon,
                    mission_altitude(plan, wp, alt_frame),
                    1,
                ]
            )
        elif it.do is Do.YAW:
            out.append([len(out), 0, 3, CONDITION_YAW, round(it.value, 2), 0, 0, 0, 0, 0, 0, 1])
        elif it.do is Do.SPEED:  # a slow stretch's speed, or back to the survey's
            out.append([len(out), 0, 3, DO_CHANGE_SPEED, speed_type(plan), it.value, -1, 0, 0, 0, 0, 1])
        elif it.do in (Do.TRIGGER_ON, Do.TRIGGER_OFF, Do.PHOTO):  # param 3: one photo at once, on and off
            on = it.do is Do.TRIGGER_ON
            out.append([len(out), 0, 3, DO_SET_CAM_TRIGG_DIST, it.value if on else 0, 0, 1, 0, 0, 0, 0, 1])
    out.append([len(out), 0, 3, NAV_RTL, 0, 0, 0, 0, 0, 0, 0, 1])
    return out


def _fmt(v: float) -> str:
    if isinstance(v, int):
        return str(v)
    return f"{v:.8f}".rstrip("0").rstrip(".") if v != int(v) else f"{v:.6f}"


def write(
    plan: FlightPlan, path: str | os.PathLike[str], flight: int | None = None, mission: MissionOptions | None = None
) -> None:
    lines = ["QGC WPL 110"] + ["\t".join(_fmt(v) for v in r) for r in rows(plan, flight, mission)]
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")


def _wp(item: Item) -> Waypoint:
    """A waypoint item's waypoint (every WAYPOINT item carries one)."""
    assert item.wp is not None, item
    return item.wp
