"""The QGIS plugin inside QGIS itself: these tests run inside ``qgis_process.bin`` (pytest
started by the harness plugin tests/qgis/flightplan_tests, see ``python -m tests.qgis.apps
suite``), in a fresh profile where the plugin was installed from its ZIP and its packages by
its own 'Install dependencies', so QGIS's GEOS, PROJ and GDAL are loaded the way QGIS loads
them. Never in the project's venv, nor in a bare /usr/bin/python3.

Skipped with the reason outside QGIS; under CI=true that is a failure instead, so CI never
passes without having run them.
"""

import os
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import SAMPLES

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def _skip_or_fail(reason):
    if os.environ.get("CI") == "true":
        pytest.fail("CI=true: QGIS plugin tests may not be skipped: " + reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def qgis():
    """The running QGIS, with the plugin as QGIS loaded it from the profile."""
    try:
        import qgis.utils
        from qgis.core import QgsApplication
    except Exception as exc:
        _skip_or_fail(f"not inside QGIS ({exc}); make test runs these inside qgis_process.bin")
    app = QgsApplication.instance()
    if app is None or "flightplan_qgis" not in qgis.utils.plugins:
        _skip_or_fail(
            "the plugin is not loaded by a QGIS executable; make test runs these inside "
            "qgis_process.bin (python -m tests.qgis.apps suite)"
        )
    import flightplan_gis
    import flightplan_qgis

    home = os.path.realpath(qgis.utils.home_plugin_path)
    assert os.path.realpath(flightplan_qgis.__file__).startswith(home + os.sep)  # from the ZIP, in the profile
    assert os.path.realpath(flightplan_gis.__file__).startswith(os.path.join(home, "flightplan_qgis", "lib"))
    yield app


def test_provider_and_algorithms_registered(qgis):
    from qgis.core import QgsApplication

    reg = QgsApplication.processingRegistry()
    prov = reg.providerById("flightplan")
    assert prov is not None
    ids = sorted(a.id() for a in prov.algorithms())
    assert ids == [
        "flightplan:check_photos",
        "flightplan:flight_options",
        "flightplan:georef_budget",
        "flightplan:install_dependencies",
        "flightplan:plan_corridor",
        "flightplan:plan_survey",
        "flightplan:survey_report",
    ]


def recording_feedback():
    """A Processing feedback that keeps what the algorithm logs: ``infos`` and ``warnings``."""
    from qgis.core import QgsProcessingFeedback

    class Log(QgsProcessingFeedback):
        def __init__(self):
            super().__init__()
            self.infos, self.warnings = [], []

        def pushInfo(self, text):
            self.infos.append(text)

        def pushWarning(self, text):
            self.warnings.append(text)

    return Log()


def read_layer(path):
    """A layer's attributes as columns (QGIS's own reader: these tests run in QGIS's Python)."""
    from qgis.core import QgsVectorLayer

    layer = QgsVectorLayer(str(path), "read", "ogr")
    assert layer.isValid(), path
    names = [f.name() for f in layer.fields()]
    rows = [f.attributes() for f in layer.getFeatures()]
    cols = {n: [r[i] for r in rows] for i, n in enumerate(names)}
    return cols, len(rows)


def write_layer(features, path, crs="EPSG:4326"):
    """Polygons (shapely, lon/lat) with a name into a GeoPackage, through QGIS."""
    from qgis.core import (
        QgsCoordinateTransformContext,
        QgsFeature,
        QgsField,
        QgsFields,
        QgsGeometry,
        QgsVectorFileWriter,
        QgsVectorLayer,
    )
    from qgis.PyQt.QtCore import QVariant

    mem = QgsVectorLayer(f"MultiPolygon?crs={crs}", "w", "memory")
    fields = QgsFields()
    fields.append(QgsField("name", QVariant.String))
    mem.dataProvider().addAttributes(fields.toList())
    mem.updateFields()
    feats = []
    for name, geom in features:
        f = QgsFeature(mem.fields())
        f.setGeometry(QgsGeometry.fromWkt(geom.wkt))
        f.setAttributes([name])
        feats.append(f)
    mem.dataProvider().addFeatures(feats)
    opts = QgsVectorFileWriter.SaveVectorOptions()
    opts.driverName = "GPKG"
    err = QgsVectorFileWriter.writeAsVectorFormatV3(mem, str(path), QgsCoordinateTransformContext(), opts)
    assert err[0] == QgsVectorFileWriter.NoError, err
    return path


def _run_plan(layer, tmp_path, tag, **extra):
    import processing

    params = {
        "INPUT": layer,
        "CAMERA": "Canon EOS 6D",
        "FOCAL_MM": 24,
        "HEIGHT_M": 30,
        "FORWARD_OVERLAP": 80,
        "SIDE_OVERLAP": 60,
        "EPOCH_S": 2,
        "LONG_SIDE": 0,
        "OUTPUT_STATIONS": str(tmp_path / f"{tag}_st.gpkg"),
        "OUTPUT_FOOTPRINTS": str(tmp_path / f"{tag}_fp.gpkg"),
        "OUTPUT_LINES": str(tmp_path / f"{tag}_ln.gpkg"),
    }
    params.update(extra)
    return processing.run("flightplan:plan_survey", params)


@pytest.mark.parametrize("name", ["football_field", "quarry_l_shape", "paddock_with_dam"])
def test_plan_survey_equals_the_library(qgis, name, tmp_path, db):
    from qgis.core import QgsVectorLayer

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    layer = QgsVectorLayer(str(SAMPLES / f"{name}.geojson"), name, "ogr")
    assert layer.isValid()
    res = _run_plan(layer, tmp_path, name)
    plan = plan_survey(
        SurveyArea.read(SAMPLES / f"{name}.geojson"),
        ImagingSetup(db.get("Canon EOS 6D"), 24),
        PlanSettings(height_m=30, long_side="auto"),
    )  # LONG_SIDE 0: auto
    st, n = read_layer(res["OUTPUT_STATIONS"])
    assert n == plan.images == res["IMAGES"]
    assert list(st["seq"]) == list(plan.stations.seq)
    for col in ("seq", "strip", "flight", "lon", "lat", "height_agl_m", "alt_rel_home_m", "heading_deg", "gsd_cm"):
        assert col in st
    assert np.allclose(st["lon"], plan.stations.lon, atol=1e-9)
    assert np.allclose(st["strip"], plan.stations.strip)
    assert read_layer(res["OUTPUT_FOOTPRINTS"])[1] == plan.images
    assert read_layer(res["OUTPUT_LINES"])[1] == len(plan.flights)


def test_projected_layer_plans_like_its_wgs84_copy(qgis, tmp_path):
    import shapely
    from pyproj import Transformer
    from qgis.core import QgsVectorLayer

    from flightplan_gis.area import SurveyArea

    quarry = SurveyArea.read(SAMPLES / "quarry_l_shape.geojson").wgs84
    t = Transformer.from_crs(4326, 28356, always_xy=True)
    mga = shapely.transform(quarry, lambda xy: np.column_stack(t.transform(xy[:, 0], xy[:, 1])))
    write_layer([("quarry", mga)], tmp_path / "mga.gpkg", crs="EPSG:28356")
    a = _run_plan(QgsVectorLayer(str(SAMPLES / "quarry_l_shape.geojson"), "wgs", "ogr"), tmp_path, "wgs")
    b = _run_plan(QgsVectorLayer(str(tmp_path / "mga.gpkg"), "mga", "ogr"), tmp_path, "mga")
    assert a["IMAGES"] == b["IMAGES"] and a["STRIPS"] == b["STRIPS"]
    sa, sb = read_layer(a["OUTPUT_STATIONS"])[0], read_layer(b["OUTPUT_STATIONS"])[0]
    assert np.allclose(sa["lon"], sb["lon"], atol=1e-6) and np.allclose(sa["lat"], sb["lat"], atol=1e-6)


def test_a_projected_layers_straight_edges_stay_straight_in_its_crs(qgis, tmp_path):
    """An 8 km straight edge in SWEREF99 TM: the plugin's survey area, read by QGIS from a
    layer in that CRS, follows the edge as the library reads the file (pyproj's points of
    the edge, within a centimetre), not the edge re-drawn straight in lon/lat (13-57 m off)."""
    import shapely
    from pyproj import Transformer
    from qgis.core import QgsVectorLayer
    from shapely.geometry import Polygon

    x, y = Transformer.from_crs(4326, 3006, always_xy=True).transform(15.0, 60.0)
    a = np.radians(20.0)
    d, n = np.array([np.cos(a), np.sin(a)]) * 8_000.0, np.array([-np.sin(a), np.cos(a)]) * 300.0
    p0 = np.array([x, y]) - d / 2
    corners = [p0, p0 + d, p0 + d + n, p0 + n]
    write_layer([("block", Polygon(corners))], tmp_path / "sweref.gpkg", crs="EPSG:3006")
    res = _run_plan(
        QgsVectorLayer(str(tmp_path / "sweref.gpkg"), "sweref", "ogr"), tmp_path, "sweref",
        CAMERA="DJI Mavic 3 Enterprise", FOCAL_MM=12.29, HEIGHT_M=120,
        OUTPUT_AREA=str(tmp_path / "sweref_area.gpkg"),
    )  # fmt: skip
    layer = QgsVectorLayer(str(res["OUTPUT_AREA"]), "area", "ogr")
    epsg = int(layer.crs().authid().split(":")[1])
    outline = shapely.from_wkb(bytes(next(layer.getFeatures()).geometry().asWkb()))
    t = np.linspace(0.0, 1.0, 301)[:, None]
    pts = np.vstack([c0 + t * (c1 - c0) for c0, c1 in zip(corners, corners[1:] + corners[:1])])
    ux, uy = Transformer.from_crs(3006, epsg, always_xy=True).transform(pts[:, 0], pts[:, 1])
    assert float(shapely.distance(shapely.points(ux, uy), outline.boundary).max()) < 0.01


def test_dji_fly_missions_by_the_command_lines_rule(qgis, tmp_path, db):
    """The dialog's default formats with a DJI Fly aircraft: its DJI Fly missions, and no WPML
    (DJI Pilot 2 does not fly it), as the command line writes them."""
    import zipfile

    from qgis.core import QgsVectorLayer

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.export import write_outputs
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    layer = QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "p", "ogr")
    cam = db.get("DJI Mini 4 Pro")
    _run_plan(
        layer, tmp_path, "fly", CAMERA="DJI Mini 4 Pro", FOCAL_MM=cam.focal_mm[0], HEIGHT_M=80, EPOCH_S=2,
        OUTPUT_MISSION_DIR=str(tmp_path / "fly"),
    )  # fmt: skip
    got = sorted((tmp_path / "fly").glob("*_djifly.kmz"))
    assert got and not list((tmp_path / "fly").glob("*_wpml.kmz"))
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "paddock_with_dam.geojson"),
        ImagingSetup(cam, cam.focal_mm[0], epoch_s=2, long_side="along"),
        PlanSettings(height_m=80, long_side="along"),
    )
    want = write_outputs(plan, tmp_path / "cli", ["djifly"])
    assert len(got) == len(want) > 1  # the parts of at most 99 waypoints, as the command line cuts them
    for a, b in zip(got, want):
        with zipfile.ZipFile(a) as za, zipfile.ZipFile(b) as zb:
            assert za.read("wpmz/waylines.wpml") == zb.read("wpmz/waylines.wpml")


