"""DJI Fly missions for the consumer DJI aircraft (Mini 4 Pro, Mini 5 Pro, Air 3, Air 3S), read
back with zipfile and ElementTree against what DJI Fly's own missions hold (the facts in
flightplan_gis/export/djifly.py's docstring and the guide's "DJI Fly" section in docs/guide/missions.md), flown as DJI
Fly flies them and counted independently (tests/test_as_flown.py's footprints and counter)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process
from tests.test_as_flown import flown_share

K = "{http://www.opengis.net/kml/2.2}"
W = "{http://www.uav.com/wpmz/1.0.2}"  # DJI Fly's own missions' namespace
AIRCRAFT = ["DJI Mini 4 Pro", "DJI Mini 5 Pro", "DJI Air 3", "DJI Air 3S"]


def _plan(db, name, area="paddock_with_dam.geojson", **kw):
    cam = db.get(name)
    setup = ImagingSetup(cam, cam.focal_mm[0], epoch_s=cam.default_interval_s, long_side=kw.pop("side", "across"))
    return plan_survey(SurveyArea.read(SAMPLES / area), setup, PlanSettings(**{"height_m": 80, **kw}))


def _read(path):
    with zipfile.ZipFile(path) as z:
        names = sorted(z.namelist())
        return names, ET.fromstring(z.read("wpmz/template.kml")), ET.fromstring(z.read("wpmz/waylines.wpml"))


def _text(el, tag):
    return el.findtext(f"{W}{tag}")


@pytest.mark.parametrize("name", AIRCRAFT)
def test_dji_fly_missions_as_dji_fly_writes_its_own(db, name, tmp_path):
    plan = _plan(db, name)
    files = write_outputs(plan, tmp_path, ["djifly"])
    assert files and all(f.name.endswith("_djifly.kmz") for f in files)
    photos = 0
    for f in files:
        names, template, waylines = _read(f)
        assert names == ["wpmz/template.kml", "wpmz/waylines.wpml"]
        assert _text(template.find(f"{K}Document"), "author") == "fly"
        for doc in (template, waylines):
            cfg = doc.find(f"{K}Document/{W}missionConfig")
            drone = cfg.find(f"{W}droneInfo")
            assert (_text(drone, "droneEnumValue"), _text(drone, "droneSubEnumValue")) == ("68", "0")
            assert cfg.find(f"{W}payloadInfo") is None  # DJI Fly's own missions carry none
            assert _text(cfg, "finishAction") == "goHome" and _text(cfg, "flyToWaylineMode") == "safely"
        folder = waylines.find(f"{K}Document/{K}Folder")
        assert _text(folder, "executeHeightMode") == "relativeToStartPoint"
        pms = folder.findall(f"{K}Placemark")
        assert 2 <= len(pms) <= 99  # the waypoint budget of a mission
        assert [int(_text(p, "index")) for p in pms] == list(range(len(pms)))
        triggers = [e.text for e in waylines.iter(f"{W}actionTriggerType")]
        assert set(triggers) == {"reachPoint"}  # the only trigger DJI Fly runs
        assert {e.text for e in waylines.iter(f"{W}waypointTurnMode")} == {"toPointAndStopWithDiscontinuityCurvature"}
        assert {e.text for e in waylines.iter(f"{W}useStraightLine")} == {"1"}
        assert max(float(e.text) for e in waylines.iter(f"{W}waypointSpeed")) <= 12.0  # the RC 2's limit
        # the gimbal at nadir at the first waypoint, before any photo
        funcs = [a.findtext(f"{W}actionActuatorFunc") for a in pms[0].iter(f"{W}action")]
        assert funcs[0] == "gimbalRotate" and "takePhoto" not in funcs
        assert pms[0].findtext(f".//{W}gimbalPitchRotateAngle") == "-90"
        ids = [int(e.text) for e in waylines.iter(f"{W}actionId")]
        assert ids == list(range(1, len(ids) + 1))
        photos += sum(1 for a in waylines.iter(f"{W}actionActuatorFunc") if a.text == "takePhoto")
    assert photos == plan.images  # a photo at every station, nowhere else


def test_every_photo_is_at_its_station_and_the_promise_holds_as_flown(db, tmp_path):
    from flightplan_gis.flown import fly_file

    plan = _plan(db, "DJI Mini 4 Pro")
    files = write_outputs(plan, tmp_path, ["djifly"])
    flown = [fly_file(f) for f in files]
    lon = np.concatenate([f.lon for f in flown])
    lat = np.concatenate([f.lat for f in flown])
    assert len(lon) == plan.images
    _, _, d = Geod(ellps="WGS84").inv(lon, lat, plan.stations.lon, plan.stations.lat)
    assert np.max(np.abs(d)) < 0.01
    share, photos = flown_share(plan, files)
    assert share >= 0.999 and photos == plan.images


@pytest.mark.slow
def test_a_turned_camera_and_a_crosshatch_keep_it_too(db, tmp_path):
    along = _plan(db, "DJI Mini 5 Pro", side="along")
    assert flown_share(along, write_outputs(along, tmp_path / "along", ["djifly"]))[0] >= 0.999
    cross = _plan(db, "DJI Air 3S", area="quarry_l_shape.geojson", crosshatch=True)
    assert flown_share(cross, write_outputs(cross, tmp_path / "cross", ["djifly"]))[0] >= 0.999


def test_each_file_is_within_one_battery(db, tmp_path):
    """A battery's flight of more than 99 waypoints is cut into parts of whole runs; no part
    mixes two flights."""
    plan = _plan(db, "DJI Mini 4 Pro", height_m=40, endurance_min=10)
    assert len(plan.flights) > 1
    files = write_outputs(plan, tmp_path, ["djifly"])
    tags = {f.name.split("_djifly")[0].split("paddock_with_dam")[1] for f in files}
    assert {t.split("_p")[0] for t in tags} == {f"_f{fl.number}" for fl in plan.flights}
    assert len(files) > len(plan.flights)  # some flight needed parts


def test_dji_fly_is_refused_for_other_cameras_and_left_out_of_all(db, tmp_path):
    plan = _plan(db, "DJI Mavic 3 Enterprise")
    with pytest.raises(InputError, match="DJI Fly missions are for the cameras of its aircraft"):
        write_outputs(plan, tmp_path / "x", ["djifly"])
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())
    r = flightplan_in_process(
        "plan",
        str(SAMPLES / "football_field.geojson"),
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        "60",
        "--out",
        str(tmp_path / "all"),
        "--format",
        "all",
    )
    assert r.returncode == 0 and "no DJI Fly mission written" in r.stderr
    assert not list((tmp_path / "all").glob("*_djifly.kmz")) and list((tmp_path / "all").glob("*_wpml.kmz"))
    bad = flightplan_in_process(
        "plan", str(SAMPLES / "football_field.geojson"), "--camera", "Canon EOS 6D", "--focal", "24",
        "--height", "30", "--out", str(tmp_path / "bad"), "--format", "djifly",
    )  # fmt: skip
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "DJI Fly" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_the_command_line_prints_the_promise_as_dji_fly_flies_it(tmp_path):
    r = flightplan_in_process(
        "plan", str(SAMPLES / "football_field.geojson"), "--camera", "DJI Mini 4 Pro", "--height", "50",
        "--out", str(tmp_path), "--format", "djifly", "--outside-weight", "0",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("As flown      DJI Fly"))
    assert "100.0 %" in line


def test_the_same_plan_gives_the_same_bytes(db, tmp_path):
    plan = _plan(db, "DJI Air 3")
    a = write_outputs(plan, tmp_path / "a", ["djifly"])
    b = write_outputs(plan, tmp_path / "b", ["djifly"])
    assert [f.name for f in a] == [f.name for f in b] and all(x.read_bytes() == y.read_bytes() for x, y in zip(a, b))
