"""Every export as its target software reads it.

- KML/KMZ against the OGC KML 2.2 and Google gx schemas (``tests/data/kml22``);
- DJI WPML against the elements, nesting and order of DJI's own sample files
  (``tests/data/dji_wpml``);
- QGroundControl's Survey complex item through the rules of QGC's loader
  (SurveyComplexItem::load, TransectStyleComplexItem::_load, CameraCalc::load, CameraSpec);
- GeoPackage Z against the plan's altitudes in each frame.
"""

import json
import sqlite3
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pyogrio
import pytest
import shapely
from lxml import etree
from pyproj import Geod

from flightplan_gis.area import SurveyArea
from flightplan_gis.errors import InputError
from flightplan_gis.export import write_outputs
from flightplan_gis.export.common import LayerOptions, MissionOptions
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.terrain import Dem
from tests.conftest import ROOT, SAMPLES
from tests.helpers import ONE_FLIGHT

DATA = ROOT / "tests" / "data"
KML = "{http://www.opengis.net/kml/2.2}"


@pytest.fixture(scope="module")
def schema():
    parser = etree.XMLParser(no_network=True)
    return etree.XMLSchema(etree.parse(str(DATA / "kml22" / "kml_plus_gx.xsd"), parser))


@pytest.fixture(scope="module")
def cases(db):
    """Plans that exercise every part of the KML: flat with no home, a home and a no-fly zone
    (gaps), a DEM with terrain following, and a battery split into several flights."""
    m3e = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    paddock = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    hill = SurveyArea.read(SAMPLES / "hill_site.geojson")
    c = paddock.utm.centroid
    nofly = shapely.Point(c.x + 60, c.y).buffer(40)  # wide enough that the promise has gaps round it
    dem = Dem.open(SAMPLES / "hill_dem.tif", hill.utm, hill.utm_epsg)
    hc = hill.utm.centroid
    hlon, hlat = (float(v[0]) for v in hill.lonlat([hc.x - 200], [hc.y - 150]))
    from dataclasses import replace as _replace

    from flightplan_gis.ground_control import place

    split = plan_survey(paddock, m3e, PlanSettings(height_m=40, endurance_min=8))
    return {
        "gcps": _replace(split, ground_control=place(split)),  # the ground control folder
        "flat": plan_survey(paddock, m3e, PlanSettings(height_m=80, endurance_min=ONE_FLIGHT)),
        "home_nofly": plan_survey(
            paddock,
            m3e,
            PlanSettings(height_m=60, home_lonlat=(151.5555, -32.7382), no_fly=nofly, endurance_min=ONE_FLIGHT),
        ),
        "hill_follow": plan_survey(
            hill,
            m3e,
            PlanSettings(height_m=60, dem=dem, terrain="follow", home_lonlat=(hlon, hlat), endurance_min=ONE_FLIGHT),
        ),
        "split": split,
    }


_KML = {"k": "http://www.opengis.net/kml/2.2"}


def _kml_docs(tmp_path, plan):
    files = write_outputs(plan, tmp_path, ["kml", "kmz"])
    with zipfile.ZipFile(files[1]) as z:
        assert z.namelist() == ["doc.kml"]
        inner = z.read("doc.kml")
    return [files[0].read_bytes(), inner]


@pytest.mark.slow
@pytest.mark.parametrize("case", ["flat", "home_nofly", "hill_follow", "split", "gcps"])
def test_kml_and_kmz_valid_against_the_ogc_schema(cases, schema, case, tmp_path):
    plan = cases[case]
    if case == "home_nofly":
        assert plan.promise_gaps is not None and not plan.promise_gaps.is_empty  # the gaps folder is drawn
    if case == "split":
        assert len(plan.flights) > 1
    for data in _kml_docs(tmp_path, plan):
        doc = etree.fromstring(data, etree.XMLParser(no_network=True, huge_tree=True))
        if case == "gcps":  # a placemark a point, named as the CSV names it
            names = doc.xpath("//k:Folder[k:name='Ground control']/k:Placemark/k:name/text()", namespaces=_KML)
            assert names == [p.id for p in plan.ground_control.points]
        ok = schema.validate(doc)
        assert ok, "\n".join(f"line {e.line}: {e.message}" for e in list(schema.error_log)[:5])