def test_mission_files_and_bad_input(qgis, tmp_path):
    from qgis.core import QgsProcessingException, QgsVectorLayer

    layer = QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr")
    _run_plan(layer, tmp_path, "m", OUTPUT_MISSION_DIR=str(tmp_path / "missions"), MISSION_FORMATS=[0, 1])  # qgc, wpl
    assert sorted(p.name for p in (tmp_path / "missions").iterdir()) == ["ff.plan", "ff.waypoints"]
    # the default formats with a camera DJI Pilot 2 does not fly: all but WPML, and a warning says why
    from qgis.core import QgsProcessingFeedback

    class Log(QgsProcessingFeedback):
        warnings = []

        def pushWarning(self, text):
            self.warnings.append(text)

    import processing

    log = Log()
    params = {
        "INPUT": layer,
        "CAMERA": "Canon EOS 6D",
        "FOCAL_MM": 24,
        "HEIGHT_M": 30,
        "OUTPUT_STATIONS": "memory:",
        "OUTPUT_FOOTPRINTS": "memory:",
        "OUTPUT_LINES": "memory:",
        "OUTPUT_MISSION_DIR": str(tmp_path / "all"),
    }
    processing.run("flightplan:plan_survey", params, feedback=log)
    assert sorted(p.name for p in (tmp_path / "all").iterdir()) == ["ff.plan", "ff.waypoints", "ff_litchi.csv"]
    assert any("No DJI WPML mission" in w and "Canon EOS 6D" in w for w in log.warnings)
    # the library's message in the dialog's words: its labels, no command-line flag
    with pytest.raises(QgsProcessingException, match="exactly one of 'Flying height' and 'Ground pixel size'"):
        _run_plan(layer, tmp_path, "bad", HEIGHT_M=None)


def test_flight_options_and_georef(qgis, tmp_path):
    import processing
    from qgis.core import QgsVectorLayer

    layer = QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr")
    res = processing.run(
        "flightplan:flight_options",
        {
            "INPUT": layer,
            "CAMERA": "Canon EOS 6D",
            "FOCAL_MM": 24,
            "EPOCH_S": 2,
            "MIN_HEIGHT_M": 20,
            "OUTPUT": str(tmp_path / "opt.gpkg"),
            "OUTPUT_HTML": str(tmp_path / "opt.html"),
        },
    )
    rows, _ = read_layer(res["OUTPUT"])
    assert list(rows["height_m"]) == [20, 25, 30, 35, 40, 45, 50, 55]
    assert "images" in rows and (tmp_path / "opt.html").read_text().count("<tr>") == 9
    g = processing.run(
        "flightplan:georef_budget",
        {
            "HEIGHT_M": 50,
            "SPEED_MS": 5,
            "GNSS_H_M": 0,
            "GNSS_V_M": 0,
            "ROLL_PITCH_DEG": 0,
            "YAW_DEG": 0,
            "SYNC_MS": 100,
            "CAMERA": "Canon EOS 6D",
            "FOCAL_MM": 24,
        },
    )
    assert g["SYNC_M"] == pytest.approx(0.5)  # Wade 2014 section 2.4.2


def test_missing_dependency_leaves_only_the_installer(qgis, monkeypatch):
    """With a package missing the provider offers install_dependencies, and each algorithm
    in its place says what to install (``qgis_process run`` too, not "Algorithm not found");
    once it is there, a refresh registers every algorithm, without a restart."""
    from qgis.core import QgsApplication

    from flightplan_qgis import deps

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    monkeypatch.setitem(deps.PACKAGES, "no_such_module_xyz", ("no-such-module-xyz", "planning"))
    monkeypatch.setattr(deps, "REQUIRED", deps.REQUIRED + ("no_such_module_xyz",))
    assert deps.missing() == ["no-such-module-xyz"]
    assert "Install dependencies" in deps.install_hint(deps.missing())
    assert "--target" in deps.pip_command(deps.missing()) and "--no-deps" in deps.pip_command(deps.missing())
    import processing
    from qgis.core import QgsProcessingException

    try:
        prov.refreshAlgorithms()
        # the installer, and each algorithm standing in its place with what to install
        ids = {a.id() for a in prov.algorithms()}
        assert {"flightplan:install_dependencies", "flightplan:plan_survey"} <= ids and len(ids) == 7
        with pytest.raises(QgsProcessingException, match="no-such-module-xyz.*Install dependencies"):
            processing.run("flightplan:plan_survey", {})
        assert "install dependencies first" in prov.algorithm("plan_survey").displayName()
    finally:  # the real algorithms back for the other tests, whatever happened here
        monkeypatch.undo()
        prov.refreshAlgorithms()
    assert len(prov.algorithms()) == 7
    assert not any("install dependencies first" in a.displayName() for a in prov.algorithms())


def test_selected_features_only(qgis, tmp_path, db):
    from qgis.core import QgsProcessingFeatureSourceDefinition, QgsProject, QgsVectorLayer

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    write_layer(
        [
            ("football_field", SurveyArea.read(SAMPLES / "football_field.geojson").wgs84),
            ("quarry_l_shape", SurveyArea.read(SAMPLES / "quarry_l_shape.geojson").wgs84),
        ],
        tmp_path / "both.gpkg",
    )
    layer = QgsVectorLayer(str(tmp_path / "both.gpkg"), "both", "ogr")
    QgsProject.instance().addMapLayer(layer)
    first = next(f.id() for f in layer.getFeatures() if f["name"] == "football_field")
    layer.selectByIds([first])
    src = QgsProcessingFeatureSourceDefinition(layer.id(), selectedFeaturesOnly=True)
    res = _run_plan(src, tmp_path, "sel")
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "football_field.geojson"),
        ImagingSetup(db.get("Canon EOS 6D"), 24),
        PlanSettings(height_m=30, long_side="auto"),
    )  # LONG_SIDE 0: auto
    assert res["IMAGES"] == plan.images
    everything = _run_plan(layer, tmp_path, "all")
    assert everything["IMAGES"] > plan.images
    QgsProject.instance().removeMapLayer(layer.id())


def test_cancel_reports_cancelled_not_an_empty_success(qgis, tmp_path):
    """Cancelling stops the run inside the planner (its cancel hook) and reports it as
    cancelled; the run wrote nothing."""
    import processing
    from qgis.core import QgsProcessingException, QgsProcessingFeedback, QgsVectorLayer

    class CancelDuringPlanning(QgsProcessingFeedback):
        calls = 0

        def isCanceled(self):
            self.calls += 1
            return self.calls > 3  # after the layer was read: inside plan_survey

    layer = QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "p", "ogr")
    params = {
        "INPUT": layer,
        "CAMERA": "Canon EOS 6D",
        "FOCAL_MM": 24,
        "HEIGHT_M": 30,
        "OUTPUT_STATIONS": str(tmp_path / "st.gpkg"),
        "OUTPUT_FOOTPRINTS": str(tmp_path / "fp.gpkg"),
        "OUTPUT_LINES": str(tmp_path / "ln.gpkg"),
        "OUTPUT_MISSION_DIR": str(tmp_path / "m"),
    }
    with pytest.raises(QgsProcessingException, match="cancelled during"):
        processing.run("flightplan:plan_survey", params, feedback=CancelDuringPlanning())
    assert not (tmp_path / "m").exists()


def test_the_plugin_path_needs_no_gdal_python_stack(qgis, tmp_path, monkeypatch):
    """Inside QGIS the plugin reads and writes through QGIS and plans with the core: with
    geopandas, pandas, pyogrio, fiona, rasterio and matplotlib made unimportable, plan_survey
    runs on a sample and writes its sinks and mission files."""
    import importlib.abc

    import processing
    from qgis.core import QgsVectorLayer

    blocked = ("geopandas", "pandas", "pyogrio", "fiona", "rasterio", "matplotlib")

    class Block(importlib.abc.MetaPathFinder):
        tried = []

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in blocked:
                self.tried.append(name)
                raise ImportError(f"{name} is blocked by the test")
            return None

    for name in [m for m in sys.modules if m.split(".")[0] in blocked]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setattr(sys, "meta_path", [Block()] + sys.meta_path)
    layer = QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr")
    res = processing.run(
        "flightplan:plan_survey",
        {
            "INPUT": layer,
            "CAMERA": "Canon EOS 6D",
            "FOCAL_MM": 24,
            "HEIGHT_M": 30,
            "OUTPUT_STATIONS": "memory:",
            "OUTPUT_FOOTPRINTS": "memory:",
            "OUTPUT_LINES": "memory:",
            "OUTPUT_MISSION_DIR": str(tmp_path / "missions"),
            "MISSION_FORMATS": [0, 1, 2],
        },
    )
    assert res["IMAGES"] > 50 and Block.tried == []
    assert sorted(p.name for p in (tmp_path / "missions").iterdir()) == ["ff.plan", "ff.waypoints", "ff_litchi.csv"]


