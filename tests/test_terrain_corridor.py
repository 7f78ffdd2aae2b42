"""Corridors over terrain: ``--dem`` with ``--corridor-width``.

A corridor of two legs over the hill sample's DEM (a bend of 55°, 260 m of relief across
its 1.1 km), planned by the command line in both terrain modes. Its promise is counted on
the ground by the independent counter of tests/los.py (which shares no code with the
planner) from the plan's GeoPackage, the DEM and the corridor's own polygon as written: a
corridor's legs are one pass, a strip its offset line on every leg, so a cell at the bend
counts both legs' photos. The printed promise is within 0.1 point of that count. Before,
terrain was refused with a corridor ("terrain corridors are not planned yet")."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests import los

ROOT = Path(__file__).resolve().parents[1]
DEM = ROOT / "sample_areas" / "hill_dem.tif"
CENTRELINE = "-32.8950,151.5390;-32.8920,151.5440;-32.8935,151.5490"
POINT = 0.001  # 0.1 percentage point, as a share of the area


def _plan(out: Path, terrain: str) -> dict:
    args = [
        sys.executable,
        "-m",
        "flightplan_gis",
        "plan",
        "--corridor-width",
        "80",
        "--centreline",
        CENTRELINE,
        "--dem",
        str(DEM),
        "--terrain",
        terrain,
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        "60",
        "--position-error",
        "0",
        "--out",
        str(out),
        "--format",
        "gpkg,qgc",
        "--json",
    ]
    run = subprocess.run(args, capture_output=True, text=True, cwd=ROOT, timeout=900)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


@pytest.fixture(scope="module", params=["follow", "strip"])
def corridor(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(f"corridor_{request.param}")
    plan = _plan(out, request.param)
    (gpkg,) = out.glob("*.gpkg")
    cov = plan["coverage"]
    count = los.count(
        gpkg,
        DEM,
        gpkg,
        forward=cov["forward_images"],
        side=cov["side_strips"],
        cell_m=2.0,
        corridor=True,
        area_layer="survey_area",
    )
    return request.param, plan, gpkg, count


@pytest.mark.slow
def test_the_printed_promise_on_the_ground_is_the_independent_count(corridor):
    mode, plan, _, count = corridor
    assert plan["terrain"] == mode
    assert plan["coverage"]["promised"] == pytest.approx(count.promised_sight, abs=POINT), mode
    assert count.promised_sight >= 0.999  # and the plan keeps it


@pytest.mark.slow
def test_the_legs_are_flown_at_their_own_heights_over_the_ground(corridor):
    """Follow mode keeps every station within its tolerance of 60 m above the DEM; strip mode
    flies each leg's strip at that leg's own highest ground, so no station is below 60 m and
    the two legs' runs of one strip are at different altitudes over this slope."""
    mode, plan, gpkg, _ = corridor
    surface = los.Surface(DEM)
    st = los.stations_of(gpkg, surface.crs)
    above = st.z - surface(st.x, st.y)
    if mode == "follow":
        assert np.all(np.abs(above - 60.0) <= 5.0 + 0.05)
    else:
        assert above.min() >= 60.0 - 0.05
        for strip in np.unique(st.strip):
            legs = [
                np.unique(np.round(st.z[(st.strip == strip) & (st.pass_no == p)], 2)) for p in np.unique(st.pass_no)
            ]
            legs = [z for z in legs if len(z)]
            assert all(len(z) == 1 for z in legs)  # one altitude a leg's strip
            assert len({float(z[0]) for z in legs}) > 1  # its legs' differ over this slope


@pytest.mark.slow
def test_a_corridor_over_the_dem_is_no_longer_refused(corridor):
    mode, plan, _, _ = corridor
    assert plan["images"] > 0 and plan["strips"] >= 2
    assert not any("not planned yet" in w for w in plan["warnings"])