@pytest.mark.slow
@pytest.mark.parametrize("case", ["flat", "home_nofly", "hill_follow", "split"])
def test_kml_home_placemark_and_lines_from_the_ground(cases, case, tmp_path):
    """No home placemark, the line started at home already at flight height, and
    single-flight plans repeated their first vertex."""
    plan = cases[case]
    root = ET.fromstring(_kml_docs(tmp_path, plan)[0])
    home = [p for p in root.iter(f"{KML}Placemark") if p.findtext(f"{KML}name") == "Home"]
    assert len(home) == 1
    hlon, hlat = map(float, home[0].findtext(f"{KML}Point/{KML}coordinates").split(",")[:2])
    assert (hlon, hlat) == pytest.approx(plan.home_lonlat, abs=1e-9)
    folder = next(f for f in root.iter(f"{KML}Folder") if f.findtext(f"{KML}name") == "Flight lines")
    lines = folder.findall(f"{KML}Placemark/{KML}LineString")
    assert len(lines) == len(plan.flights)
    ground = plan.home_ground_m if plan.home_ground_m is not None else 0.0
    for ln in lines:
        xyz = np.array([list(map(float, t.split(","))) for t in ln.findtext(f"{KML}coordinates").split()])
        for end in (xyz[0], xyz[-1]):  # take-off and landing at home, on the ground
            assert end[:2] == pytest.approx(plan.home_lonlat, abs=1e-9) and end[2] == pytest.approx(ground, abs=1e-6)
        assert np.all(np.any(np.diff(xyz, axis=0) != 0, axis=1))  # no vertex repeats the one before
        assert xyz[1:-1, 2].min() > ground + 0.5 * plan.height_m  # flown at height in between


# --- GeoPackage: Z in the chosen frame, said in the layer metadata -----------------------


@pytest.mark.slow
@pytest.mark.parametrize("frame", ["home", "amsl", "terrain"])
def test_gpkg_z_in_each_frame(cases, frame, tmp_path):
    plan = cases["hill_follow"]
    write_outputs(plan, tmp_path, ["gpkg"], LayerOptions(gpkg_frame=frame))
    f = tmp_path / "hill_site.gpkg"
    st = pyogrio.read_dataframe(f, layer="camera_stations")
    z = shapely.get_coordinates(st.geometry.values, include_z=True)[:, 2]
    expect = {
        "home": plan.stations.alt_rel_home_m,
        "amsl": plan.stations.alt_amsl_m,
        "terrain": plan.stations.height_agl_m,
    }[frame]
    assert np.abs(z - expect).max() < 1e-6
    line = pyogrio.read_dataframe(f, layer="flight_lines").geometry.iloc[0]
    inner = st[shapely.distance(st.geometry.values, shapely.Point(plan.home_xy)) > 1e-6]
    on = shapely.line_interpolate_point(line, shapely.line_locate_point(line, inner.geometry.values))
    zl = shapely.get_coordinates(on, include_z=True)[:, 2]
    zs = shapely.get_coordinates(inner.geometry.values, include_z=True)[:, 2]
    if frame != "terrain":  # above the terrain, a line's Z between vertices is not the ground's
        assert np.abs(zl - zs).max() < 0.01
    coords = shapely.get_coordinates(line, include_z=True)
    assert coords[0, 2] == pytest.approx(0.0 if frame != "amsl" else plan.home_ground_m, abs=1e-6)
    with sqlite3.connect(f) as db:
        desc = dict(db.execute("select table_name, description from gpkg_contents"))
    word = {"home": "take-off point", "amsl": "mean sea level", "terrain": "above the ground"}[frame]
    assert word in desc["camera_stations"] and word in desc["flight_lines"]


@pytest.mark.slow
def test_gpkg_amsl_frame_needs_a_dem(cases, tmp_path):
    with pytest.raises(InputError, match="--dem"):
        write_outputs(cases["flat"], tmp_path, ["gpkg"], LayerOptions(gpkg_frame="amsl"))
    assert list(tmp_path.iterdir()) == []


# --- DJI WPML -----------------------------------------------------------------------------

#: WPML fields DJI's reference documents (Cloud API, DJI WPML: template.kml and common
#: elements) that the two sample files happen not to use.
DOCUMENTED = {
    "/kml/Document/author",
    "/kml/Document/missionConfig/globalRTHHeight",
    "/kml/Document/missionConfig/takeOffRefPoint",
    "/kml/Document/missionConfig/takeOffRefPointAGLHeight",
    "/kml/Document/Folder/Placemark/waypointHeadingParam",  # template: with useGlobalHeadingParam 0
    "/kml/Document/Folder/Placemark/waypointSpeed",  # template: with useGlobalSpeed 0 (a slow stretch's)
}