def test_invalid_polygon_then_a_valid_run(qgis, tmp_path):
    """After a layer with an invalid polygon the next run segfaulted QGIS 3.22. Now the
    library's one-line reason comes back in the dialog's words, the next run plans, and
    'Repair invalid polygons' plans the bow-tie itself."""
    from qgis.core import QgsProcessingException, QgsVectorLayer

    bowtie = tmp_path / "bowtie.geojson"
    bowtie.write_text(
        '{"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, '
        '"geometry": {"type": "Polygon", "coordinates": [[[151.70, -32.89], [151.703, -32.893], '
        "[151.703, -32.89], [151.70, -32.893], [151.70, -32.89]]]}}]}"
    )
    bad = QgsVectorLayer(str(bowtie), "bowtie", "ogr")
    with pytest.raises(QgsProcessingException) as err:
        _run_plan(bad, tmp_path, "bad")
    text = str(err.value)
    assert "not valid" in text and "'Repair invalid polygons'" in text and "--repair" not in text
    ok = _run_plan(QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr"), tmp_path, "ok")
    assert ok["IMAGES"] > 0
    fixed = _run_plan(bad, tmp_path, "fixed", REPAIR=True)
    assert fixed["IMAGES"] > 0


def test_outputs_load_styled_and_named_after_the_area(qgis, tmp_path):
    """Loaded into the project, each output carries the plugin's style and the area's name."""
    import processing
    from qgis.core import QgsArrowSymbolLayer, QgsProject, QgsVectorLayer

    layer = QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "paddock_with_dam", "ogr")
    processing.runAndLoadResults(
        "flightplan:plan_survey",
        {
            "INPUT": layer,
            "CAMERA": "Canon EOS 6D",
            "FOCAL_MM": 24,
            "HEIGHT_M": 40,
            "OUTPUT_STATIONS": "TEMPORARY_OUTPUT",
            "OUTPUT_FOOTPRINTS": "TEMPORARY_OUTPUT",
            "OUTPUT_LINES": "TEMPORARY_OUTPUT",
        },
    )
    project = QgsProject.instance()
    fp = project.mapLayersByName("Footprints – paddock_with_dam")
    st = project.mapLayersByName("Camera stations – paddock_with_dam")
    ln = project.mapLayersByName("Flight lines – paddock_with_dam")
    assert len(fp) == len(st) == len(ln) == 1
    fill = fp[0].renderer().symbol()
    assert fill.color().alpha() == 0 and fill.symbolLayer(0).strokeColor().alpha() < 255  # translucent outline
    assert st[0].labelsEnabled() and st[0].labeling().settings().fieldName == "seq"
    assert isinstance(ln[0].renderer().symbol().symbolLayer(0), QgsArrowSymbolLayer)
    for lyr in fp + st + ln:
        project.removeMapLayer(lyr.id())


def test_plan_corridor_equals_the_library(qgis, tmp_path, db):
    """A corridor from a line layer and a width, as the library plans it."""
    import json

    import processing
    import shapely
    from qgis.core import QgsVectorLayer

    from flightplan_gis.corridor import corridor_area
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    path = SAMPLES / "road_centreline.geojson"
    layer = QgsVectorLayer(str(path), "road", "ogr")
    assert layer.isValid()
    log = recording_feedback()
    res = processing.run(
        "flightplan:plan_corridor",
        {
            "INPUT": layer,
            "CORRIDOR_WIDTH_M": 80,
            "CAMERA": "DJI Mavic 3 Enterprise",
            "HEIGHT_M": 80,
            "LONG_SIDE": 2,  # across
            "OUTPUT_STATIONS": str(tmp_path / "c_st.gpkg"),
            "OUTPUT_FOOTPRINTS": str(tmp_path / "c_fp.gpkg"),
            "OUTPUT_LINES": str(tmp_path / "c_ln.gpkg"),
        },
        feedback=log,
    )
    line = shapely.from_geojson(json.dumps(json.loads(path.read_text())["features"][0]["geometry"]))
    area, cor = corridor_area(line, 80.0, "road")
    plan = plan_survey(
        area,
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=80, long_side="across", corridor=cor),
    )
    st, n = read_layer(res["OUTPUT_STATIONS"])
    assert n == plan.images == res["IMAGES"] and res["STRIPS"] == plan.strips == 2
    # the log has the command line's summary in the dialog's words: the promise, the lower
    # bound, the corridor's note, the battery's ("'Battery endurance' to change it")
    from flightplan_gis.fields import Shell
    from flightplan_gis.summary_text import summary_lines

    said = "\n".join(log.infos)
    for line in summary_lines(plan, warnings=False, shell=Shell.DIALOG):
        assert line in said, line
    assert "a corridor 80 m wide" in said and "Lower bound" in said
    assert "('Battery endurance' to change it)" in said and "--endurance-min" not in said
    assert np.allclose(st["lon"], plan.stations.lon, atol=1e-9)
    assert list(st["strip"]) == list(plan.stations.strip)
    assert plan.coverage.promised == 1.0


def _hill_dem_by_gdal():
    """The hill sample's whole DEM, read here with QGIS's GDAL (the plugin reads a window of it)."""
    from osgeo import gdal

    from flightplan_gis.terrain import Dem

    ds = gdal.Open(str(SAMPLES / "hill_dem.tif"))
    g, band = ds.GetGeoTransform(), ds.GetRasterBand(1)
    return Dem.from_array(
        band.ReadAsArray(),
        (g[1], g[2], g[0], g[4], g[5], g[3]),
        ds.GetProjection(),
        str(SAMPLES / "hill_dem.tif"),
        nodata=band.GetNoDataValue(),
    )


def test_plan_corridor_over_a_dem_equals_the_library(qgis, tmp_path, db):
    """*Plan corridor survey* with a DEM (read by QGIS's GDAL) in follow mode: the stations
    and their altitudes the library gives, the promise kept on the ground."""
    import json

    import processing
    import shapely
    from qgis.core import QgsRasterLayer, QgsVectorLayer

    from flightplan_gis.corridor import corridor_area
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    coords = [[151.5390, -32.8950], [151.5440, -32.8920], [151.5490, -32.8935]]
    geometry = {"type": "LineString", "coordinates": coords}
    path = tmp_path / "ridge_road.geojson"
    path.write_text(
        json.dumps(
            {"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {}, "geometry": geometry}]}
        )
    )
    res = processing.run(
        "flightplan:plan_corridor",
        {
            "INPUT": QgsVectorLayer(str(path), "road", "ogr"),
            "CORRIDOR_WIDTH_M": 80,
            "CAMERA": "DJI Mavic 3 Enterprise",
            "HEIGHT_M": 60,
            "DEM": QgsRasterLayer(str(SAMPLES / "hill_dem.tif"), "dem"),
            "TERRAIN": 1,  # follow
            "OUTPUT_STATIONS": "memory:",
            "OUTPUT_FOOTPRINTS": "memory:",
            "OUTPUT_LINES": "memory:",
        },
    )
    dem = _hill_dem_by_gdal()
    area, cor = corridor_area(shapely.from_geojson(json.dumps(geometry)), 80.0, "ridge_road")
    plan = plan_survey(
        area,
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=60, dem=dem, terrain="follow", corridor=cor, long_side="auto"),
    )
    feats = sorted(res["OUTPUT_STATIONS"].getFeatures(), key=lambda f: f["seq"])
    st = np.array([[f["lon"], f["lat"], f["alt_amsl_m"]] for f in feats], dtype=float)
    assert len(st) == plan.images == res["IMAGES"] and plan.strips >= 2
    assert np.allclose(st[:, 0], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 1], plan.stations.lat, atol=1e-9)
    assert np.allclose(st[:, 2], plan.stations.alt_amsl_m, atol=1e-6)
    assert plan.coverage.on_ground and plan.coverage.promised == 1.0


def test_every_parameter_has_help_and_the_menu_opens_the_plan(qgis, monkeypatch):
    """setHelp on every parameter, a help link to a page shipped in the ZIP (the built help
    page's section of the algorithm, or the README where the ZIP has no built pages), and a
    Plugins-menu entry and toolbar button (added and removed again) that open the plan dialog."""
    from qgis.core import QgsApplication
    from qgis.PyQt.QtWidgets import QWidget

    import flightplan_qgis

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    for alg in prov.algorithms():
        for p in alg.parameterDefinitions():
            assert p.help().strip(), (alg.id(), p.name())
        assert alg.helpUrl().startswith("file://"), alg.id()
        assert os.path.isfile(alg.helpUrl()[len("file://") :].split("#")[0]), (alg.id(), alg.helpUrl())
    assert "Example:" in prov.algorithm("plan_survey").shortHelpString()
    # cameras are kept by name, not by their place in a list that grows
    for alg_id, key in (
        ("plan_survey", "CAMERA"),
        ("survey_report", "CAMERA"),
        ("flight_options", "CAMERA"),
        ("georef_budget", "CAMERA"),
        ("check_photos", "CHECK_CAMERA"),
    ):
        prm = prov.algorithm(alg_id).parameterDefinition(key)
        assert prm.usesStaticStrings() and not prm.checkValueIsAcceptable(0), alg_id
        assert prm.checkValueIsAcceptable("Canon EOS 6D"), alg_id

    calls = []

    class Iface:
        def mainWindow(self):
            return window

        def addPluginToMenu(self, menu, action):
            calls.append(("menu", menu, action.text()))

        def addToolBarIcon(self, action):
            calls.append(("toolbar", action.text()))

        def removePluginMenu(self, menu, action):
            calls.append(("unmenu", menu))

        def removeToolBarIcon(self, action):
            calls.append(("untoolbar",))

    window = QWidget()
    plugin = flightplan_qgis.classFactory(Iface())
    plugin.initProcessing = lambda: None  # the provider is the fixture's; only the GUI wiring is tested
    import processing

    opened = []
    monkeypatch.setattr(processing, "execAlgorithmDialog", lambda name, *a, **k: opened.append(name))
    plugin.initGui()
    plugin.action.trigger()
    plugin.unload()
    assert calls[:2] == [("menu", "&Flight Plan GIS", "Plan a survey…"), ("toolbar", "Plan a survey…")]
    assert ("unmenu", "&Flight Plan GIS") in calls and ("untoolbar",) in calls
    assert opened == ["flightplan:plan_survey"]


