"""Runs joined along their line in the MAVLink missions: where a line's run goes on at
another base (dense line ends, the ground fit's narrowed stretches), the ``.plan`` and the WPL
keep the trigger on and change its distance, so a line is switched off once. Read from the
written files (the items as QGroundControl and ArduPilot load them), and flown as PX4 and
ArduPilot fly them (``tests.test_as_flown``), with the camera held to its trigger interval."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest

from flightplan_gis.area import SurveyArea
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import PX4_STYLE, Do, mission_items
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import pipeline, run_ends
from tests.conftest import SAMPLES

TRIGG_DIST, WAYPOINT = 206, 16


@pytest.fixture(scope="module")
def drawn(db):
    setup = ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    # the lines in the order that flies every end stretch slid in off the lattice last on its
    # line (flown first, a slid stretch's gap is wider than its own base and narrower than the
    # next run's: the runs are stopped and started)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "WEAVE", False)
        # and the line across the dam one line, as it was laid out when this order was read
        # (its inner stretch kept: flown apart, its pieces change the order)
        mp.setattr(run_ends, "INNER_STRETCHES", False)
        return plan_survey(area, setup, PlanSettings(gsd_m=0.02, dense_ends=True))


def _plan_items(plan, folder):
    write_outputs(plan, folder, ["qgc"])
    (path,) = folder.glob("*.plan")
    return json.loads(path.read_text())["mission"]["items"]


def test_a_line_drawn_in_at_its_ends_is_switched_off_once(drawn, tmp_path):
    items = _plan_items(drawn, tmp_path)
    trig = [it["params"][0] for it in items if it["command"] == TRIGG_DIST]
    lines = {s.line for s in drawn.segments}
    assert len(drawn.segments) > len(lines)  # lines of several runs: the case this is about
    assert trig.count(0) == len(lines)  # one switch-off a line, at its end
    # every run switched on at its own distance, each a photo at once that restarts the count
    on = [it for it in items if it["command"] == TRIGG_DIST and it["params"][0] > 0]
    assert len(on) == len(drawn.segments)
    assert all(it["params"][2] == 1 for it in on)
    assert len({round(p, 2) for p in trig if p > 0}) >= 2


def test_joined_runs_take_fewer_items_than_runs_stopped_and_started(drawn):
    joined = mission_items(drawn, 1, PX4_STYLE)
    apart = mission_items(drawn, 1, replace(PX4_STYLE, joins=False))
    n_lines = len({s.line for s in drawn.segments})
    # stopped and started: a switch-off, an approach and its speed at every run's end
    assert sum(it.do is Do.TRIGGER_OFF for it in apart) == len(drawn.segments)
    assert sum(it.do is Do.TRIGGER_OFF for it in joined) == n_lines
    assert len(joined) < len(apart) - 2 * (len(drawn.segments) - n_lines)


@pytest.mark.slow
def test_joined_runs_keep_the_promise_as_flown(drawn, tmp_path):
    from tests.test_as_flown import assert_kept_as_flown

    assert_kept_as_flown(drawn, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("accept", [0.0, 0.7, 2.0])
def test_joined_runs_keep_it_at_any_acceptance_radius_up_to_the_overrun(drawn, accept, tmp_path):
    """A waypoint counted reached up to its acceptance radius before it (ArduPilot's
    WPNAV_RADIUS, 2 m by default): the switch at a run's last station comes that much early,
    and the promise holds at any radius up to the 2 m overrun."""
    from tests.test_as_flown import flown_share, written_missions

    for fw in ("px4", "ardupilot"):
        files = written_missions(drawn, tmp_path / fw, fw, ["qgc"])[".plan"]
        share, _ = flown_share(drawn, files, accept_m=accept)
        assert share >= 0.999, (fw, accept, share)


def test_px4_gets_no_condition_yaw_and_the_simulator_knows_px4_rejects_one(db, tmp_path):
    """PX4 rejects a mission with a MAV_CMD_CONDITION_YAW in it (its navigator's
    FeasibilityChecker lists the commands it flies, and CONDITION_YAW is not one): a plan that
    turns the aircraft to its track writes PX4 each waypoint's yaw (param 4) and no
    CONDITION_YAW, ArduPilot a CONDITION_YAW after each waypoint; a PX4 file with one takes no
    photo as flown."""
    from flightplan_gis.export.common import MissionOptions
    from flightplan_gis.flown import fly_file

    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29, epoch_s=2.5, long_side="along")
    plan = plan_survey(SurveyArea.read(SAMPLES / "football_field.geojson"), setup, PlanSettings(height_m=40))
    px4 = _plan_items(plan, tmp_path / "px4")
    assert not [it for it in px4 if it["command"] == 115]
    assert all(it["params"][3] is not None for it in px4 if it["command"] == WAYPOINT)
    write_outputs(plan, tmp_path / "ap", ["qgc"], mission=MissionOptions(firmware="ardupilot"))
    (ap,) = (tmp_path / "ap").glob("*.plan")
    assert [it for it in json.loads(ap.read_text())["mission"]["items"] if it["command"] == 115]
    # the ArduPilot items under PX4's name: rejected on upload, no photo
    (f,) = (tmp_path / "px4").glob("*.plan")
    assert len(fly_file(f)) >= plan.images
    doc = json.loads(ap.read_text())
    doc["mission"]["firmwareType"] = json.loads(f.read_text())["mission"]["firmwareType"]
    f.write_text(json.dumps(doc))
    flown = fly_file(f)
    assert len(flown) == 0 and any("PX4 rejects the mission" in n for n in flown.notes)
