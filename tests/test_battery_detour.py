"""The battery split measured on the path flown: with a no-fly wall between the take-off
point and the area, every flight — its length rebuilt from the written flight lines, not
the planner's own figure — fits the usable battery."""

import numpy as np
import pytest
import shapely

from tests.helpers import ORIGIN, area_from_metres, imaging_setup


@pytest.mark.parametrize("wall_len_m", [1200.0, 2000.0])
def test_every_flight_fits_the_battery_around_a_no_fly_wall(tmp_path, wall_len_m):
    import geopandas as gpd

    from flightplan_gis.export import write_outputs
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = area_from_metres(shapely.box(0, 0, 600, 380), name="walled")
    # a wall 30 m thick, 150 m south of the area, from far west to far east: home lies beyond it
    wall = area.project(area_from_metres(shapely.box(300 - wall_len_m / 2, -180, 300 + wall_len_m / 2, -150)).wgs84)
    hx, hy = ORIGIN[0] + 300, ORIGIN[1] - 400
    from pyproj import Transformer

    lon, lat = Transformer.from_crs(32633, 4326, always_xy=True).transform(hx, hy)
    endurance, reserve = 25.0, 0.2
    plan = plan_survey(
        area,
        imaging_setup(),
        PlanSettings(height_m=40, no_fly=wall, home_lonlat=(lon, lat), endurance_min=endurance, reserve=reserve),
    )
    assert len(plan.flights) > 1
    (gpkg,) = write_outputs(plan, tmp_path, ["gpkg"])
    lines = gpd.read_file(gpkg, layer="flight_lines", engine="pyogrio")
    usable_s = endurance * 60 * (1 - reserve)
    for geom, f in zip(lines.geometry, plan.flights):
        xy = np.asarray(geom.coords)[:, :2]
        length = float(np.hypot(*np.diff(xy, axis=0).T).sum())  # ground metres in the UTM layer
        assert not shapely.LineString(xy).crosses(wall.buffer(-1.0))  # around the wall, not through it
        assert length == pytest.approx(f.length_m, rel=0.01)
        assert f.time_s <= usable_s + 1.0, (f.number, f.time_s / 60, usable_s / 60)
        # the time can be no less than the distance at the top speed
        assert f.time_s >= length / plan.speed_ms - 1.0