def _tree(data: bytes):
    """Element paths (namespace-free) and, per parent path, its children's names in order."""
    paths, order = set(), {}

    def walk(e, p):
        t = p + "/" + e.tag.split("}")[1]
        paths.add(t)
        names = [c.tag.split("}")[1] for c in e]
        order.setdefault(t, []).append(names)
        for c in e:
            walk(c, t)

    walk(ET.fromstring(data), "")
    return paths, order


@pytest.fixture(scope="module")
def dji_samples():
    out = {}
    for kind in ("template.kml", "waylines.wpml"):
        paths, order = set(), {}
        for kmz in sorted((DATA / "dji_wpml").glob("*.kmz")):
            with zipfile.ZipFile(kmz) as z:
                p, o = _tree(z.read(f"wpmz/{kind}"))
            paths |= p
            for k, v in o.items():
                order.setdefault(k, []).extend(v)
        out[kind] = (paths, order)
    return out


def _in_order(ours: list[str], samples: list[list[str]]) -> bool:
    """Our children come in the order some sample gives the same names."""
    for names in samples:
        rank = {n: i for i, n in enumerate(dict.fromkeys(names))}
        known = [rank[n] for n in ours if n in rank]
        if known == sorted(known) and len(known) >= min(len(set(ours)), 2):
            return True
    return False


def _wpml(plan, tmp_path, **mission):
    files = write_outputs(plan, tmp_path, ["wpml"], mission=MissionOptions(**mission))
    with zipfile.ZipFile(files[0]) as z:
        assert sorted(z.namelist()) == ["wpmz/template.kml", "wpmz/waylines.wpml"]
        return {k: z.read(f"wpmz/{k}") for k in ("template.kml", "waylines.wpml")}


@pytest.mark.slow
@pytest.mark.parametrize("case", ["flat", "hill_follow"])
def test_wpml_shaped_as_djis_samples(cases, dji_samples, case, tmp_path):
    docs = _wpml(cases[case], tmp_path)
    for kind, data in docs.items():
        paths, order = _tree(data)
        s_paths, s_order = dji_samples[kind]
        extra = {p for p in paths - s_paths if not any(p == d or p.startswith(d + "/") for d in DOCUMENTED)}
        assert not extra, sorted(extra)
        # what both samples carry (every mission has it), we carry too
        core = {
            p
            for p in s_paths
            if "action" not in p
            and "payloadParam" not in p
            and "transitional" not in p.lower()
            and "waylineCoordinateSysParam/globalHeight" not in p
            and "HeadingAngleEnable" not in p
            and "PoiIndex" not in p
            and "createTime" not in p
            and "updateTime" not in p
        }
        assert core <= paths, sorted(core - paths)
        for parent, kids in order.items():
            if parent in s_order:
                assert all(_in_order(k, s_order[parent]) for k in kids), parent