def test_output_crs_turns_the_layers(qgis, tmp_path, db):
    """OUTPUT_CRS: the stations in EPSG:4326 sit at the library's lon/lat."""
    from qgis.core import QgsVectorLayer

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    layer = QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr")
    res = _run_plan(layer, tmp_path, "crs", OUTPUT_CRS="EPSG:4326")
    st = QgsVectorLayer(res["OUTPUT_STATIONS"], "st", "ogr")
    assert st.crs().authid() == "EPSG:4326"
    xy = np.array(
        [
            [f.geometry().constGet().x(), f.geometry().constGet().y()]
            for f in sorted(st.getFeatures(), key=lambda f: f["seq"])
        ]
    )
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "football_field.geojson"),
        ImagingSetup(db.get("Canon EOS 6D"), 24),
        PlanSettings(height_m=30, long_side="auto"),
    )
    assert np.allclose(xy[:, 0], plan.stations.lon, atol=1e-8) and np.allclose(xy[:, 1], plan.stations.lat, atol=1e-8)


def test_camera_by_name_from_a_user_file_and_the_report(qgis, tmp_path):
    """A camera named in CAMERA_NAME (here from the user's own camera file) wins over the
    list's index; the report algorithm writes the report's HTML and PDF."""
    import processing
    from qgis.core import QgsVectorLayer

    cams = tmp_path / "mine.toml"
    cams.write_text(
        '[[camera]]\nname = "My Survey Cam"\nsensor_width_mm = 23.5\nsensor_height_mm = 15.6\n'
        'image_width_px = 6000\nimage_height_px = 4000\nfocal_mm = [20]\nsource = "the test"\n'
    )
    layer = QgsVectorLayer(str(SAMPLES / "football_field.geojson"), "ff", "ogr")
    by_index = _run_plan(layer, tmp_path, "idx")
    by_name = _run_plan(layer, tmp_path, "name", CAMERA_NAME="My Survey Cam", CAMERAS_FILE=str(cams), FOCAL_MM=0)
    assert by_name["GSD_CM_OUT"] != pytest.approx(by_index["GSD_CM_OUT"])
    # the APS-C camera at 30 m with 20 mm: GSD = 30 * 23.5 / 6000 / 20 m (Wade 2014 eq. 11)
    assert by_name["GSD_CM_OUT"] == pytest.approx(30 * 23.5 / 6000 / 20 * 100, rel=1e-6)

    def report(folder, feedback=None):
        params = {"INPUT": layer, "CAMERA": "Canon EOS 6D", "FOCAL_MM": 24, "HEIGHT_M": 30, "OUTPUT_REPORT_DIR": folder}
        return processing.run("flightplan:survey_report", params, feedback=feedback)

    res = report(str(tmp_path / "report"))
    assert sorted(p.name for p in (tmp_path / "report").iterdir()) == ["ff_report.html", "ff_report.pdf"]
    assert res["OUTPUT_REPORT_DIR"] == str(tmp_path / "report")
    # the dialog's default folder is QGIS's temporary one: the log says so, and where each file went
    log = recording_feedback()
    report("TEMPORARY_OUTPUT", log)
    wrote = [i for i in log.infos if i.startswith("Wrote /")]
    assert len(wrote) == 2 and all(Path(w[len("Wrote ") :]).is_file() for w in wrote)
    assert any("temporary folder" in w and "deletes when it closes" in w for w in log.warnings), log.warnings
    kept = recording_feedback()
    report(str(tmp_path / "r2"), kept)
    assert not any("temporary folder" in w for w in kept.warnings)


def test_library_warnings_reach_the_feedback_log(qgis, tmp_path):
    """A plan above the height warning (120 m) says so in the algorithm's log."""
    import processing
    from qgis.core import QgsVectorLayer

    log = recording_feedback()
    processing.run(
        "flightplan:plan_survey",
        {
            "INPUT": QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "p", "ogr"),
            "CAMERA": "Canon EOS 6D",
            "FOCAL_MM": 24,
            "HEIGHT_M": 130,
            "OUTPUT_STATIONS": "memory:",
            "OUTPUT_FOOTPRINTS": "memory:",
            "OUTPUT_LINES": "memory:",
        },
        feedback=log,
    )
    assert any("above 120 m" in w for w in log.warnings), log.warnings
    # the notes in the dialog's words (the flag the command line would name, the label here)
    changeable = [line for line in log.infos if "to change it" in line]
    assert any("'Position error' to change it" in line for line in changeable), log.infos  # the default's note
    assert all(re.search(r"'[A-Z][^']+' to change it", line) for line in changeable), changeable
    assert not any("--" in line or "⟦" in line for line in log.infos + log.warnings), log.infos + log.warnings


def test_the_dialogs_numbers_are_the_librarys_fields(qgis):
    """Every number parameter of a library field has the field's range and default, as the
    command line's option has them (tests/test_fields.py); the dialog's own: a flying height
    of 60 m by default, 0 for 'the camera's own' focal length and trigger interval."""
    from qgis.core import QgsApplication

    from flightplan_gis.fields import FIELDS

    own_default = {"HEIGHT_M": 60.0, "FOCAL_MM": 0.0, "EPOCH_S": 0.0, "CORRIDOR_WIDTH_M": 60.0}
    own_minimum = {"FOCAL_MM": 0.0, "EPOCH_S": 0.0}
    by_param = {f.param: f for f in FIELDS.values() if f.param and f.low is not None}
    prov = QgsApplication.processingRegistry().providerById("flightplan")
    seen = set()
    for alg_id in ("plan_survey", "plan_corridor", "survey_report", "check_photos"):
        for p in prov.algorithm(alg_id).parameterDefinitions():
            f = by_param.get(p.name())
            if f is None or p.type() != "number":
                continue
            seen.add(p.name())
            assert p.minimum() == own_minimum.get(p.name(), f.low), (alg_id, p.name())
            assert p.maximum() == f.high, (alg_id, p.name())
            default = own_default.get(p.name(), f.default)
            assert (p.defaultValue() in (None, "")) if default is None else p.defaultValue() == default, p.name()
            # shown with the unit's decimals (QGIS's default is six: "0.000000")
            assert p.metadata()["widget_wrapper"]["decimals"] == f.decimals, p.name()
    wanted = {"MAX_SPEED_MS", "RESERVE_PCT", "FORWARD_OVERLAP", "TERRAIN_TOLERANCE_M", "CORRIDOR_WIDTH_M", "HOME_ALT_M"}
    assert wanted <= seen, wanted - seen
    for alg in prov.algorithms():  # every parameter has a name a script can give it by
        assert all(p.name() for p in alg.parameterDefinitions()), alg.id()


def test_check_photos_equals_the_library_and_plans_the_reflight(qgis, tmp_path, db):
    """Photos of the paddock's plan with the middle of strips 3 and 4 left out: the
    algorithm (camera from the EXIF) gives the library's verdict, a 'missing photos' gap
    where they were, and a reflight mission."""
    import datetime as dt

    import processing

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.check import check_photos
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.photos import read_photos
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.test_photos import _xmp, write_photo

    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    setup = ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29, long_side="across")
    plan = plan_survey(area, setup, PlanSettings(height_m=80, long_side="across"))
    st = plan.stations
    az = np.radians(plan.grid_azimuth_deg)
    along = (st.x - st.x.mean()) * np.sin(az) + (st.y - st.y.mean()) * np.cos(az)
    gone = np.isin(st.strip, [3, 4]) & (np.abs(along) < 60)
    folder = tmp_path / "photos"
    folder.mkdir()
    t0 = dt.datetime(2026, 12, 14, 9)
    for i in np.flatnonzero(~gone):
        # QGIS's own Pillow (9.4) writes the EXIF; the XMP goes in by hand (tests.test_photos.add_xmp)
        fields = {
            "RelativeAltitude": "+80.00",
            "GimbalPitchDegree": "-90.0",
            "GimbalYawDegree": f"{(st.heading_deg[i] + 180) % 360 - 180:.2f}",
        }
        write_photo(
            folder / f"DJI_{i:04d}.JPG",
            float(st.lat[i]),
            float(st.lon[i]),
            _xmp(fields, True),
            1 / 2000,
            when=(t0 + dt.timedelta(seconds=2 * int(i))).strftime("%Y:%m:%d %H:%M:%S"),
        )
    layer = write_layer([("paddock", area.wgs84)], tmp_path / "area.gpkg")
    # two surveyed ground control points: one where the photos were left out, one where they were taken
    mid2 = np.flatnonzero(st.strip == 2)
    seen = mid2[np.argmin(np.abs(along[mid2] + 100.0))]  # strip 2, 100 m from the gap
    gx, gy = float(st.x[gone].mean()), float(st.y[gone].mean())
    (glon,), (glat,) = area.lonlat([gx], [gy])
    okx, oky = float(st.x[seen]), float(st.y[seen])
    (olon,), (olat,) = area.lonlat([okx], [oky])
    gcps = tmp_path / "gcps.csv"
    gcps.write_text(f"id,lon,lat\nHOLE,{float(glon)!r},{float(glat)!r}\nSEEN,{float(olon)!r},{float(olat)!r}\n")
    heard = recording_feedback()
    res = processing.run(
        "flightplan:check_photos",
        {
            "PHOTOS_DIR": str(folder),
            "INPUT": str(layer),
            "CHECK_CAMERA": "(from the photos' EXIF)",
            "CHECK_HEIGHT_M": 80,
            "LONG_SIDE": 1,
            "GCPS_FILE": str(gcps),
            "OUTPUT_FOOTPRINTS": str(tmp_path / "fp.gpkg"),
            "OUTPUT_GAPS": str(tmp_path / "gaps.gpkg"),
            "OUTPUT_REFLIGHT_DIR": str(tmp_path / "reflight"),
        },
        feedback=heard,
    )
    assert any(w.startswith("Point HOLE") and "TOO FEW" in w for w in heard.warnings), heard.warnings
    assert any(i.startswith("Point SEEN") and "TOO FEW" not in i for i in heard.infos), heard.infos
    photos, _ = read_photos(folder)
    lib = check_photos(photos, area, setup, 80.0)
    assert res["PHOTOS"] == int((~gone).sum()) == len(photos)
    assert res["PROMISED_PCT"] == pytest.approx(100 * lib.promised, abs=0.01) and res["PROMISED_PCT"] < 99
    gaps, n = read_layer(res["OUTPUT_GAPS"])
    assert n == len(lib.gaps) and set(gaps["cause"]) == {"missing photos"}
    _, nfp = read_layer(res["OUTPUT_FOOTPRINTS"])
    assert nfp == len(photos)
    assert list((tmp_path / "reflight").glob("*.plan"))
    # loaded into the project: named after the area, the gaps filled red, the flagged footprints orange
    from qgis.core import QgsProject, QgsRuleBasedRenderer

    processing.runAndLoadResults(
        "flightplan:check_photos",
        {
            "PHOTOS_DIR": str(folder),
            "INPUT": str(layer),
            "CHECK_CAMERA": "(from the photos' EXIF)",
            "CHECK_HEIGHT_M": 80,
            "LONG_SIDE": 1,
            "OUTPUT_FOOTPRINTS": "TEMPORARY_OUTPUT",
            "OUTPUT_GAPS": "TEMPORARY_OUTPUT",
        },
    )
    project = QgsProject.instance()
    loaded = {lyr.name(): lyr for lyr in project.mapLayers().values()}
    gaps_layer = [v for k, v in loaded.items() if k.startswith("Gaps – ")]
    flown = [v for k, v in loaded.items() if k.startswith("Photo footprints as flown – ")]
    assert len(gaps_layer) == len(flown) == 1
    # the gaps above the footprints as flown (their flagged fill hid the gaps beneath)
    order = [n.layer() for n in project.layerTreeRoot().findLayers()]
    assert order.index(gaps_layer[0]) < order.index(flown[0])
    assert gaps_layer[0].renderer().symbol().color().red() > 200
    assert isinstance(flown[0].renderer(), QgsRuleBasedRenderer)
    # its legend says what each entry is
    labels = [r.label() for r in flown[0].renderer().rootRule().children()]
    assert labels == ["flagged: too high, tilted or blurred", "usable"]
    for lyr in gaps_layer + flown:
        project.removeMapLayer(lyr.id())


