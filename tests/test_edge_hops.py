"""A hop or a leg along the area's edge, within a centimetre of it, is on the edge (inside),
for the order's search and for the plan's path outside alike: the line ends slid to the edge
lie on it rounded down, and an area read in another CRS lies a millimetre or two off the same
ground. A hop that flipped between inside and outside with that noise flipped the order; the
quarry read from a copy in GDA94 / MGA zone 56 now plans the same stations in the same order."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from flightplan_gis.model import outside_pieces
from flightplan_gis.planning import line_order as ordering


@pytest.mark.parametrize(("off_m", "outside"), [(0.0, False), (0.005, False), (-0.005, False), (0.05, True)])
def test_a_hop_along_an_edge_is_outside_only_beyond_a_centimetre(off_m, outside):
    square = shapely.box(0.0, 0.0, 100.0, 100.0)
    pts = np.array([[100.0 + off_m, 10.0], [100.0 + off_m, 90.0]])  # along the east edge
    cost = ordering.hop_costs(pts, ordering.Outside(square, 2.0))
    assert cost[0, 1] == pytest.approx(80.0 * (3.0 if outside else 1.0))
    pieces = outside_pieces(pts.reshape(1, 2, 2), square)
    assert float(shapely.length(pieces).sum()) == pytest.approx(80.0 if outside else 0.0)


def test_the_quarry_read_in_another_crs_plans_the_same_stations_in_the_same_order(db, tmp_path):
    import geopandas as gpd
    from pyproj import Transformer

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.conftest import SAMPLES

    wgs = SurveyArea.read(SAMPLES / "quarry_l_shape.geojson")
    t = Transformer.from_crs(4326, 28356, always_xy=True)
    mga = shapely.transform(wgs.wgs84, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
    gpd.GeoDataFrame({"name": ["quarry"]}, geometry=[mga], crs="EPSG:28356").to_file(tmp_path / "mga.gpkg")
    copy = SurveyArea.read(tmp_path / "mga.gpkg")
    setup = ImagingSetup(db.get("Canon EOS 6D"), 24.0, epoch_s=2.0, long_side="along")
    a, b = (plan_survey(area, setup, PlanSettings(height_m=30)) for area in (wgs, copy))
    assert a.images == b.images and a.strips == b.strips
    assert np.allclose(a.stations.lon, b.stations.lon, atol=1e-6)
    assert np.allclose(a.stations.lat, b.stations.lat, atol=1e-6)
    assert a.path_length_m == pytest.approx(b.path_length_m, abs=0.1)
