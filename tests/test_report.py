"""The survey report: the numbers in the HTML equal the plan's; the PDF has its pages."""

import json
from html.parser import HTMLParser

import pytest
from pypdf import PdfReader

from flightplan_gis.area import SurveyArea
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey
from flightplan_gis.planning import pipeline
from flightplan_gis.report import camera_settings, options_for, write_report
from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process


class Keyed(HTMLParser):
    """Collects the text of every element with a data-key, and the chosen options row."""

    def __init__(self):
        super().__init__()
        self.values, self.stack, self.rows, self.chosen, self.imgs = {}, [], [], None, 0
        self._row = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img" and a.get("src", "").startswith("data:image/png;base64,"):
            self.imgs += 1
        if tag == "tr" and "data-height" in a:
            self._row = {"height": float(a["data-height"]), "chosen": a.get("class") == "chosen"}
            self.rows.append(self._row)
        self.stack.append(a.get("data-key"))

    def handle_endtag(self, tag):
        if self.stack:
            self.stack.pop()
        if tag == "tr":
            self._row = None

    def handle_data(self, data):
        key = self.stack[-1] if self.stack else None
        if key:
            if self._row is not None:
                self._row[key] = data
            else:
                self.values[key] = data


@pytest.fixture(scope="module", params=["football_field", "quarry_l_shape", "paddock_with_dam"])
def rendered(request, db, tmp_path_factory):
    area = SurveyArea.read(SAMPLES / f"{request.param}.geojson")
    # the thesis's worked example: its base, no position error's slack
    plan = plan_survey(area, ImagingSetup(db.get("Sony SLT-A99"), 35), PlanSettings(height_m=50, position_error_m=0.0))
    out = tmp_path_factory.mktemp(request.param)
    html_path, pdf_path = write_report(plan, out)
    parser = Keyed()
    parser.feed(html_path.read_text(encoding="utf-8"))
    return plan, parser, pdf_path


@pytest.mark.slow
def test_summary_numbers_equal_the_plan(rendered):
    plan, p, _ = rendered
    s = plan.summary().to_dict()
    v = p.values
    assert int(v["images"]) == s["images"] and int(v["strips"]) == s["strips"]
    assert int(v["images_thesis"]) == s["images_thesis"] and int(v["flights"]) == s["flights"]
    assert float(v["gsd_cm"]) == pytest.approx(s["gsd_cm"], abs=0.005)
    assert float(v["sigma_xy_mm"]) == pytest.approx(s["sigma_xy_mm"], abs=0.05)
    assert float(v["sigma_z_mm"]) == pytest.approx(s["sigma_z_mm"], abs=0.05)
    assert float(v["flight_time_min"]) == pytest.approx(s["flight_time_min"], abs=0.05)
    assert float(v["area_m2"]) == pytest.approx(s["area_m2"], abs=0.5)
    assert int(v["images_laid_out"]) == s["images_laid_out"] >= s["images"]
    assert float(v["promised"]) == pytest.approx(s["coverage"]["promised"] * 100, abs=0.05)
    assert v["long_side"] == s["long_side"]
    # Wade 2014 section 3.3.2: the Sony SLT-A99 with 35 mm at 50 m gives 4.3 mm and 21 mm
    assert float(v["sigma_xy_mm"]) == pytest.approx(4.3, abs=0.05)
    assert float(v["sigma_z_mm"]) == pytest.approx(21, abs=0.5)
    assert p.imgs == 2  # map and height plot, embedded


@pytest.mark.slow
def test_options_table_marks_the_chosen_height(rendered):
    plan, p, _ = rendered
    assert len(p.rows) == 8
    chosen = [r for r in p.rows if r["chosen"]]
    assert len(chosen) == 1 and chosen[0]["height"] == plan.height_m
    table = options_for(plan)
    for r, t in zip(p.rows, table.rows):
        assert int(r["images_thesis"]) == t["images_thesis"]
        assert float(r["sigma_z_mm"]) == pytest.approx(t["sigma_z_mm"], abs=0.05)


