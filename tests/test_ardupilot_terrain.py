"""ArduPilot's terrain frame flown on ArduPilot's own terrain grid.

ArduPilot holds a MAV_FRAME_GLOBAL_TERRAIN_ALT height above its terrain database: heights at
points TERRAIN_SPACING (100 m by default) apart, north and east of the whole degree south-west
of the vehicle, bilinear between the four around it (ArduPilot's ``AP_Terrain.cpp``,
``height_amsl``; the parameter's description). The test's own grid below follows that text;
it shares no code with ``flightplan_gis.flown.terrain_grid``."""

import json
import math

import numpy as np
import pytest
from pyproj import CRS

from flightplan_gis.export import mission_warnings, write_outputs
from flightplan_gis.export.common import MissionOptions
from flightplan_gis.flown import _ground as plan_ground
from flightplan_gis.flown import fly_file
from flightplan_gis.terrain import Dem

M_PER_DEG = 111_318.84502145034  # ArduPilot's LATLON_TO_M


def grid_height(dem, area, lon, lat, spacing=100.0):
    """ArduPilot's terrain height at (lon, lat), its grid's points sampled on the DEM."""
    lat0, lon0 = math.floor(lat), math.floor(lon)
    north = (lat - lat0) * M_PER_DEG
    east = (lon - lon0) * M_PER_DEG * math.cos(math.radians(lat))
    i, j = math.floor(north / spacing), math.floor(east / spacing)
    fx, fy = north / spacing - i, east / spacing - j

    def point(a, b):
        plat = lat0 + a * spacing / M_PER_DEG
        plon = lon0 + b * spacing / (M_PER_DEG * math.cos(math.radians(plat)))
        x, y = area.xy([plon], [plat])
        return float(dem.sample(np.asarray(x), np.asarray(y), area.utm_epsg)[0])

    h = [[point(i + a, j + b) for b in (0, 1)] for a in (0, 1)]
    return (1 - fy) * ((1 - fx) * h[0][0] + fx * h[1][0]) + fy * ((1 - fx) * h[0][1] + fx * h[1][1])


def flown_heights(plan):
    """Each station's height above the DEM when ArduPilot flies it in the terrain frame."""
    dem, area, st = plan.settings.dem, plan.area, plan.stations
    hlon, hlat = plan.home_lonlat
    hx, hy = area.xy([hlon], [hlat])
    home_dem = float(dem.sample(np.asarray(hx), np.asarray(hy), area.utm_epsg)[0])
    home_grid = grid_height(dem, area, hlon, hlat)
    ground = dem.sample(st.x, st.y, area.utm_epsg)
    rise = np.array([grid_height(dem, area, lo, la) for lo, la in zip(st.lon, st.lat)]) - home_grid
    return st.height_agl_m + rise - (ground - home_dem)


@pytest.mark.slow
def test_over_a_hill_the_terrain_frame_is_said_to_fly_out_of_tolerance(hill_plans):
    """The hill sample, 60 ± 4 m in follow mode: over ArduPilot's 100 m grid the photos are
    taken between the figures the warning gives (the test's own grid), some outside the
    tolerance; before, the frame was written without a word."""
    plan = hill_plans["follow"]
    got = flown_heights(plan)
    assert got.min() < 56.0 or got.max() > 64.0  # the grid cuts the hill: out of 60 ± 4
    (said,) = mission_warnings(plan, ["qgc"], MissionOptions(firmware="ardupilot", alt_frame="terrain"))
    assert f"{got.min():.1f} to {got.max():.1f} m above the ground for 60 ± 4 m" in said
    assert "TERRAIN_SPACING" in said and "amsl" in said
    assert not mission_warnings(plan, ["qgc"], MissionOptions(firmware="px4", alt_frame="terrain"))
    assert not mission_warnings(plan, ["qgc", "wpl"], MissionOptions(firmware="ardupilot", alt_frame="amsl"))


@pytest.mark.slow
def test_the_simulated_flight_holds_its_height_above_the_grid_between_the_waypoints(hill_plans, tmp_path):
    """The .plan flown by the simulator over ArduPilot's grid: at every photo, the height
    above home is the waypoints' height above the terrain (linear between them) plus the
    grid's rise from home under the photo (the test's own grid)."""
    plan = hill_plans["follow"]
    (path,) = write_outputs(plan, tmp_path, ["qgc"], mission=MissionOptions(firmware="ardupilot", alt_frame="terrain"))
    flown = fly_file(path, plan_ground(plan))
    items = [i for i in json.loads(path.read_text())["mission"]["items"] if i["command"] == 16]
    assert {i["frame"] for i in items} == {10}
    hlon, hlat = plan.home_lonlat
    home_grid = grid_height(plan.settings.dem, plan.area, hlon, hlat)
    above = np.array([i["params"][6] for i in items])
    wx, wy = (np.asarray(v) for v in plan.area.xy([i["params"][5] for i in items], [i["params"][4] for i in items]))
    px, py = (np.asarray(v) for v in plan.area.xy(flown.lon, flown.lat))
    pick = np.linspace(0, len(flown) - 1, 40).astype(int)
    want = []
    for k in pick:  # the leg the photo lies on, and the height above terrain there
        ax, ay, bx, by = wx[:-1], wy[:-1], wx[1:], wy[1:]
        seg = np.hypot(bx - ax, by - ay)
        f = np.clip(((px[k] - ax) * (bx - ax) + (py[k] - ay) * (by - ay)) / np.maximum(seg**2, 1e-9), 0, 1)
        d = np.hypot(ax + f * (bx - ax) - px[k], ay + f * (by - ay) - py[k])
        i = int(np.argmin(np.where(seg > 0, d, np.inf)))
        h = above[i] + f[i] * (above[i + 1] - above[i])
        want.append(h + grid_height(plan.settings.dem, plan.area, flown.lon[k], flown.lat[k]) - home_grid)
    want = np.array(want)
    assert np.abs(flown.alt_rel_m[pick] - want).max() < 0.01


def test_over_a_plane_the_grid_is_the_ground_and_nothing_is_said(db, tmp_path):
    """A bilinear grid reproduces a plane exactly: the frame flies the plan's heights."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.conftest import SAMPLES

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    x0, y0, x1, y1 = area.utm.bounds
    n = 120
    xs = x0 - 600 + np.arange(n) * 20.0
    ys = y1 + 600 - np.arange(n) * 20.0
    gx, gy = np.meshgrid(xs + 10, ys - 10)
    z = 200.0 + 0.05 * (gx - x0) - 0.03 * (gy - y0)  # a gentle plane
    dem = Dem.from_array(z, (20.0, 0.0, x0 - 600, 0.0, -20.0, y1 + 600), CRS.from_epsg(area.utm_epsg).to_wkt())
    plan = plan_survey(
        area, ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=80, dem=dem, terrain="follow", terrain_tolerance_m=2),
    )  # fmt: skip
    got = flown_heights(plan)
    assert np.abs(got - plan.stations.height_agl_m).max() < 0.05
    assert not mission_warnings(plan, ["qgc", "wpl"], MissionOptions(firmware="ardupilot", alt_frame="terrain"))


def test_the_grid_is_ardupilots_default_spacing():
    from flightplan_gis.flown.terrain_grid import TERRAIN_SPACING_M

    assert TERRAIN_SPACING_M == 100.0  # AP_Terrain.cpp: AP_GROUPINFO("SPACING", 1, AP_Terrain, grid_spacing, 100)
