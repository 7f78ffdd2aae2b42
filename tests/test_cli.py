"""The command line: outputs, and one-line errors with exit code 2 and no traceback."""

import json
import subprocess
import sys

import pytest

from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process

FLIGHTPLAN = [sys.executable, "-m", "flightplan_gis.cli"]


def run(*args, cwd=None):
    """In-process (main(argv)); test_subprocess_exit_codes runs the real command."""
    return flightplan_in_process(*args, cwd=cwd)


def run_process(*args, cwd=None):
    return subprocess.run([*FLIGHTPLAN, *args], capture_output=True, text=True, cwd=cwd)


def assert_user_error(r, needle):
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert needle.lower() in lines[0].lower(), lines[0]


def test_cameras_json():
    r = run("cameras", "--json")
    assert r.returncode == 0
    cams = json.loads(r.stdout)
    keys = {
        "name",
        "sensor_width_mm",
        "sensor_height_mm",
        "image_width_px",
        "image_height_px",
        "focal_mm",
        "min_interval_s",
        "source",
    }
    assert all(keys <= set(c) for c in cams)
    assert all(isinstance(c["focal_mm"], list) for c in cams)


def test_cameras_show():
    r = run("cameras", "show", "Sony", "SLT-A99")
    assert r.returncode == 0 and "6000 x 4000" in r.stdout


def test_options_json_football_field():
    r = run(
        "options",
        "--size",
        "100x60",
        "--camera",
        "Nikon D800",
        "--focal",
        "20",
        "--min-height",
        "20",
        "--step",
        "10",
        "--count",
        "2",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)["rows"]
    assert [row["images_thesis"] for row in rows] == [98, 50]  # Wade 2014, section 3.2


def test_options_csv(tmp_path):
    out = tmp_path / "t.csv"
    r = run(
        "options",
        "--size",
        "100x60",
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--min-height",
        "20",
        "--csv",
        str(out),
    )
    assert r.returncode == 0
    lines = out.read_text().splitlines()
    assert lines[0].startswith("height_m,gsd_mm") and len(lines) == 9


