"""The plugin in QGIS's own executables, as a new QGIS user has it: a fresh profile, the
plugin from its ZIP, *Install dependencies*, then the algorithms, in ``qgis_process.bin``
(headless) and in the desktop ``qgis.bin`` under Xvfb, with QGIS's pip present and hidden.
Each plan is held against the command line's numbers for the same area and camera. Run by
scripts/qgis-tests.sh (``-m qgis``); under CI=true a skip is a failure.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, SAMPLES
from tests.qgis import apps

pytestmark = pytest.mark.qgis

PADDOCK = SAMPLES / "paddock_with_dam.geojson"


def _skip_or_fail(reason):
    if os.environ.get("CI") == "true":
        pytest.fail("CI=true: the QGIS tests may not be skipped: " + reason)
    pytest.skip(reason)


@pytest.fixture(scope="module")
def tools():
    lacking = apps.missing_tools()
    if lacking:
        _skip_or_fail("missing " + ", ".join(lacking) + " (make test installs them on Debian)")
    return apps.wheels_folder()


@pytest.fixture(scope="module")
def cli_plan():
    """What ``flightplan plan`` says for the paddock with the dialog's defaults: DJI Mavic 3
    Enterprise, 60 m, 80/60 %, the camera's trigger interval, the faster long side."""
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "flightplan_gis",
            "plan",
            str(PADDOCK),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "60",
            "--json",
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def _hidden_pip_or_skip():
    why = apps.can_hide_pip()
    if why:
        _skip_or_fail("cannot hide QGIS's pip: " + why)


def _same_plan(results, cli):
    assert results["IMAGES"] == cli["images"] and results["STRIPS"] == cli["strips"]
    assert results["FLIGHT_TIME_MIN"] == pytest.approx(cli["flight_time_min"], abs=0.01)
    assert results["GSD_CM_OUT"] == pytest.approx(cli["gsd_cm"], rel=1e-9)
    assert results["AZIMUTH_DEG"] == pytest.approx(cli["azimuth_deg"], abs=1e-3)


@pytest.mark.parametrize(
    "hide_pip, from_folder",
    [(False, True), (True, True), (True, False)],
    ids=["pip-wheels-folder", "no-pip-wheels-folder", "no-pip-package-index"],
)
def test_qgis_process_fresh_profile_install_and_plan(tools, cli_plan, tmp_path, hide_pip, from_folder):
    if hide_pip:
        _hidden_pip_or_skip()
    config = apps.fresh_profile(tmp_path)
    listed = apps.qgis_process(config, ["list"], hide_pip)
    assert listed.returncode == 0, listed.stderr[-2000:]
    ours = [line.split()[0] for line in listed.stdout.splitlines() if line.strip().startswith("flightplan:")]
    # Debian's QGIS has no shapely 2: the installer, and each algorithm standing in its place
    assert {"flightplan:install_dependencies", "flightplan:plan_survey"} <= set(ours) and len(ours) == 7
    early = apps.qgis_process(config, ["run", "flightplan:plan_survey", "--", f"INPUT={PADDOCK}"], hide_pip)
    said = early.stdout + early.stderr
    assert early.returncode != 0 and "shapely" in said and "Install dependencies" in said, said[-2000:]
    assert "Algorithm not found" not in said
    params = {"WHEELS": tools} if from_folder else {}
    inst = apps.run_algorithm(config, "flightplan:install_dependencies", params, hide_pip)
    log = " ".join(inst["log"].get("info", []))
    assert ("own wheel installer" in log) == hide_pip, log
    folder = Path(inst["results"]["FOLDER"])
    assert folder.is_relative_to(config) and (folder / "shapely").is_dir() and not (folder / "numpy").exists()
    out = tmp_path / "out"
    out.mkdir()
    res = apps.run_algorithm(
        config,
        "flightplan:plan_survey",
        {
            "INPUT": PADDOCK,
            "OUTPUT_STATIONS": out / "st.gpkg",
            "OUTPUT_FOOTPRINTS": out / "fp.gpkg",
            "OUTPUT_LINES": out / "ln.gpkg",
            "OUTPUT_MISSION_DIR": out / "missions",
        },
        hide_pip,
    )  # the rest: defaults
    _same_plan(res["results"], cli_plan)
    # the defaults' mission formats: the Mavic 3 Enterprise flies DJI Pilot 2, so WPML is written too
    assert sorted(p.name for p in (out / "missions").iterdir()) == [
        "paddock_with_dam.plan",
        "paddock_with_dam.waypoints",
        "paddock_with_dam_litchi.csv",
        "paddock_with_dam_wpml.kmz",
    ]
    import pyogrio

    assert len(pyogrio.read_dataframe(out / "st.gpkg")) == cli_plan["images"]


