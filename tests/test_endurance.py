"""A plan is never printed as one flight longer than the aircraft flies.

A camera built into its aircraft carries the maker's rated flight time (cameras.toml,
``endurance_min``); without --endurance-min the plan is split by it, keeping the reserve,
and says so. A camera with no aircraft of its own is not split: a long flight says so on
stderr. Flight times are checked from each flight's path and the stations' times, not from
the planner's totals alone.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import shapely

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import CameraDatabase
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey

ROOT = Path(__file__).resolve().parent.parent
PADDOCK = ROOT / "sample_areas" / "paddock_with_dam.kml"
DB = CameraDatabase.load(use_user_file=False)


def test_the_rated_flight_times_are_the_makers():
    # DJI's specifications: Phantom 4 RTK approx. 30 min, Mavic 3 Enterprise 45 min,
    # Matrice 30 41 min; a body without an aircraft has none
    assert DB.get("DJI Phantom 4 RTK").endurance_min == 30
    assert DB.get("DJI Mavic 3 Enterprise").endurance_min == 45
    assert DB.get("DJI Matrice 30 wide").endurance_min == 41
    assert DB.get("Sony a6000").endurance_min is None
    assert DB.get("DJI Zenmuse P1").endurance_min is None  # the flight time depends on the aircraft


def test_a_phantom_plan_is_split_by_its_battery():
    """The paddock at 1 cm: 44 min of flying, printed as 'in 1 flight(s)' before."""
    setup = ImagingSetup(DB.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = SurveyArea.read(PADDOCK)
    p = plan_survey(area, setup, PlanSettings(gsd_m=0.01))
    usable_s = 30 * 60 * (1 - p.settings.reserve)
    assert len(p.flights) >= 2
    assert p.flight_time_s > usable_s  # it needs the split
    for f in p.flights:
        assert f.time_s <= usable_s + 1e-6
        # the flight's time is its path at the planned speed at least
        assert f.time_s >= f.length_m / p.speed_ms - 1e-6
        # and, measured here on the path it writes (grid metres to ground metres), that alone
        # fits the battery: the split is not only the planner's own account of it
        flown_m = shapely.LineString(f.path).length / area.scale_factor
        assert flown_m == pytest.approx(f.length_m, rel=1e-6)
        assert flown_m / p.speed_ms <= usable_s
    assert any("30 min battery" in n and "rated flight time" in n for n in p.summary().notes)
    # the control: an endurance given is the one used
    long = plan_survey(area, setup, PlanSettings(gsd_m=0.01, endurance_min=120))
    assert len(long.flights) == 1 and not any("rated flight time" in n for n in long.summary().notes)


def _plan_a6000(height: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "flightplan_gis.cli", "plan", str(PADDOCK), "--camera", "Sony a6000"]
        + ["--focal", "16", "--height", height, "--json"],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


@pytest.mark.slow
def test_a_camera_without_an_aircraft_says_its_long_flight_is_not_split(tmp_path):
    run = _plan_a6000("40", tmp_path)  # about 30 min
    assert run.returncode == 0, run.stderr
    assert "min flight is not split into batteries" in run.stderr and "--endurance-min" in run.stderr
    short = _plan_a6000("120", tmp_path)  # a few minutes: nothing to say
    assert short.returncode == 0 and "not split" not in short.stderr


@pytest.mark.parametrize("given", [None, 12.0])
def test_the_reserve_is_kept_with_the_rated_time_too(given):
    cam = replace(DB.get("DJI Phantom 4 RTK"), endurance_min=20.0)
    setup = ImagingSetup(cam, 8.8, epoch_s=2.5)
    p = plan_survey(SurveyArea.read(PADDOCK), setup, PlanSettings(gsd_m=0.015, endurance_min=given, reserve=0.3))
    usable = (given or 20.0) * 60 * 0.7
    assert max(f.time_s for f in p.flights) <= usable + 1e-6
    assert sum(f.time_s for f in p.flights) == pytest.approx(p.flight_time_s)


def test_a_station_no_battery_reaches_is_refused_with_its_distance():
    """A 12 km square from one corner: the far corner is 17 km out, beyond 24 min at the
    survey speed both ways; refused, with the distance and the ways out."""
    import shapely

    from flightplan_gis.errors import InputError
    from tests.helpers import area_from_metres

    area = area_from_metres(shapely.box(0, 0, 12_000, 12_000))
    home = tuple(float(v[0]) for v in area.lonlat([500000.0], [5000000.0]))
    setup = ImagingSetup(DB.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    with pytest.raises(
        InputError, match=r"a station [\d.]+ km from the take-off point and back \(\d+ min\): take off closer"
    ):
        plan_survey(area, setup, PlanSettings(gsd_m=0.05, home_lonlat=home))
    # the control: with a long enough battery the same area plans
    assert plan_survey(area, setup, PlanSettings(gsd_m=0.05, home_lonlat=home, endurance_min=600)).images > 0


def test_a_plan_slower_than_the_aircraft_holds_is_refused():
    """A fixed wing holds no less than its stall margin (--min-speed): a base its trigger
    interval would fly slower is refused with the way out, not printed at a speed it cannot fly."""
    from flightplan_gis.errors import InputError

    setup = ImagingSetup(DB.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = SurveyArea.read(PADDOCK)
    p = plan_survey(area, setup, PlanSettings(gsd_m=0.02, endurance_min=600))
    # 21.9 m footprint length less twice the 0.1 m position error, over 5 images, every 2.5 s
    assert p.speed_ms == pytest.approx((float(p.figures.footprint_along_m) - 0.2) / 5 / 2.5, abs=1e-6)
    assert p.speed_ms == pytest.approx(8.74, abs=0.01)
    with pytest.raises(InputError, match=r"slower than the 12 m/s the aircraft holds.*--min-speed"):
        plan_survey(area, setup, PlanSettings(gsd_m=0.02, min_speed_ms=12.0, endurance_min=600))
    with pytest.raises(InputError, match="above --max-speed"):
        PlanSettings(gsd_m=0.02, min_speed_ms=20.0, max_speed_ms=15.0)