def _paddock_m3e_at_60(**params):
    """The plan algorithm on the paddock sample with the Mavic 3 Enterprise at 60 m, its
    layers in memory, with ``params`` added."""
    import processing
    from qgis.core import QgsVectorLayer

    return processing.run(
        "flightplan:plan_survey",
        {
            "INPUT": QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "paddock", "ogr"),
            "CAMERA": "DJI Mavic 3 Enterprise",
            "HEIGHT_M": 60,
            "OUTPUT_STATIONS": "memory:",
            "OUTPUT_FOOTPRINTS": "memory:",
            "OUTPUT_LINES": "memory:",
            **params,
        },
    )


def _paddock_m3e_at_60_in_the_library(db):
    """The same plan's area, setup and settings as the dialog gives the library (its defaults:
    the camera's focal length and trigger interval, the faster sensor side)."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings

    cam = db.get("DJI Mavic 3 Enterprise")
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    return area, setup, PlanSettings(height_m=60, long_side="auto")


def test_plan_staying_inside_equals_the_library(qgis, tmp_path, db):
    """*Stay inside the area*: the stations the library gives with ``stay_inside``, none of them
    outside the paddock's outline, and the flight lines inside it too."""
    from dataclasses import replace

    import shapely

    from flightplan_gis.plan import plan_survey

    res = _paddock_m3e_at_60(STAY_INSIDE=True)
    area, setup, settings = _paddock_m3e_at_60_in_the_library(db)
    plan = plan_survey(area, setup, replace(settings, stay_inside=True))
    free = plan_survey(area, setup, settings)
    feats = sorted(res["OUTPUT_STATIONS"].getFeatures(), key=lambda f: f["seq"])
    st = np.array([[f["lon"], f["lat"]] for f in feats], dtype=float)
    assert len(st) == plan.images == res["IMAGES"] < free.images
    assert np.allclose(st[:, 0], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 1], plan.stations.lat, atol=1e-9)
    outline = shapely.Polygon(area.wgs84.exterior.coords).buffer(1e-7)
    assert shapely.contains_xy(outline, st[:, 0], st[:, 1]).all()
    # the flight lines, in the plan's UTM zone as the dialog writes them by default
    utm = shapely.Polygon(area.utm.exterior.coords).buffer(0.01)
    lines = [shapely.from_wkt(f.geometry().asWkt()) for f in res["OUTPUT_LINES"].getFeatures()]
    assert lines and all(shapely.force_2d(g).difference(utm).length < 0.01 for g in lines)
    assert plan.coverage.promised < 1.0


def test_plan_with_dense_ends_equals_the_library(qgis, tmp_path, db):
    """*Dense line ends*, ticked by default: the stations the library gives with ``dense_ends``
    (the lines' end stretches spaced closer, their own trigger distances), as many images as
    without it; unticked, the lattice's."""
    from dataclasses import replace

    from flightplan_gis.plan import plan_survey

    # the sensor's long side along the strips for both (the faster side of each may differ,
    # and the other side takes other images)
    res = _paddock_m3e_at_60(LONG_SIDE=1)
    off = _paddock_m3e_at_60(DENSE_ENDS=False, LONG_SIDE=1)
    area, setup, settings = _paddock_m3e_at_60_in_the_library(db)
    settings = replace(settings, long_side="along")
    plan = plan_survey(area, setup, replace(settings, dense_ends=True))
    lattice = plan_survey(area, setup, replace(settings, dense_ends=False))
    assert off["IMAGES"] == lattice.images
    assert off["FLIGHT_TIME_MIN"] == pytest.approx(lattice.flight_time_s / 60, abs=0.06)
    assert res["FLIGHT_TIME_MIN"] == pytest.approx(plan.flight_time_s / 60, abs=0.06)
    feats = sorted(res["OUTPUT_STATIONS"].getFeatures(), key=lambda f: f["seq"])
    st = np.array([[f["lon"], f["lat"]] for f in feats], dtype=float)
    assert len(st) == plan.images == res["IMAGES"] <= lattice.images
    assert np.allclose(st[:, 0], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 1], plan.stations.lat, atol=1e-9)
    assert not np.allclose(plan.stations.lon[: len(lattice.stations)], lattice.stations.lon[: len(plan.stations)])
    assert any("line ends drawn in" in n for n in plan.notes)


def test_plan_with_dem_home_endurance_and_no_fly_equals_the_library(qgis, tmp_path, db):
    """Parity with ``flightplan plan``: the dialog's DEM (read by QGIS's GDAL), home point,
    endurance and no-fly layer give the stations, flights and altitudes the library gives."""
    import json

    import processing
    import shapely
    from qgis.core import QgsRasterLayer, QgsVectorLayer

    from flightplan_gis.area import SurveyArea, read_no_fly
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = SurveyArea.read(SAMPLES / "hill_site.geojson")
    c = area.utm.centroid
    zone = shapely.Point(c.x + 100, c.y + 50).buffer(40)
    lon, lat = area.lonlat(*np.asarray(zone.exterior.coords).T)
    no_fly = tmp_path / "no_fly.geojson"
    no_fly.write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {
                            "type": "Polygon",
                            "coordinates": [[[float(a), float(b)] for a, b in zip(lon, lat)]],
                        },
                    }
                ],
            }
        )
    )
    hlon, hlat = (float(v[0]) for v in area.lonlat([c.x - 300], [c.y - 250]))
    res = processing.run(
        "flightplan:plan_survey",
        {
            "INPUT": QgsVectorLayer(str(SAMPLES / "hill_site.geojson"), "hill", "ogr"),
            "CAMERA": "DJI Phantom 4 RTK",
            "HEIGHT_M": 60,
            "DEM": QgsRasterLayer(str(SAMPLES / "hill_dem.tif"), "dem"),
            "TERRAIN": 0,
            "HOME": f"{hlon!r},{hlat!r} [EPSG:4326]",
            "ENDURANCE_MIN": 12,
            "NO_FLY": QgsVectorLayer(str(no_fly), "nf", "ogr"),
            "OUTPUT_STATIONS": "memory:",
            "OUTPUT_FOOTPRINTS": "memory:",
            "OUTPUT_LINES": "memory:",
            "OUTPUT_MISSION_DIR": str(tmp_path / "missions"),
            "MISSION_FORMATS": [0],
        },
    )
    # the dialog's default trigger interval is the Phantom 4 RTK's own 2.5 s (its minimum)
    cam = db.get("DJI Phantom 4 RTK")
    dem = _hill_dem_by_gdal()
    plan = plan_survey(
        area,
        ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s),
        PlanSettings(
            height_m=60,
            dem=dem,
            terrain="strip",
            home_lonlat=(hlon, hlat),
            endurance_min=12,
            no_fly=read_no_fly(no_fly, area),
            long_side="auto",
        ),
    )
    assert cam.default_interval_s == 2.5
    feats = sorted(res["OUTPUT_STATIONS"].getFeatures(), key=lambda f: f["seq"])
    st = np.array([[f["flight"], f["lon"], f["lat"], f["alt_amsl_m"]] for f in feats], dtype=float)
    assert len(plan.flights) > 1 and len(st) == plan.images == res["IMAGES"]
    assert np.array_equal(st[:, 0], plan.stations.flight)
    assert np.allclose(st[:, 1], plan.stations.lon, atol=1e-9) and np.allclose(st[:, 2], plan.stations.lat, atol=1e-9)
    assert np.allclose(st[:, 3], plan.stations.alt_amsl_m, atol=1e-6)
    assert sorted(p.name for p in (tmp_path / "missions").iterdir()) == sorted(
        f"hill_f{k}.plan" for k in range(1, len(plan.flights) + 1)
    )


