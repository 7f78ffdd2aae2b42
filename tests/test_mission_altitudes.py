"""Missions fly what the summary prints, in every altitude frame and firmware.

Each written mission's waypoints are read back (QGroundControl's .plan as JSON, WPL with
pymavlink) and flown by a model of each frame's semantics between waypoints: above home
(MAV_FRAME 3) and AMSL (frame 0) an autopilot interpolates the altitude linearly along a
leg; in ArduPilot's terrain frame (10) it holds the height above the terrain, interpolated
between the waypoints' heights, so the altitude follows the ground under the leg (the DEM
stands in for the autopilot's own terrain data). At every camera station the flown altitude
is held to the altitude the plan prints: within a centimetre's rounding on linear frames, and
within the plan's terrain tolerance in the terrain frame, which a strip-mode plan cannot keep
and is refused for.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from pymavlink import mavwp
from pyproj import Transformer

from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import MissionOptions
from tests.test_terrain import _dem_at

TOL = 4.0  # the hill plans' terrain tolerance (m): tests/conftest.py's hill_plans


def _plan_waypoints(path):
    """(lon, lat, altitude, frame) of a .plan's NAV_WAYPOINTs in order; QGC's "calculated
    above terrain" items fly their AMSL altitude (params[6]) in frame 0."""
    items = json.loads(path.read_text())["mission"]["items"]
    nav = [i for i in items if i.get("command") == 16]
    return (
        np.array([i["params"][5] for i in nav]),
        np.array([i["params"][4] for i in nav]),
        np.array([i["params"][6] for i in nav]),
        np.array([i["frame"] for i in nav]),
    )


def _wpl_waypoints(path):
    loader = mavwp.MAVWPLoader()
    loader.load(str(path))
    wps = [loader.wp(i) for i in range(1, loader.count()) if loader.wp(i).command == 16]
    return (
        np.array([w.y for w in wps]),
        np.array([w.x for w in wps]),
        np.array([w.z for w in wps]),
        np.array([w.frame for w in wps]),
    )


def flown_at_stations(plan, lon, lat, alt, frame, home_amsl):
    """The altitude AMSL the autopilot flies at each of the plan's stations (in flight order):
    each station on the first leg after the last one that passes within half a metre of it,
    the leg's altitude interpolated there by the frame's rule."""
    assert len(set(frame.tolist())) == 1, frame
    f = int(frame[0])
    to_utm = Transformer.from_crs(4326, plan.area.utm_epsg, always_xy=True)
    wx, wy = to_utm.transform(lon, lat)
    sx, sy = to_utm.transform(plan.stations.lon, plan.stations.lat)
    ground_s = _dem_at(plan.stations.lon, plan.stations.lat)
    out = np.empty(len(sx))
    k = 0
    for n, (x, y) in enumerate(zip(sx, sy)):
        while True:
            ax, ay, bx, by = wx[k], wy[k], wx[k + 1], wy[k + 1]
            L2 = (bx - ax) ** 2 + (by - ay) ** 2  # noqa: N806
            t = 0.0 if L2 == 0 else min(1.0, max(0.0, ((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / L2))
            if np.hypot(ax + t * (bx - ax) - x, ay + t * (by - ay) - y) < 0.5:
                break
            k += 1
        z = alt[k] + t * (alt[k + 1] - alt[k])
        out[n] = {3: z + home_amsl, 0: z, 10: z + ground_s[n]}[f]
    return out


CASES = [
    ("strip", "px4", "home"),
    ("strip", "px4", "amsl"),
    ("strip", "px4", "terrain"),
    ("strip", "ardupilot", "home"),
    ("strip", "ardupilot", "amsl"),
    ("follow", "px4", "home"),
    ("follow", "px4", "amsl"),
    ("follow", "px4", "terrain"),
    ("follow", "ardupilot", "home"),
    ("follow", "ardupilot", "amsl"),
    ("follow", "ardupilot", "terrain"),
]


@pytest.mark.slow
@pytest.mark.parametrize("mode, firmware, frame", CASES)
def test_every_mission_flies_the_printed_altitudes(hill_plans, tmp_path, mode, firmware, frame):
    plan = hill_plans[mode]
    assert plan.settings.terrain_tolerance_m == TOL
    written = write_outputs(
        plan,
        tmp_path,
        ["qgc", "wpl"] if firmware == "ardupilot" else ["qgc"],
        mission=MissionOptions(firmware=firmware, alt_frame=frame),
    )
    home = plan.home_ground_m
    want = plan.stations.alt_amsl_m
    slack = TOL if frame == "terrain" and firmware == "ardupilot" else 0.02  # cm rounding on linear frames
    for path in written:
        if path.suffix == ".plan":
            got = flown_at_stations(plan, *_plan_waypoints(path), home)
        else:
            got = flown_at_stations(plan, *_wpl_waypoints(path), home)
        off = np.abs(got - want)
        assert off.max() <= slack, (path.name, float(off.max()))


@pytest.mark.slow
def test_the_control_a_strip_plan_in_the_terrain_frame_flies_another_plan(hill_plans, tmp_path):
    """The refused case, flown anyway: a strip-mode plan's waypoints in ArduPilot's terrain
    frame (written here from the PX4 file's heights above the terrain, which carry them) put
    the aircraft far from the printed altitudes between the waypoints; so it is refused."""
    plan = hill_plans["strip"]
    with pytest.raises(InputError, match="strip-mode plan flies one altitude a strip"):
        write_outputs(plan, tmp_path / "ap", ["qgc"], mission=MissionOptions(firmware="ardupilot", alt_frame="terrain"))
    (path,) = write_outputs(
        plan, tmp_path / "px4", ["qgc"], mission=MissionOptions(firmware="px4", alt_frame="terrain")
    )
    items = [i for i in json.loads(path.read_text())["mission"]["items"] if i.get("command") == 16]
    lon, lat = np.array([i["params"][5] for i in items]), np.array([i["params"][4] for i in items])
    above = np.array([i["Altitude"] for i in items])  # the heights above the terrain
    got = flown_at_stations(plan, lon, lat, above, np.full(len(items), 10), plan.home_ground_m)
    assert np.abs(got - plan.stations.alt_amsl_m).max() > 20.0