def test_qgis_process_mission_formats_follow_the_command_lines_rule(tools, tmp_path):
    """Zenmuse P1 with the Matrice 350 chosen: WPML is written (it was silently left out);
    with no aircraft for a camera that fits several, the log says why WPML is left out."""
    config = apps.fresh_profile(tmp_path)
    apps.run_algorithm(config, "flightplan:install_dependencies", {"WHEELS": tools})
    common = {
        "INPUT": PADDOCK,
        "CAMERA": "DJI Zenmuse P1",
        "FOCAL_MM": 35,
        "HEIGHT_M": 100,
        "OUTPUT_STATIONS": "memory:",
        "OUTPUT_FOOTPRINTS": "memory:",
        "OUTPUT_LINES": "memory:",
    }
    m350 = apps.run_algorithm(
        config, "flightplan:plan_survey", {**common, "DRONE": 5, "OUTPUT_MISSION_DIR": tmp_path / "m350"}
    )
    assert (tmp_path / "m350" / "paddock_with_dam_wpml.kmz").exists(), m350["log"]
    none = apps.run_algorithm(config, "flightplan:plan_survey", {**common, "OUTPUT_MISSION_DIR": tmp_path / "any"})
    assert not (tmp_path / "any" / "paddock_with_dam_wpml.kmz").exists()
    warned = " ".join(none["log"].get("warning", []) + none["log"].get("info", []))
    assert "No DJI WPML mission written" in warned and "--drone" not in warned