def test_qgis_own_numpy_parts_still_work(qgis, tmp_path):
    """After 'Install dependencies' (numpy never installed), QGIS's numpy, GDAL's gdal_array
    and a numpy-based QGIS algorithm still work."""
    import numpy
    import processing
    from osgeo import gdal_array

    assert numpy.__file__.startswith("/usr/lib/python3") and gdal_array.BandReadAsArray
    h = processing.run(
        "qgis:hypsometriccurves",
        {
            "INPUT_DEM": str(SAMPLES / "hill_dem.tif"),
            "BOUNDARY_LAYER": str(SAMPLES / "hill_site.geojson"),
            "STEP": 10,
            "USE_PERCENTAGE": False,
            "OUTPUT_DIRECTORY": str(tmp_path / "hyps"),
        },
    )
    assert os.listdir(h["OUTPUT_DIRECTORY"])


def test_every_algorithm_runs_on_its_dialogs_defaults(qgis, tmp_path):
    """Each algorithm with its parameters' defaults and only what a user must choose (the
    area, the photos folder): no 'give exactly one of', no focal 0, no interval below the
    camera's minimum."""
    import processing
    from qgis.core import QgsApplication, QgsProcessingDestinationParameter

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    photos = tmp_path / "photos"
    photos.mkdir()
    from flightplan_gis.area import SurveyArea
    from tests.test_photos import _xmp, write_photo

    area = SurveyArea.read(SAMPLES / "football_field.geojson")
    c = area.utm.centroid
    for k in range(-3, 4):  # one strip of photos over the field, 60 m high
        lon, lat = (float(v[0]) for v in area.lonlat([c.x + 12 * k], [c.y]))
        write_photo(
            photos / f"DJI_{k + 3:04d}.JPG",
            lat,
            lon,
            _xmp({"RelativeAltitude": "+60.00", "GimbalPitchDegree": "-90.0", "GimbalYawDegree": "90.0"}, True),
            1 / 1000,
            when=f"2026:12:14 09:00:{2 * (k + 3):02d}",
        )
    must = {"INPUT": str(SAMPLES / "football_field.geojson"), "PHOTOS_DIR": str(photos)}
    ran = []
    for alg in prov.algorithms():
        params = {}
        given = dict(must, INPUT=str(SAMPLES / "road_centreline.geojson")) if alg.id().endswith("corridor") else must
        for p in alg.parameterDefinitions():
            if p.name() in given:
                params[p.name()] = given[p.name()]
            elif isinstance(p, QgsProcessingDestinationParameter) and not (p.flags() & p.FlagOptional):
                params[p.name()] = "TEMPORARY_OUTPUT"  # what the dialog fills in
            elif p.defaultValue() is not None:
                params[p.name()] = p.defaultValue()
        if alg.id() == "flightplan:install_dependencies":
            continue  # run by every fresh-profile test
        processing.run(alg.id(), params)
        ran.append(alg.id())
    assert sorted(ran) == [
        "flightplan:check_photos",
        "flightplan:flight_options",
        "flightplan:georef_budget",
        "flightplan:plan_corridor",
        "flightplan:plan_survey",
        "flightplan:survey_report",
    ]


def test_check_photos_on_a_real_tiff_over_a_dem_says_its_heights(qgis, tmp_path):
    """A real DJI XT2 TIFF (tests/data/real_photos) over a DEM, no take-off point: inside
    QGIS the plugin's library places it from its ellipsoidal AbsoluteAltitude with the EGM96
    grid it carries in its ZIP, 34.7 m (its RelativeAltitude) above a DEM whose ground is
    that take-off, and the log says which heights were used."""
    import processing
    from osgeo import gdal, osr

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.geoid import undulation
    from tests.test_real_photos import EXIFTOOL, area_around, unpack

    want = EXIFTOOL["dji_zenmuse_xt2_002.tiff"]
    folder = tmp_path / "photos"
    folder.mkdir()
    unpack("dji_zenmuse_xt2_002.tiff", folder, pixels=True)  # its blanked strips refilled
    area = area_around(-2.82502444444444, 39.9169997222222)
    assert isinstance(area, SurveyArea)  # the library the plugin carries (the fixture checks where from)
    ground = want["abs"] - want["rel"] - float(undulation(-2.82502444444444, 39.9169997222222))
    minx, miny, maxx, maxy = area.utm.buffer(400).bounds
    ds = gdal.GetDriverByName("GTiff").Create(str(tmp_path / "dem.tif"), 40, 40, 1, gdal.GDT_Float32)
    ds.SetGeoTransform((minx, (maxx - minx) / 40, 0, maxy, 0, -(maxy - miny) / 40))
    srs = osr.SpatialReference()
    srs.ImportFromEPSG(area.utm_epsg)
    ds.SetProjection(srs.ExportToWkt())
    ds.GetRasterBand(1).WriteArray(np.full((40, 40), ground))
    ds = None
    layer = write_layer([("site", area.wgs84)], tmp_path / "area.gpkg")

    log = recording_feedback()
    res = processing.run(
        "flightplan:check_photos",
        {
            "PHOTOS_DIR": str(folder),
            "INPUT": str(layer),
            "CAMERA_NAME": "DJI Zenmuse XT 640",
            "FOCAL_MM": 13,
            "DEM": str(tmp_path / "dem.tif"),
            "OUTPUT_FOOTPRINTS": str(tmp_path / "fp.gpkg"),
            "OUTPUT_GAPS": str(tmp_path / "gaps.gpkg"),
        },
        feedback=log,
    )
    assert res["PHOTOS"] == 1
    fp, n = read_layer(res["OUTPUT_FOOTPRINTS"])
    assert n == 1 and abs(float(fp["height_m"][0]) - want["rel"]) < 0.05
    said = [t for t in log.infos if t.startswith("Heights: ")]
    assert said and "above the WGS84 ellipsoid, less EGM96's geoid undulation" in said[0]


def _phantom_paddock(tmp_path, **extra):
    """Plan survey of the paddock with the Phantom 4 RTK on the dialog's defaults, its layers
    in memory and a .plan in ``tmp_path``/missions; ``extra`` parameters on top."""
    import processing
    from qgis.core import QgsVectorLayer

    params = {
        "INPUT": QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "paddock", "ogr"),
        "CAMERA": "DJI Phantom 4 RTK",
        "OUTPUT_STATIONS": "memory:",
        "OUTPUT_FOOTPRINTS": "memory:",
        "OUTPUT_LINES": "memory:",
        "OUTPUT_MISSION_DIR": str(tmp_path / "missions"),
        "MISSION_FORMATS": [0],
        **extra,
    }
    return processing.run("flightplan:plan_survey", params)


def _phantom_library(db, **settings):
    """The library's plan of the paddock as the dialog plans it (the Phantom 4 RTK's own
    lens and interval, the faster sensor side)."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    cam = db.get("DJI Phantom 4 RTK")
    area = SurveyArea.read(SAMPLES / "paddock_with_dam.geojson")
    setup = ImagingSetup(cam, cam.resolve_focal(None), epoch_s=cam.default_interval_s)
    return plan_survey(area, setup, PlanSettings(long_side="auto", **settings))


def test_plan_in_the_wind_equals_the_library(qgis, tmp_path, db):
    """The dialog's wind and airframe give the library's plan in that wind."""
    from flightplan_gis.wind import Wind

    res = _phantom_paddock(tmp_path, HEIGHT_M=100, WIND="12@W", AIRFRAME=0)
    plan = _phantom_library(db, height_m=100, wind=Wind(12.0, 270.0))
    calm = _phantom_library(db, height_m=100)
    assert res["IMAGES"] == plan.images
    assert res["FLIGHT_TIME_MIN"] == pytest.approx(plan.flight_time_s / 60.0, abs=0.01)
    assert abs(plan.flight_time_s - calm.flight_time_s) > 1.0  # the wind is in it
    # a wind the dialog cannot read is a one-line error
    with pytest.raises(Exception, match="SPEED@FROM"):
        _phantom_paddock(tmp_path / "bad", HEIGHT_M=100, WIND="twelve knots")


def test_ground_control_in_the_dialog_equals_the_library(qgis, tmp_path, db):
    """'Ground control points' auto gives the library's points as a layer."""
    from flightplan_gis.ground_control import place

    res = _phantom_paddock(tmp_path, HEIGHT_M=60, GCPS="auto", OUTPUT_GCPS="memory:")
    gc = place(_phantom_library(db, height_m=60))
    feats = sorted(res["OUTPUT_GCPS"].getFeatures(), key=lambda f: (f["role"], f["id"]))
    want = sorted(gc.points, key=lambda p: (p.role, p.id))
    assert [(f["id"], f["role"], f["images"]) for f in feats] == [(p.id, p.role, p.images_one_flight) for p in want]
    assert (tmp_path / "missions" / "paddock_gcps.csv").is_file()  # named after the layer, as the missions are


def test_the_command_lines_geopackage_opens_styled_in_qgis(qgis, tmp_path, db):
    """The CLI's GeoPackage opens in QGIS with its layers' default styles (the
    layer_styles table), in a version QGIS reads without a warning."""
    import subprocess

    from qgis.core import QgsCategorizedSymbolRenderer, QgsSingleSymbolRenderer, QgsVectorLayer

    # written by the command line as a user runs it (the project's venv: QGIS's Python has
    # no geopandas), opened here by QGIS
    cli = SAMPLES.parent / ".venv" / "bin" / "flightplan"
    subprocess.run(
        [str(cli), "plan", str(SAMPLES / "paddock_with_dam.geojson"), "--camera", "DJI Phantom 4 RTK", "--height",
         "60", "--gcps", "auto", "--out", str(tmp_path), "--format", "gpkg"],
        check=True, capture_output=True,
    )  # fmt: skip
    gpkg = tmp_path / "paddock_with_dam.gpkg"
    want = {"footprints": ((0, 0, 0, 0), (46, 125, 50)), "survey_area": ((0, 0, 0, 0), (21, 101, 192))}
    fp = QgsVectorLayer(f"{gpkg}|layername=footprints", "fp", "ogr")
    assert fp.isValid()
    r = fp.renderer()
    assert isinstance(r, QgsSingleSymbolRenderer)
    sl = r.symbol().symbolLayer(0)
    assert sl.fillColor().alpha() == 0 and sl.strokeColor().getRgb()[:3] == want["footprints"][1]
    area_layer = QgsVectorLayer(f"{gpkg}|layername=survey_area", "area", "ogr")
    assert area_layer.renderer().symbol().symbolLayer(0).strokeColor().getRgb()[:3] == want["survey_area"][1]
    st = QgsVectorLayer(f"{gpkg}|layername=camera_stations", "st", "ogr")
    assert st.renderer().symbol().color().getRgb()[:3] == (255, 235, 59)
    assert st.labelsEnabled() and st.labeling().settings().fieldName == "seq"
    gc = QgsVectorLayer(f"{gpkg}|layername=gcps", "gcps", "ogr")
    assert isinstance(gc.renderer(), QgsCategorizedSymbolRenderer)
    assert {c.value() for c in gc.renderer().categories()} == {"control", "check"}
    nf = QgsVectorLayer(f"{gpkg}|layername=no_fly", "nf", "ogr")
    assert nf.renderer().symbol().symbolLayerCount() == 2  # the outline and its hatch