def test_options_corners_dms():
    corners = "32°53'36\"S 151°42'10\"E;32°53'36\"S 151°42'14\"E;32°53'38\"S 151°42'14\"E;32°53'38\"S 151°42'10\"E"
    r = run(
        "options", "--corners", corners, "--camera", "Canon EOS 6D", "--focal", "24", "--min-height", "20", "--json"
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    # 4" of longitude at 32.9 S is about 104 m, 2" of latitude about 62 m
    assert sorted([d["dx_m"], d["dy_m"]]) == [pytest.approx(61.6, abs=1), pytest.approx(104, abs=1.5)]
    assert "images" in d["rows"][0]


def test_georef_json():
    r = run(
        "georef",
        "--height",
        "50",
        "--speed",
        "5",
        "--gnss-h",
        "0.02",
        "--gnss-v",
        "0.03",
        "--roll-pitch-deg",
        "0.05",
        "--sync-ms",
        "100",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"position_m", "tilt_m", "yaw_m", "sync_m", "horizontal_m", "vertical_m"} <= set(d)
    assert d["sync_m"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    "args,needle",
    [
        (
            ["options", "--size", "100x60", "--camera", "Nikon D8000", "--focal", "20", "--min-height", "20"],
            "Nikon D800",
        ),
        (["options", "--size", "100x60", "--camera", "Nikon D800", "--focal", "0", "--min-height", "20"], "focal"),
        (["options", "--size", "100x60", "--camera", "Nikon D800", "--focal", "-5", "--min-height", "20"], "focal"),
        (
            [
                "options",
                "--size",
                "100x60",
                "--camera",
                "Nikon D800",
                "--focal",
                "20",
                "--forward",
                "99",
                "--min-height",
                "20",
            ],
            "overlap",
        ),
        (
            [
                "options",
                "--size",
                "100x60",
                "--camera",
                "Nikon D800",
                "--focal",
                "20",
                "--side",
                "-1",
                "--min-height",
                "20",
            ],
            "overlap",
        ),
        (
            [
                "options",
                "--size",
                "100x60",
                "--camera",
                "Nikon D800",
                "--focal",
                "20",
                "--epoch",
                "0",
                "--min-height",
                "20",
            ],
            "interval",
        ),
        (["options", "--size", "100x60", "--camera", "Nikon D800", "--focal", "20", "--min-height", "0"], "height"),
        (["options", "--size", "100by60", "--camera", "Nikon D800", "--focal", "20", "--min-height", "20"], "DXxDY"),
        (
            [
                "options",
                "--corners",
                "32°53'99\"S 151°42'10\"E;a;b;c",
                "--camera",
                "Nikon D800",
                "--focal",
                "20",
                "--min-height",
                "20",
            ],
            "cannot read",
        ),
        (["options", "--size", "100x60", "--camera", "Nikon D800", "--min-height", "20"], "--focal"),
        (
            ["options", "--size", "100x60", "--camera", "DJI Phantom 4 Pro", "--epoch", "1", "--min-height", "20"],
            "minimum",
        ),
        (
            [
                "plan",
                str(SAMPLES / "football_field.kml"),
                "--camera",
                "Nikon D800",
                "--focal",
                "20",
                "--height",
                "20",
                "--gsd",
                "1",
            ],
            "--height",
        ),
        (
            ["plan", str(SAMPLES / "missing.kml"), "--camera", "Nikon D800", "--focal", "20", "--height", "20"],
            "does not exist",
        ),
        (
            ["plan", str(SAMPLES / "football_field.kml"), "--camera", "Nikon D800", "--focal", "20", "--height", "abc"],
            "number",
        ),
    ],
)
def test_bad_input_is_one_line_exit_2(args, needle):
    assert_user_error(run(*args), needle)


def test_plan_json_keys():
    r = run(
        "plan",
        str(SAMPLES / "football_field.geojson"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "20",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    for k in (
        "utm_epsg",
        "area_m2",
        "azimuth_deg",
        "strips",
        "images",
        "images_thesis",
        "path_length_m",
        "flight_time_min",
        "flights",
        "gsd_cm",
        "sigma_xy_mm",
        "sigma_z_mm",
        "max_speed_ms",
        "speed_ms",
        "shutter_s",
        "coverage",
    ):
        assert k in d
    assert d["utm_epsg"] == 32756
    assert d["area_m2"] == pytest.approx(6000, rel=1e-3)
    assert d["coverage"]["seen_2"] == 1.0


def test_subprocess_exit_codes(tmp_path):
    """The real command (python -m flightplan_gis.cli): a user error is exit code 2 and one
    line without traceback; a plan is exit code 0 with its files; no argument prints help."""
    bad = run_process(
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "-5",
        "--out",
        str(tmp_path / "x"),
    )
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1 and "Traceback" not in bad.stderr
    assert not (tmp_path / "x").exists()
    ok = run_process(
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "20",
        "--out",
        str(tmp_path / "o"),
        "--format",
        "csv",
    )
    assert ok.returncode == 0 and (tmp_path / "o" / "football_field_stations.csv").exists()
    assert run_process().returncode == 2


def test_json_is_the_librarys_typed_summary(db):
    """--json prints PlanSummary.to_dict(): the CLI computes nothing of its own."""
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.results import Coverage, PlanSummary

    r = run(
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "20",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    plan = plan_survey(
        SurveyArea.read(SAMPLES / "football_field.kml"),
        ImagingSetup(db.get("Canon EOS 6D"), 24),
        PlanSettings(height_m=20, long_side="auto"),
    )
    s = plan.summary()
    assert isinstance(s, PlanSummary) and isinstance(s.coverage, Coverage)
    assert json.loads(r.stdout) == json.loads(json.dumps(s.to_dict()))
    assert "gap_m2" not in s.coverage.to_dict() and "ground_forward_min" not in s.coverage.to_dict()  # not applicable


def test_a_reader_that_leaves_early_is_not_an_error():
    """``flightplan plan ... | head -1``: exit 0 and no error line (the broken pipe used to
    be reported as "cannot write ... nothing was written", exit 2)."""
    import subprocess
    import sys

    p = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "flightplan_gis.cli",
            "options",
            "--size",
            "100x100",
            "--camera",
            "Canon EOS 6D",
            "--focal",
            "24",
            "--min-height",
            "20",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    p.stdout.close()  # before the command (still starting) prints anything
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 0 and "error" not in err, err