def _photos_for_the_check(tmp_path):
    """The paddock's plan flown by the simulator with strips 2 and 3 left out, and what
    ``flightplan check`` says of those photos."""
    plan_dir, photos = tmp_path / "plan", tmp_path / "photos"
    run = [sys.executable, "-m", "flightplan_gis"]
    subprocess.run(
        run
        + [
            "plan",
            str(PADDOCK),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "60",
            "--out",
            str(plan_dir),
            "--format",
            "gpkg",
        ],
        check=True,
        capture_output=True,
    )
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "simulate_photos.py"),
            str(plan_dir / "paddock_with_dam.gpkg"),
            str(photos),
            "--leave-out",
            "2,3",
        ],
        check=True,
        capture_output=True,
    )
    r = subprocess.run(run + ["check", str(photos), "--area", str(PADDOCK), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return photos, json.loads(r.stdout)


@pytest.mark.parametrize("hide_pip", [False, True], ids=["pip-package-index", "no-pip-wheels-folder"])
def test_desktop_end_to_end(tools, cli_plan, tmp_path, hide_pip):
    """The desktop under Xvfb: Install from ZIP, the message bar's button, Plan survey, Plan
    corridor survey and Check flight photos in their dialogs on their defaults (each run's
    layers in their order and with their styles as QGIS draws them), Survey report; the
    screenshots the guide shows; then QGIS quits cleanly."""
    if hide_pip:
        _hidden_pip_or_skip()
    photos, cli_check = _photos_for_the_check(tmp_path)
    job = {
        "zip": str(apps.plugin_zip()),
        "area": str(PADDOCK),
        "report_dir": str(tmp_path / "report"),
        "out": str(tmp_path / "found.json"),
        "photos": str(photos),
        "centreline": str(SAMPLES / "road_centreline.geojson"),
        "wheels": str(tools) if hide_pip else None,
        # the guide's screenshots, taken once (scripts/render_plugin_picture.py keeps them)
        "screens": None if hide_pip else str(tmp_path / "screens"),
    }
    if job["screens"]:
        Path(job["screens"]).mkdir()
    (tmp_path / "job.json").write_text(json.dumps(job))
    config = tmp_path / "qgis-config"
    (config / "profiles" / "default").mkdir(parents=True)  # empty: a new user's QGIS
    r = apps.desktop(
        config, ROOT / "tests" / "qgis" / "desktop_e2e.py", hide_pip, {"FLIGHTPLAN_E2E": str(tmp_path / "job.json")}
    )
    found = json.loads((tmp_path / "found.json").read_text())
    assert "error" not in found, found["error"]
    assert r.returncode == 0, r.stderr[-3000:]  # no crash, at the plan or at exit
    assert found["active"] and found["buttons"] == 1
    # before the install each algorithm stands in its place, saying it needs the packages first
    assert found["before"] == found["after"] and len(found["after"]) == 7
    waiting = [t for t in found["before_titles"] if t.endswith("(install dependencies first)")]
    assert len(waiting) == 6 and not any("install dependencies first" in t for t in found["after_titles"])
    assert found["install_title"] == "Install dependencies"
    assert found["buttons_after"] == 0  # the "needs packages" message is gone once they are there
    assert "flightplan:plan_corridor" in found["after"]
    _same_plan(found["plan"], cli_plan)
    name = "paddock_with_dam"
    assert found["layer_order"] == [
        f"Camera stations – {name}",
        f"Flight lines – {name}",
        f"Survey area – {name}",
        f"Footprints – {name}",
        name,
    ]
    assert found["report"] == [f"{name}_report.html", f"{name}_report.pdf"]
    assert found["check"]["PHOTOS"] == cli_check["photos"]
    assert found["check"]["PROMISED_PCT"] == pytest.approx(cli_check["promised_pct"], abs=0.01)
    assert found["check"]["PROMISED_PCT"] < 99  # the middle of two strips is missing
    _layers_as_drawn(found["loaded"], found)
    if job["screens"]:
        _screenshots(Path(job["screens"]))


def _opaque(colour):
    return colour is not None and colour[3] > 0


def _layers_as_drawn(loaded, found):
    """Each algorithm's loaded outputs, top to bottom, styled so that none hides another."""

    # the algorithms whose outputs are layers; the others write files or print figures
    assert set(loaded) == {"plan_survey", "plan_corridor", "check_photos"}
    for alg in ("plan_survey", "plan_corridor"):
        layers = loaded[alg]
        titles = [d["name"].split(" – ")[0] for d in layers]
        assert titles == ["Camera stations", "Flight lines", "Survey area", "Footprints"], (alg, titles)
        by = dict(zip(titles, layers))
        stations, lines, area, feet = (by[t] for t in titles)
        # the footprints: outlines only, so the hundreds of them hide nothing beneath
        assert all(not _opaque(sl["fill"]) and _opaque(sl["outline"]) for sym in feet["symbols"] for sl in sym)
        assert feet["features"] == stations["features"] > 0
        # the area's outline drawn, its inside left clear
        assert all(not _opaque(sl["fill"]) and sl["outline"][3] == 255 for sym in area["symbols"] for sl in sym)
        assert stations["labels"] and stations["renderer"] == "singleSymbol"
        assert any(sl["type"] == "ArrowLine" for sym in lines["symbols"] for sl in sym)  # the flying direction
    assert loaded["plan_survey"][0]["features"] == found["plan"]["IMAGES"]
    assert loaded["plan_corridor"][0]["features"] == found["corridor"]["IMAGES"]

    check = loaded["check_photos"]
    titles = [d["name"].split(" – ")[0] for d in check]
    # the gaps above the footprints as flown, whose flagged fill would cover the gaps blamed on them
    assert titles[:2] == ["Gaps", "Photo footprints as flown"], titles
    gaps, flown = check[0], check[1]
    assert gaps["features"] > 0 and all(sl["fill"][3] >= 100 for sym in gaps["symbols"] for sl in sym)
    assert flown["features"] == found["check"]["PHOTOS"]
    # every legend entry of the footprints is named: flagged and usable
    assert flown["renderer"] == "RuleRenderer" and len(flown["legend"]) == 2 and all(flown["legend"])

    # each run's outputs one block in the layer tree, never loaded into the middle of another's
    # (the user's own layers, added above the one selected, may stand anywhere)
    runs = [run for _, run in found["tree"] if run]
    assert len(set(runs)) == 3, found["tree"]
    for run in set(runs):
        at = [i for i, r in enumerate(runs) if r == run]
        assert at == list(range(at[0], at[-1] + 1)), found["tree"]


def _screenshots(folder):
    """The guide's screenshots: the desktop after each algorithm, each dialog filled in."""
    from PIL import Image

    names = sorted(p.name for p in folder.glob("*.png"))
    assert names == [
        "plugin_check_photos.png",
        "plugin_check_photos_dialog.png",
        "plugin_plan_corridor.png",
        "plugin_plan_corridor_dialog.png",
        "plugin_plan_survey.png",
        "plugin_plan_survey_dialog.png",
    ]
    for name in names:
        with Image.open(folder / name) as im:
            assert im.width >= 800 and im.height >= 600, (name, im.size)
            # a window drawn, not a blank grab: many colours
            assert len(im.convert("RGB").getcolors(maxcolors=1 << 20) or []) > 200, name