@pytest.mark.slow
def test_wpml_aircraft_payload_and_take_off_point(cases, tmp_path):
    ns = {"k": KML[1:-1], "w": "http://www.dji.com/wpmz/1.0.2"}
    plan = cases["hill_follow"]
    root = ET.fromstring(_wpml(plan, tmp_path)["waylines.wpml"])
    cfg = root.find("k:Document/w:missionConfig", ns)
    # DJI Cloud API: Mavic 3 Enterprise is drone 77 sub 0, its camera payload 66
    assert [cfg.findtext(f"w:droneInfo/w:{k}", namespaces=ns) for k in ("droneEnumValue", "droneSubEnumValue")] == [
        "77",
        "0",
    ]
    assert cfg.findtext("w:payloadInfo/w:payloadEnumValue", namespaces=ns) == "66"
    lat, lon, alt = map(float, cfg.findtext("w:takeOffRefPoint", namespaces=ns).split(","))  # lat,lon,alt
    assert (lon, lat) == pytest.approx(plan.home_lonlat, abs=1e-7)
    assert alt == pytest.approx(plan.home_ground_m, abs=0.01) and alt > 50  # the DEM's ground, not 0
    # photos at equal distances, the base, from each segment's start to its end
    pms = root.findall(".//k:Folder/k:Placemark", ns)
    groups = [
        g
        for p in pms
        for g in p.findall("w:actionGroup", ns)
        if g.findtext("w:actionTrigger/w:actionTriggerType", namespaces=ns) == "multipleDistance"
    ]
    assert len(groups) == len(plan.segments)
    trig = [float(g.findtext("w:actionTrigger/w:actionTriggerParam", namespaces=ns)) for g in groups]
    assert trig == pytest.approx([float(plan.figures.base_m)] * len(groups), abs=1e-3)
    spans = [
        (
            int(g.findtext("w:actionGroupStartIndex", namespaces=ns)),
            int(g.findtext("w:actionGroupEndIndex", namespaces=ns)),
        )
        for g in groups
    ]
    assert all(a < b for a, b in spans) and all(b1 < a2 for (_, b1), (a2, _) in zip(spans, spans[1:]))
    ids = [int(e.text) for e in root.iter(f"{{{ns['w']}}}actionGroupId")]
    assert ids == list(range(len(ids)))
    # the wayline's distance, independently: geodesic legs and height changes between its waypoints
    xy = [tuple(map(float, p.findtext("k:Point/k:coordinates", namespaces=ns).split(","))) for p in pms]
    h = [float(p.findtext("w:executeHeight", namespaces=ns)) for p in pms]
    lons, lats = zip(*xy)
    _, _, d = Geod(ellps="WGS84").inv(lons[:-1], lats[:-1], lons[1:], lats[1:])
    length = float(np.sum(np.hypot(d, np.diff(h))))
    assert float(root.findtext(".//w:distance", namespaces=ns)) == pytest.approx(length, abs=0.05)
    assert float(root.findtext(".//w:duration", namespaces=ns)) >= length / plan.speed_ms


@pytest.mark.slow
def test_wpml_home_alt_and_no_ref_point_when_unknown(cases, tmp_path):
    flat = cases["flat"]
    assert b"takeOffRefPoint" not in _wpml(flat, tmp_path / "a")["waylines.wpml"]
    data = _wpml(flat, tmp_path / "b", home_alt_m=312.5)["template.kml"]
    assert b",312.50</wpml:takeOffRefPoint>" in data


def test_wpml_refuses_what_dji_pilot_cannot_fly(db, tmp_path):
    area = SurveyArea.read(SAMPLES / "football_field.geojson")
    p4 = plan_survey(area, ImagingSetup(db.get("DJI Phantom 4 RTK"), 8.8, epoch_s=3), PlanSettings(height_m=60))
    with pytest.raises(InputError, match="Phantom 4 RTK flies DJI GS RTK"):
        write_outputs(p4, tmp_path, ["kml", "wpml"])
    p1 = plan_survey(area, ImagingSetup(db.get("DJI Zenmuse P1"), 35), PlanSettings(height_m=60))
    with pytest.raises(InputError, match="--drone m300 or --drone m350"):
        write_outputs(p1, tmp_path, ["wpml"])
    with pytest.raises(InputError, match="does not carry"):
        write_outputs(p1, tmp_path, ["wpml"], mission=MissionOptions(drone="m3e"))
    assert list(tmp_path.iterdir()) == []
    root = ET.fromstring(_wpml(p1, tmp_path, drone="m350")["template.kml"])
    text = {e.tag.split("}")[1]: e.text for e in root.iter()}
    assert (text["droneEnumValue"], text["payloadEnumValue"], text["payloadSubEnumValue"]) == ("89", "50", "65535")


# --- QGroundControl: firmware, home altitude and the Survey complex item ---------------------


def _require(obj: dict, keys: dict, where: str):
    """QGC's JsonHelper::validateKeys: each required key present with its JSON type."""
    for key, kind in keys.items():
        assert key in obj, f"{where}: the following required keys are missing: {key}"
        assert isinstance(obj[key], kind) and not (kind in (int, float, (int, float)) and isinstance(obj[key], bool)), (
            f"{where}: {key} has the wrong type"
        )


NUM = (int, float)