@pytest.mark.slow
def test_camera_settings_in_the_report(rendered):
    plan, p, _ = rendered
    cam = camera_settings(plan)
    assert p.values["shutter_05px_s"] == f"1/{1 / cam['shutter_05px_s']:.0f}"
    assert cam["shutter_1px_s"] == pytest.approx(2 * cam["shutter_05px_s"])
    assert p.values["f_stop_coc1px"].startswith("f/")


@pytest.mark.slow
def test_pdf_has_its_pages(rendered):
    plan, _, pdf = rendered
    reader = PdfReader(str(pdf))
    assert len(reader.pages) == 3
    text = reader.pages[0].extract_text()
    assert plan.area.name in text and str(plan.images) in text
    assert "Direct georeferencing" in reader.pages[2].extract_text()


@pytest.mark.slow
def test_report_is_deterministic(db, tmp_path):
    area = SurveyArea.read(SAMPLES / "football_field.geojson")
    plan = plan_survey(area, ImagingSetup(db.get("Canon EOS 6D"), 24), PlanSettings(height_m=20))
    a = write_report(plan, tmp_path / "a")
    b = write_report(plan, tmp_path / "b")
    assert a[0].read_bytes() == b[0].read_bytes() and a[1].read_bytes() == b[1].read_bytes()


def run(*args):
    return flightplan_in_process(*args)


@pytest.mark.slow
def test_compare_cli_thesis_figure_33(tmp_path, monkeypatch):
    """Wade 2014 fig. 33: with the same focal length, cameras take the same flight time;
    the Sony with a 20 mm lens is faster."""
    # the lines' cells not woven: the 6D's and the D800's sensors, 0.1 mm apart, weave their
    # slightly different lines a second apart (the next test)
    monkeypatch.setattr(pipeline, "WEAVE", False)
    r = run(
        "compare",
        str(SAMPLES / "football_field.kml"),
        "--setup",
        "Canon EOS 6D@24",
        "--setup",
        "Nikon D800@24",
        "--setup",
        "Sony SLT-A99@20",
        "--height",
        "20",
        "--json",
        "--plot",
        str(tmp_path / "c.png"),
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert rows[0]["flight_time_min"] == rows[1]["flight_time_min"] > rows[2]["flight_time_min"]
    assert rows[1]["gsd_mm"] < rows[0]["gsd_mm"]
    assert (tmp_path / "c.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = run("compare", str(SAMPLES / "football_field.kml"), "--setup", "Canon EOS 6D@wide", "--height", "20")
    assert bad.returncode == 2 and "millimetres" in bad.stderr


def test_compare_cli_thesis_figure_33_woven_within_a_second():
    """Wade 2014 fig. 33 as the planner flies it by default, its lines woven where that is
    shorter: the two cameras with a 24 mm lens within a second of each other, the Sony with a
    20 mm lens faster."""
    r = run(
        "compare", str(SAMPLES / "football_field.kml"), "--setup", "Canon EOS 6D@24", "--setup", "Nikon D800@24",
        "--setup", "Sony SLT-A99@20", "--height", "20", "--json",
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert abs(rows[0]["flight_time_min"] - rows[1]["flight_time_min"]) <= 1.0 / 60.0 + 0.005
    assert min(rows[0]["flight_time_min"], rows[1]["flight_time_min"]) > rows[2]["flight_time_min"]


@pytest.mark.slow
def test_options_plot_and_report_cli(tmp_path):
    r = run(
        "options",
        "--size",
        "100x60",
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "28",
        "--min-height",
        "20",
        "--plot",
        str(tmp_path / "h.png"),
    )
    assert r.returncode == 0 and (tmp_path / "h.png").stat().st_size > 1000
    r = run(
        "report",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "20",
        "--out",
        str(tmp_path / "rep"),
    )
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "rep").iterdir()) == [
        "football_field_report.html",
        "football_field_report.pdf",
    ]


def _drawn(fig):
    """What the map drew: station points, footprint polygons, text labels, legend entries."""
    from matplotlib.collections import PathCollection, PolyCollection

    ax = fig.axes[0]
    points = sum(len(c.get_offsets()) for c in ax.collections if isinstance(c, PathCollection))
    polys = sum(len(c.get_paths()) for c in ax.collections if type(c) is PolyCollection)
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    return points, polys, ax.texts, legend


@pytest.mark.slow
def test_the_map_of_a_100_km2_plan_draws_what_a_reader_can_see(db):
    """10 km x 10 km at 120 m: 60,000 stations 30 m apart on strips 50 m apart, 1 px about
    21 m. Drawn as dots and lines these were one black blob, and 123 flights one legend
    taller than the map; now the flights are drawn as the ground each covers, numbered where
    the numbers do not collide, and the map says what it left out."""
    import numpy as np
    from shapely.geometry import box

    from flightplan_gis.report_figures import LABEL_PX, map_scale, plan_map
    from tests.helpers import area_from_metres

    plan = plan_survey(
        area_from_metres(box(-5000, -5000, 5000, 5000), "big"),
        ImagingSetup(db.get("DJI Mavic 3 Enterprise"), 12.29),
        PlanSettings(height_m=120),
    )
    assert plan.images > 40_000 and len(plan.flights) > 50
    fig = plan_map(plan)
    points, polys, texts, legend = _drawn(fig)
    assert points == 1 and polys == 0  # home alone; no station, no footprint
    assert len(legend) <= 4, legend
    notes = [t.get_text() for t in texts if "too dense" in t.get_text()]
    assert notes and "stations" in notes[0] and "footprints" in notes[0]
    px = map_scale(plan)
    xy = np.array([t.get_position() for t in texts if t.get_text().isdigit()])
    assert len(xy) >= 10
    d = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))
    assert d[np.triu_indices(len(xy), 1)].min() > LABEL_PX * px