#: the dialog's labels are cut beyond this at QGIS's default Processing dialog width
LABEL_WIDTH = 48


def _stand_ins():
    from flightplan_qgis.provider import ALGORITHMS, NeedsDependencies

    return [NeedsDependencies(name, title) for name, title in ALGORITHMS]


def test_every_label_fits_the_dialog(qgis):
    """Every parameter's label (its description, as translated) fits QGIS's default dialog
    width; the detail is in its help (the tooltip), which is longer than the label or says more."""
    from qgis.core import QgsApplication

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    long = []
    for alg in prov.algorithms():
        for p in alg.parameterDefinitions():
            if len(p.description()) > LABEL_WIDTH:
                long.append(f"{alg.id()} {p.name()}: {p.description()!r} ({len(p.description())})")
            assert p.help().strip(), (alg.id(), p.name())
    assert long == []


def test_icons_of_the_provider_and_every_algorithm(qgis):
    """The provider and each algorithm have an icon (an SVG of their own in icons/, the
    plugin's icon where one is missing); a stand-in for an algorithm whose packages are not
    installed has that algorithm's icon."""
    from qgis.core import QgsApplication

    from flightplan_qgis import resources

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    assert not prov.icon().isNull()
    for alg in prov.algorithms():
        assert not alg.icon().isNull(), alg.id()
        assert os.path.isfile(resources.icon_path(alg.name())), alg.id()
    for stand_in in _stand_ins():
        real = prov.algorithm(stand_in.name())
        assert not stand_in.icon().isNull()
        assert stand_in.icon().pixmap(32, 32).toImage() == real.icon().pixmap(32, 32).toImage(), stand_in.name()
        assert stand_in.helpUrl() == real.helpUrl()


def test_each_help_link_is_a_file_in_the_plugin(qgis):
    """helpUrl: the built help page's section of the algorithm where the ZIP carries the
    page (help/plugin.html#plan-survey...), else the README's plugin section; a file either way."""
    from qgis.core import QgsApplication

    from flightplan_qgis import resources

    prov = QgsApplication.processingRegistry().providerById("flightplan")
    assert sorted(resources.ANCHORS) == sorted(a.name() for a in prov.algorithms())
    page = os.path.isfile(resources.HELP_PAGE)
    for alg in prov.algorithms():
        url = alg.helpUrl()
        path, _, anchor = url[len("file://") :].partition("#")
        assert url.startswith("file://") and os.path.isfile(path), (alg.id(), url)
        if page:
            assert os.path.samefile(path, resources.HELP_PAGE) and anchor == resources.ANCHORS[alg.name()], url
        else:
            assert os.path.samefile(path, resources.README) and anchor == "the-qgis-plugin", url


def test_labels_and_messages_are_translated(qgis, tmp_path, monkeypatch):
    """tr() asks QGIS's translators in the context FlightPlanGIS: with one installed, the
    algorithms' titles, labels and help are its words; the plugin loads its .qm for the
    user's locale (locale/userLocale) when it ships one, and none otherwise."""
    from qgis.core import QgsApplication, QgsSettings
    from qgis.PyQt.QtCore import QCoreApplication, QTranslator

    from flightplan_qgis import i18n

    class Shouting(QTranslator):
        """Every word of the plugin's in capitals, its {placeholders} kept."""

        def translate(self, context, text, disambiguation=None, n=-1):
            if context != "FlightPlanGIS":
                return ""  # no translation: QGIS's own words stay
            return "".join(p if p.startswith("{") else p.upper() for p in re.split(r"(\{[^}]*\})", text))

    shouting = Shouting()
    QCoreApplication.installTranslator(shouting)
    try:
        assert i18n.tr("Plan survey") == "PLAN SURVEY"
        alg = QgsApplication.processingRegistry().providerById("flightplan").algorithm("plan_survey").create()
        assert alg.displayName() == "PLAN SURVEY"
        height = alg.parameterDefinition("HEIGHT_M")
        assert height.description() == "FLYING HEIGHT (M)" and height.help().isupper()
        assert alg.parameterDefinition("REPAIR").description() == "REPAIR INVALID POLYGONS"
        assert _stand_ins()[0].displayName() == "PLAN SURVEY (INSTALL DEPENDENCIES FIRST)"
    finally:
        QCoreApplication.removeTranslator(shouting)
    assert i18n.tr("Plan survey") == "Plan survey"

    # the loader: i18n/flightplan_qgis_<lang>.qm for the user's locale, when the plugin ships it
    assert not os.path.isdir(i18n.I18N) or not any(Path(i18n.I18N).glob("*.qm"))  # none shipped
    monkeypatch.setattr(i18n, "I18N", str(tmp_path))
    settings = QgsSettings()
    old = settings.value("locale/userLocale", "")
    settings.setValue("locale/userLocale", "de_DE")
    try:
        assert i18n.translation_file() is None and i18n.install_translator() is None
        import shutil
        import subprocess

        if shutil.which("lrelease"):  # Qt's tools; the path choice is checked without them
            ts = tmp_path / "flightplan_qgis_de.ts"
            ts.write_text(
                '<?xml version="1.0" encoding="utf-8"?><!DOCTYPE TS><TS version="2.1" language="de">'
                "<context><name>FlightPlanGIS</name><message><source>Plan survey</source>"
                "<translation>Befliegung planen</translation></message></context></TS>"
            )
            subprocess.run(["lrelease", "-silent", str(ts)], check=True)
        else:
            (tmp_path / "flightplan_qgis_de.qm").write_bytes(b"")
        assert i18n.translation_file() == str(tmp_path / "flightplan_qgis_de.qm")
        assert i18n.translation_file("fr_FR") is None
        if shutil.which("lrelease"):
            assert i18n.install_translator() is not None
            assert i18n.tr("Plan survey") == "Befliegung planen"
    finally:
        i18n.remove_translator()
        settings.setValue("locale/userLocale", old)
    assert i18n.tr("Plan survey") == "Plan survey"


#: compat.py's names and the QGIS 3.22 spelling each stands for
OLD_SPELLINGS = {
    "ADVANCED": "QgsProcessingParameterDefinition.FlagAdvanced",
    "DISTANCE_METRES": "QgsUnitTypes.DistanceMeters",
    "FIELD_DOUBLE": "QVariant.Double",
    "FIELD_INT": "QVariant.Int",
    "FIELD_STRING": "QVariant.String",
    "FOLDER": "QgsProcessingParameterFile.Folder",
    "NO_THREADING": "QgsProcessingAlgorithm.FlagNoThreading",
    "NUMBER_DOUBLE": "QgsProcessingParameterNumber.Double",
    "NUMBER_INTEGER": "QgsProcessingParameterNumber.Integer",
    "QAction": "QtWidgets.QAction",
    "SKIP_GEOMETRY_CHECKS": "QgsProcessingFeatureSource.FlagSkipGeometryValidityChecks",
    "TYPE_VECTOR_ANY": "QgsProcessing.TypeVector",
    "TYPE_VECTOR_LINE": "QgsProcessing.TypeVectorLine",
    "TYPE_VECTOR_POINT": "QgsProcessing.TypeVectorPoint",
    "TYPE_VECTOR_POLYGON": "QgsProcessing.TypeVectorPolygon",
    "WKB_LINESTRING_Z": "QgsWkbTypes.LineStringZ",
    "WKB_MULTIPOLYGON": "QgsWkbTypes.MultiPolygon",
    "WKB_NO_GEOMETRY": "QgsWkbTypes.NoGeometry",
    "WKB_POINT": "QgsWkbTypes.Point",
    "WKB_POINT_Z": "QgsWkbTypes.PointZ",
    "WKB_POLYGON": "QgsWkbTypes.Polygon",
}
#: scoped spellings the plugin uses as they are: QGIS 3.22 has them (and QGIS 4)
SCOPED_IN_322 = {
    "Qgis.MessageLevel.Warning": "Qgis.Warning",
    "Qgis.MessageLevel.Critical": "Qgis.Critical",
    "QgsFeatureSink.Flag.FastInsert": "QgsFeatureSink.FastInsert",
    "QgsBlockingNetworkRequest.ErrorCode.NoError": "QgsBlockingNetworkRequest.NoError",
}


def _qgis_namespace():
    import qgis.core
    import qgis.gui
    from qgis.PyQt import QtCore, QtGui, QtWidgets

    ns = {"QtCore": QtCore, "QtGui": QtGui, "QtWidgets": QtWidgets}
    for mod in (qgis.core, qgis.gui, QtCore, QtGui, QtWidgets):
        ns.update({k: v for k, v in vars(mod).items() if not k.startswith("_")})
    return ns


def test_compat_names_are_the_old_spellings_in_qgis_322(qgis):
    """Each of compat.py's names is, in this QGIS, what the 3.x spelling is (the plugin's
    results cannot change with the spelling); the scoped ones used as they are equal theirs.
    This machine has only QGIS 3.22 (Qt5): the QGIS 4 (Qt6) branch of compat.py is not run here."""
    from flightplan_qgis import compat

    assert sorted(compat.__all__) == sorted(OLD_SPELLINGS)
    ns = _qgis_namespace()
    for name, old in OLD_SPELLINGS.items():
        new, was = getattr(compat, name), eval(old, ns)
        if name == "QAction":
            assert new is was
        else:
            assert new == was and type(new) is type(was), (name, new, was)
    for scoped, old in SCOPED_IN_322.items():
        assert eval(scoped, ns) == eval(old, ns), scoped