def qgc_load_survey(item: dict) -> None:
    """The checks QGroundControl's loader makes on a Survey complex item (SurveyComplexItem::
    load and _loadV4V5, TransectStyleComplexItem::_load, CameraCalc::load, CameraSpec::load,
    MissionItem::load), written from their key lists."""
    _require(item, {"version": NUM}, "survey")
    assert 2 <= item["version"] <= 5, f"Survey items do not support version {item['version']}"
    assert item["version"] == 5  # the version QGC writes today
    _require(
        item,
        {
            "type": str,
            "complexItemType": str,
            "entryLocation": NUM,
            "angle": NUM,
            "splitConcavePolygons": bool,
            "polygon": list,
            "TransectStyleComplexItem": dict,
        },
        "survey",
    )
    assert item["type"] == "ComplexItem" and item["complexItemType"] == "survey"
    assert len(item["polygon"]) >= 3 and all(len(c) == 2 and -90 <= c[0] <= 90 for c in item["polygon"])
    t = item["TransectStyleComplexItem"]
    assert t.get("version") == 2, "TransectStyleComplexItem version not supported"
    _require(
        t,
        {
            "version": NUM,
            "TurnAroundDistance": NUM,
            "CameraTriggerInTurnAround": bool,
            "HoverAndCapture": bool,
            "Refly90Degrees": bool,
            "CameraCalc": dict,
            "VisualTransectPoints": list,
            "Items": list,
            "CameraShots": NUM,
        },
        "TransectStyleComplexItem",
    )
    for it in t["Items"]:
        _require(
            it,
            {"autoContinue": bool, "command": int, "doJumpId": int, "frame": int, "params": list, "type": str},
            "MissionItem",
        )
        assert it["type"] == "SimpleItem" and len(it["params"]) == 7
    c = t["CameraCalc"]
    assert c.get("version") == 2, "CameraCalc section version not supported"
    _require(
        c,
        {
            "CameraName": str,
            "AdjustedFootprintSide": NUM,
            "AdjustedFootprintFrontal": NUM,
            "DistanceToSurface": NUM,
            "DistanceMode": NUM,
        },
        "CameraCalc",
    )
    if c["CameraName"] != "Manual (no camera specs)":
        _require(
            c,
            {
                "ValueSetIsDistance": bool,
                "ImageDensity": NUM,
                "FrontalOverlap": NUM,
                "SideOverlap": NUM,
                "SensorWidth": NUM,
                "SensorHeight": NUM,
                "ImageWidth": NUM,
                "ImageHeight": NUM,
                "FocalLength": NUM,
                "Landscape": bool,
                "FixedOrientation": bool,
            },
            "CameraSpec",
        )
    if c["DistanceMode"] == 3:  # calculated above terrain
        _require(
            t,
            {"TerrainAdjustTolerance": NUM, "TerrainAdjustMaxClimbRate": NUM, "TerrainAdjustMaxDescentRate": NUM},
            "terrain",
        )


def _plan_file(plan, tmp_path, **kw):
    files = write_outputs(plan, tmp_path, ["qgc"], mission=MissionOptions(**kw))
    return [json.loads(f.read_text()) for f in files]


@pytest.mark.slow
@pytest.mark.parametrize("case", ["flat", "hill_follow", "split"])
def test_qgc_survey_item_loads_by_qgcs_rules(cases, case, tmp_path):
    from dataclasses import replace

    plan = cases[case]
    if plan.settings.dense_ends:  # as the command line plans for --qgc-survey: one trigger distance
        plan = plan_survey(plan.area, plan.setup, replace(plan.settings, dense_ends=False))
    frame = "amsl" if case == "hill_follow" else "home"
    for n, doc in enumerate(_plan_file(plan, tmp_path, qgc_survey=True, alt_frame=frame), start=1):
        items = doc["mission"]["items"]
        assert [i["type"] for i in items] == ["SimpleItem", "SimpleItem", "ComplexItem", "SimpleItem"]
        survey = items[2]
        qgc_load_survey(survey)
        inner = survey["TransectStyleComplexItem"]["Items"]
        # the jump ids run on through the survey's items to the return
        assert [i["doJumpId"] for i in items[:2]] + [i["doJumpId"] for i in inner] + [items[3]["doJumpId"]] == list(
            range(1, len(inner) + 4)
        )
        calc = survey["TransectStyleComplexItem"]["CameraCalc"]
        assert calc["AdjustedFootprintFrontal"] == pytest.approx(float(plan.figures.base_m), abs=1e-3)
        assert calc["AdjustedFootprintSide"] == pytest.approx(float(plan.figures.line_spacing_m), abs=1e-3)
        assert calc["DistanceToSurface"] == pytest.approx(plan.height_m)
        assert calc["Landscape"] == (plan.setup.long_side == "across")
        assert survey["angle"] == pytest.approx(plan.azimuth_deg, abs=1e-3)
        flown = plan.flights[n - 1]
        assert survey["TransectStyleComplexItem"]["CameraShots"] == flown.last - flown.first + 1
        nav = [i for i in inner if i["command"] == 16]
        assert len(nav) >= 2 * len([s for s in plan.segments if s.flight == flown.number])
        if case == "hill_follow":
            assert calc["DistanceMode"] == 3  # terrain following, AMSL altitudes from the DEM
            assert "TerrainAdjustTolerance" in survey["TransectStyleComplexItem"]