def test_the_map_of_a_field_draws_every_station_and_footprint(db):
    from flightplan_gis.report_figures import plan_map

    plan = plan_survey(
        SurveyArea.read(SAMPLES / "football_field.kml"),
        ImagingSetup(db.get("Canon EOS 6D"), 24.0, epoch_s=2.0),
        PlanSettings(height_m=20),
    )
    points, polys, texts, legend = _drawn(plan_map(plan))
    assert points == plan.images + 1 and polys == plan.images
    assert not [t for t in texts if "too dense" in t.get_text()]
    assert "camera stations" in legend and "flight path" in legend


def test_compare_weighs_the_path_outside_as_a_plan_does(db):
    """``compare --outside-weight`` chooses each setup's azimuth and sensor side as
    ``plan --outside-weight`` does: the quarry with the Canon EOS 6D at 60 m flies 20.16 min
    by flight time alone (1.4 km outside) and 20.81 min with a metre outside counted six times
    (0.24 km outside)."""
    area = SAMPLES / "quarry_l_shape.geojson"
    cam = db.get("Canon EOS 6D")
    times = {}
    for w in ("0", "5"):
        r = run("compare", str(area), "--setup", "Canon EOS 6D@24", "--height", "60", "--outside-weight", w, "--json")
        assert r.returncode == 0, r.stderr
        times[w] = json.loads(r.stdout)[0]["flight_time_min"]
        plan = plan_survey(
            SurveyArea.read(area),
            ImagingSetup(cam, 24.0, epoch_s=cam.default_interval_s),
            PlanSettings(height_m=60, outside_weight=float(w)),
        )
        assert times[w] == plan.summary().flight_time_min
    assert times["0"] < times["5"]
    bad = run("compare", str(area), "--setup", "Canon EOS 6D@24", "--height", "60", "--outside-weight", "-1")
    assert bad.returncode == 2 and "--outside-weight" in bad.stderr and "Traceback" not in bad.stderr