def _enum_member(holder, attr, ns):
    """Whether ``holder.attr`` is a sip enum's member (``QgsProcessing.TypeVectorPolygon``, of
    ``QgsProcessing.SourceType``), not a class, enum type or function."""
    value = getattr(holder, attr, None)
    kind = type(value)
    if value is None or isinstance(value, bool) or kind is int or not isinstance(value, int):
        return False
    return any(getattr(h, kind.__name__, None) is kind for h in (holder, ns["Qgis"], ns["Qt"]))


def unscoped_enums(path, ns):
    """Every ``X.Y`` in the module at ``path`` where X is a name imported from qgis.core,
    qgis.gui or qgis.PyQt and ``X.Y`` an enum member: ``line X.Y``. In compat.py, the
    fallback branches (the else of a feature test, the except of an import) are left out."""
    import ast

    tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    imported = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(("qgis.core", "qgis.gui", "qgis.PyQt")):
            for a in node.names:
                if a.name in ns:
                    imported[a.asname or a.name] = ns[a.name]
    fallback = set()
    if Path(path).name == "compat.py":
        for node in ast.walk(tree):
            branches = (
                node.orelse if isinstance(node, ast.If) else node.body if isinstance(node, ast.ExceptHandler) else []
            )
            for stmt in branches:
                fallback |= {id(n) for n in ast.walk(stmt)}
    found = []
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and node.value.id in imported
            and id(node) not in fallback
            and _enum_member(imported[node.value.id], node.attr, ns)
        ):
            found.append(f"{node.lineno} {node.value.id}.{node.attr}")
    return found


def test_no_unscoped_enum_outside_compats_fallback(qgis, tmp_path):
    """QGIS 4 has no unscoped enum members (``QgsProcessing.TypeVectorPolygon``, ``Qgis.Warning``,
    ``QVariant.Int``): every plugin module names them scoped, or through compat.py, whose
    fallback branches alone keep the 3.22 spelling. The members are found as QGIS 3.22 has
    them. This machine has only QGIS 3.22 (Qt5), so the plugin is not run in a Qt6 QGIS 4 here."""
    import flightplan_qgis

    ns = _qgis_namespace()
    folder = Path(flightplan_qgis.__file__).parent
    modules = sorted(folder.glob("*.py"))
    assert len(modules) > 15 and (folder / "compat.py") in modules
    found = {p.name: unscoped_enums(p, ns) for p in modules}
    assert {k: v for k, v in found.items() if v} == {}
    # the control: the 3.22 spellings are found, in compat.py's first branch too
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from qgis.core import Qgis, QgsProcessing, QgsWkbTypes\nfrom qgis.PyQt.QtCore import QVariant\n"
        "a = [QgsProcessing.TypeVectorPolygon, QgsWkbTypes.Polygon, Qgis.Warning, QVariant.Int]\n"
        "b = [Qgis.MessageLevel.Warning, QgsWkbTypes.isMultiType, QgsProcessing.SourceType]\n"
    )
    assert unscoped_enums(bad, ns) == [
        "3 QgsProcessing.TypeVectorPolygon",
        "3 QgsWkbTypes.Polygon",
        "3 Qgis.Warning",
        "3 QVariant.Int",
    ]
    compat = tmp_path / "compat.py"
    compat.write_text(
        "from qgis.core import Qgis, QgsProcessing\nif hasattr(Qgis, 'X'):\n    A = QgsProcessing.TypeVectorLine\n"
        "else:\n    A = QgsProcessing.TypeVectorPolygon\n"
    )
    assert unscoped_enums(compat, ns) == ["3 QgsProcessing.TypeVectorLine"]


def _iteration_layer(geom_wkt, fields):
    """A one-feature layer as QGIS's per-feature run ("iterate over this layer") makes it:
    ``QgsProcessingUtils.createFeatureSink('memory:')``, the feature copied in with its
    attributes (processing/gui/AlgorithmExecutor.py, executeIterating)."""
    from qgis.core import (
        QgsCoordinateReferenceSystem,
        QgsFeature,
        QgsField,
        QgsFields,
        QgsGeometry,
        QgsProcessingContext,
        QgsProcessingUtils,
        QgsProject,
    )

    from flightplan_qgis.compat import FIELD_STRING

    context = QgsProcessingContext()
    context.setProject(QgsProject.instance())
    qfields = QgsFields()
    for name in fields:
        qfields.append(QgsField(name, FIELD_STRING))
    geom = QgsGeometry.fromWkt(geom_wkt)
    sink, sink_id = QgsProcessingUtils.createFeatureSink(
        "memory:", context, qfields, geom.wkbType(), QgsCoordinateReferenceSystem("EPSG:4326")
    )
    feat = QgsFeature(qfields)
    feat.setGeometry(geom)
    feat.setAttributes(list(fields.values()))
    sink.addFeature(feat)
    del sink
    layer = context.takeResultLayer(sink_id)  # the layer outlives the context that made it
    assert layer.name() == "output" and layer.featureCount() == 1  # QGIS's own name for them
    return layer


def test_each_feature_of_a_per_feature_run_has_its_own_outputs(qgis, tmp_path):
    """In a per-feature run every feature came as a layer named "output": its outputs were
    named "Footprints – output" and each feature's missions overwrote the last's. A feature is
    named by its own name field, else by where it lies."""
    import shapely

    from flightplan_qgis.base import source_name

    field = shapely.from_geojson((SAMPLES / "football_field.geojson").read_text()).geoms[0]
    moved = shapely.affinity.translate(field, 0.01, 0.0)
    named = _iteration_layer(field.wkt, {"Name": "North field", "notes": ""})
    unnamed = _iteration_layer(moved.wkt, {"notes": "x"})
    other = _iteration_layer(field.wkt, {"notes": "y"})
    for layer, tag in ((named, "a"), (unnamed, "b"), (other, "c")):
        _run_plan(layer, tmp_path, tag, OUTPUT_MISSION_DIR=str(tmp_path / "missions"), MISSION_FORMATS=[0])
    stems = sorted(p.stem for p in (tmp_path / "missions").iterdir())
    assert len(stems) == 3 and "North_field" in stems, stems
    # the unnamed ones by their centroid's place: apart by the 0.01 degrees they lie apart
    from qgis.core import QgsProcessingContext, QgsProcessingFeatureSource

    c = QgsProcessingContext()
    lon = [
        float(source_name(QgsProcessingFeatureSource(x, c), "area", g).split("_")[2][:-1])
        for x, g in ((unnamed, moved), (other, field))
    ]
    assert abs(lon[0] - lon[1]) == pytest.approx(0.01, abs=1e-5)


class _CancelIn:
    """A feedback whose Cancel is pressed once the library's run has entered ``stage``."""

    @staticmethod
    def feedback(stage):
        from qgis.core import QgsProcessingFeedback

        from flightplan_gis import hooks

        class Feedback(QgsProcessingFeedback):
            def isCanceled(self):
                return (hooks.stage() or "") == stage or super().isCanceled()

        return Feedback()


@pytest.mark.parametrize(
    "alg,stage",
    [("plan_survey", "the missions as flown"), ("survey_report", "the report")],
    ids=["missions-as-flown", "report"],
)
def test_cancel_stops_the_stages_after_the_plan(qgis, tmp_path, alg, stage):
    """The stages the plugin runs after the plan (the missions flown as their targets fly
    them, the report's pages) stop at the dialog's Cancel from within, naming the stage; they
    ran to their end before."""
    import processing
    from qgis.core import QgsProcessingException, QgsVectorLayer

    layer = QgsVectorLayer(str(SAMPLES / "paddock_with_dam.geojson"), "p", "ogr")
    params = {"INPUT": layer, "CAMERA": "DJI Mavic 3 Enterprise", "HEIGHT_M": 80}
    if alg == "plan_survey":
        params.update(
            {
                "OUTPUT_STATIONS": "memory:",
                "OUTPUT_FOOTPRINTS": "memory:",
                "OUTPUT_LINES": "memory:",
                "OUTPUT_MISSION_DIR": str(tmp_path / "m"),
                "MISSION_FORMATS": [0],
            }
        )
    else:
        params["OUTPUT_REPORT_DIR"] = str(tmp_path / "report")
    with pytest.raises(QgsProcessingException, match=f"cancelled during {stage}") as raised:
        processing.run(f"flightplan:{alg}", params, feedback=_CancelIn.feedback(stage))
    if alg == "survey_report":
        assert not list((tmp_path / "report").glob("*_report.*"))  # no page half-written
    else:  # the missions are flown once written: the message says they are there
        assert list((tmp_path / "m").glob("*.plan")) and "mission files are written" in str(raised.value)


def test_plan_weighs_the_path_outside_as_the_library(qgis, db):
    """*Weight of the path outside*: the dialog's value reaches the library's choice of the
    strips' azimuth (on the paddock at 80 m, a weight of 0 and the default give different plans;
    at 60 m the lines' order flies the azimuth of least time with the least outside too)."""
    from dataclasses import replace

    from flightplan_gis.plan import plan_survey

    area, setup, settings = _paddock_m3e_at_60_in_the_library(db)
    settings = replace(settings, height_m=80)
    for w in (0.0, 1.0):
        res = _paddock_m3e_at_60(OUTSIDE_WEIGHT=w, HEIGHT_M=80)
        plan = plan_survey(area, setup, replace(settings, outside_weight=w))
        feats = sorted(res["OUTPUT_STATIONS"].getFeatures(), key=lambda f: f["seq"])
        assert len(feats) == plan.images == res["IMAGES"]
        assert np.allclose([f["lon"] for f in feats], plan.stations.lon, atol=1e-9)
    by_time = plan_survey(area, setup, replace(settings, outside_weight=0.0))
    assert by_time.images != plan.images