@pytest.mark.slow
def test_qgc_firmware_frames_and_home_altitude(cases, tmp_path):
    hill, flat = cases["hill_follow"], cases["flat"]
    ap = _plan_file(hill, tmp_path / "ap", firmware="ardupilot", alt_frame="terrain")[0]["mission"]
    assert ap["firmwareType"] == 3
    assert {i["frame"] for i in ap["items"] if i["command"] == 16} == {10}
    assert ap["plannedHomePosition"][2] == pytest.approx(hill.home_ground_m, abs=0.01)
    px = _plan_file(hill, tmp_path / "px", alt_frame="terrain")[0]["mission"]
    assert px["firmwareType"] == 12
    wps = [i for i in px["items"] if i["command"] == 16]
    assert {i["frame"] for i in wps} == {0} and {i["AltitudeMode"] for i in wps} == {3}
    assert all(i["params"][6] == i["AMSLAltAboveTerrain"] and i["AMSLAltAboveTerrain"] > i["Altitude"] for i in wps)
    with pytest.raises(InputError, match="PX4 flies no terrain frame"):
        _plan_file(flat, tmp_path / "no", alt_frame="terrain")
    home = _plan_file(flat, tmp_path / "h", home_alt_m=245.0)[0]["mission"]["plannedHomePosition"]
    assert home[2] == 245.0


@pytest.mark.slow
def test_cli_mission_options(tmp_path):
    base = [
        sys.executable,
        "-m",
        "flightplan_gis.cli",
        "plan",
        str(SAMPLES / "hill_site.geojson"),
        "--camera",
        "DJI Mavic 3 Enterprise",
        "--height",
        "60",
        "--endurance-min",
        "600",
        "--out",
        str(tmp_path / "o"),
    ]
    r = subprocess.run(
        base + ["--dem", str(SAMPLES / "hill_dem.tif"), "--home-alt", "100", "--format", "qgc"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "--home-alt is for plans without --dem" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
    r = subprocess.run(
        base + ["--format", "qgc,wpml", "--qgc-survey", "--firmware", "ardupilot", "--home-alt", "88"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "o" / "hill_site.plan").read_text())
    assert doc["mission"]["firmwareType"] == 3 and doc["mission"]["plannedHomePosition"][2] == 88
    assert doc["mission"]["items"][2]["complexItemType"] == "survey"


@pytest.mark.slow
def test_format_all_leaves_out_wpml_for_a_camera_dji_pilot_does_not_fly(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis.cli",
            "plan",
            str(SAMPLES / "football_field.kml"),
            "--camera",
            "Canon EOS 6D",
            "--focal",
            "24",
            "--height",
            "30",
            "--out",
            str(tmp_path),
            "--format",
            "all",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert "football_field.plan" in names and not any(n.endswith("_wpml.kmz") for n in names)
    assert "note: no DJI WPML mission written" in r.stderr and "Canon EOS 6D" in r.stderr
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis.cli",
            "plan",
            str(SAMPLES / "football_field.kml"),
            "--camera",
            "Canon EOS 6D",
            "--focal",
            "24",
            "--height",
            "30",
            "--out",
            str(tmp_path / "w"),
            "--format",
            "wpml",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "w").exists()


def test_a_home_point_far_from_the_area_is_refused_at_once(db):
    """A home 15,000 km away (LAT,LON typed as 0,0) made the planner route for minutes; it is
    a typing error, said in one line."""
    area = SurveyArea.read(SAMPLES / "football_field.kml")
    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29)
    for home, said in (
        ((0.0, 0.0), "km from the area"),  # far
        ((151.70, -32.0), "km from the area"),  # 100 km
        ((-32.894, 151.703), "wrong way round"),  # LAT and LON swapped: said so
    ):
        with pytest.raises(InputError, match=said):
            plan_survey(area, setup, PlanSettings(height_m=60, home_lonlat=home))
    near = plan_survey(area, setup, PlanSettings(height_m=60, home_lonlat=(151.70, -32.85)))  # about 5 km
    assert near.images > 0
