"""No silent wrong plan at the command line: tracebacks that became one line, valid inputs
that were refused, and runs that changed the output folder when they failed."""

import errno
import json
import os
import subprocess
import sys

import numpy as np
import pyogrio
import pytest
import shapely

from flightplan_gis.cli import app as cli
from tests.conftest import SAMPLES
from tests.test_bad_inputs import check

PLAN = ["plan", "--camera", "Canon EOS 6D", "--focal", "24", "--height", "30"]


def run(*args):
    """The command in a fresh interpreter: exit code, stdout, stderr."""
    return subprocess.run([sys.executable, "-m", "flightplan_gis.cli", *args], capture_output=True, text=True)


def main(*args):
    """The command in this process (argv as strings)."""
    return cli.main([str(a) for a in args])


# --- case 10: tracebacks --------------------------------------------------------------------


def test_the_planners_own_geopackage_is_an_area(tmp_path, capsys):
    """It holds a non-spatial table (plan_summary): that raised 'DataFrame' object has no
    attribute 'crs'."""
    assert main(*PLAN, SAMPLES / "football_field.kml", "--out", tmp_path, "--format", "gpkg") == 0
    assert main(*PLAN, tmp_path / "football_field.gpkg", "--json") == 0


def _dem(path, width, height, transform, crs="EPSG:4326", value=100.0):
    import rasterio

    with rasterio.open(
        path, "w", driver="GTiff", width=width, height=height, count=1, dtype="float32", crs=crs, transform=transform
    ) as d:
        d.write(np.full((1, height, width), value, "float32"))


@pytest.mark.slow
def test_coarse_and_global_dems_plan(tmp_path, capsys):
    """A one-pixel DEM raised WindowError; a global EPSG:4326 DEM was refused as 'does not
    cover the area: 100.0 %'."""
    from rasterio.transform import from_origin

    _dem(tmp_path / "one.tif", 1, 1, from_origin(151.5, -32.7, 0.5, 0.5))
    _dem(tmp_path / "world.tif", 360, 180, from_origin(-180, 90, 1, 1))
    for dem in ("one.tif", "world.tif"):
        assert main(*PLAN, SAMPLES / "hill_site.geojson", "--dem", tmp_path / dem, "--json") == 0
        out = json.loads(capsys.readouterr().out)
        assert out["home_ground_m"] == pytest.approx(100.0)


def test_truncated_dem_is_one_line(tmp_path):
    trunc = tmp_path / "trunc.tif"
    trunc.write_bytes((SAMPLES / "hill_dem.tif").read_bytes()[:3000])
    out = tmp_path / "out"
    check(run(*PLAN, SAMPLES / "hill_site.geojson", "--dem", trunc, "--out", out), "damaged or truncated", out)


@pytest.mark.slow
def test_multipolygon_area_over_a_dem(tmp_path, capsys):
    """'MultiPolygon' object has no attribute 'exterior'."""
    d = 0.0008

    def sq(dx):
        return [
            [
                [151.541 + dx, -32.893],
                [151.541 + dx + d, -32.893],
                [151.541 + dx + d, -32.893 + d],
                [151.541 + dx, -32.893 + d],
                [151.541 + dx, -32.893],
            ]
        ]

    fc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"name": "two"},
                "geometry": {"type": "MultiPolygon", "coordinates": [sq(0.0), sq(0.006)]},
            }
        ],
    }
    (tmp_path / "two.geojson").write_text(json.dumps(fc))
    for mode in ("strip", "follow"):
        assert main(*PLAN, tmp_path / "two.geojson", "--dem", SAMPLES / "hill_dem.tif", "--terrain", mode) == 0


def test_disk_full_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from flightplan_gis.export import kml

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "out" / "x.kml"))

    monkeypatch.setattr(kml, "write", full)
    assert main(*PLAN, SAMPLES / "football_field.kml", "--out", tmp_path / "out", "--format", "gpkg,kml") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0]
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@pytest.mark.slow
def test_camera_name_with_markup_and_dollars(tmp_path, capsys):
    """A '$' reached matplotlib's mathtext; a '<script>' reached the KML balloon as markup."""
    cams = tmp_path / "cams.toml"
    cams.write_text(
        '[[camera]]\nname = "Cam $x^2$ <script>alert(1)</script>"\nsensor_width_mm = 13.2\n'
        "sensor_height_mm = 8.8\nimage_width_px = 5472\nimage_height_px = 3648\nfocal_mm = [8.8]\n"
        'source = "test"\n'
    )
    name = "Cam $x^2$ <script>alert(1)</script>"
    assert (
        main(
            "--cameras",
            cams,
            "report",
            SAMPLES / "football_field.kml",
            "--camera",
            name,
            "--height",
            30,
            "--out",
            tmp_path / "r",
        )
        == 0
    )
    assert (
        main(
            "--cameras",
            cams,
            "plan",
            SAMPLES / "football_field.kml",
            "--camera",
            name,
            "--height",
            30,
            "--out",
            tmp_path / "k",
            "--format",
            "kml",
        )
        == 0
    )
    text = (tmp_path / "k" / "football_field.kml").read_text()
    assert "<script>" not in text and "&lt;script&gt;" in text
    assert "<script>" not in (tmp_path / "r" / "football_field_report.html").read_text()


@pytest.mark.parametrize(
    "args,needle",
    [
        (["georef", "--height", "50", "--speed", "1e308", "--gnss-h", "0.02", "--gnss-v", "0.03"], "speed"),
        (
            [
                "options",
                "--size",
                "100x60",
                "--camera",
                "Canon EOS 6D",
                "--focal",
                "24",
                "--min-height",
                "1e308",
                "--step",
                "1e308",
            ],
            "height",
        ),
        (
            [
                "compare",
                str(SAMPLES / "football_field.kml"),
                "--setup",
                "Canon EOS 6D@24",
                "--height",
                "20",
                "--max-area-km2",
                "nan",
            ],
            "finite",
        ),
        (PLAN + [str(SAMPLES / "football_field.kml"), "--out", ""], "--out needs a folder"),
    ],
)
def test_absurd_arguments_are_one_line(args, needle, tmp_path):
    check(run(*args), needle, tmp_path / "none")


def test_camera_file_with_infinite_sensor(tmp_path):
    cams = tmp_path / "cams.toml"
    cams.write_text(
        '[[camera]]\nname = "Inf"\nsensor_width_mm = inf\nsensor_height_mm = 8.8\n'
        'image_width_px = 5472\nimage_height_px = 3648\nfocal_mm = [8.8]\nsource = "test"\n'
    )
    check(
        run("--cameras", cams, "plan", SAMPLES / "football_field.kml", "--camera", "Inf", "--height", "30"),
        "sensor_width_mm",
        tmp_path / "none",
    )


# --- case 11: a failed run changes nothing ----------------------------------------------------


def test_a_folder_in_the_way_changes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(*PLAN, SAMPLES / "football_field.kml", "--out", out, "--format", "kml,kmz,gpkg") == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / "football_field.gpkg").unlink()
    (out / "football_field.gpkg").mkdir()
    code = main(*PLAN, SAMPLES / "football_field.kml", "--height", 40, "--out", out, "--format", "kml,kmz,gpkg")
    assert code == 2
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == {k: v for k, v in before.items() if k != "football_field.gpkg"}
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


def test_a_failed_rename_puts_the_old_files_back(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    assert main(*PLAN, SAMPLES / "football_field.kml", "--out", out, "--format", "kml,gpkg") == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real = os.replace
    calls = {"n": 0, "failed": False}

    def flaky(src, dst):  # the new GeoPackage cannot be renamed in, once
        if not calls["failed"] and str(dst).endswith(".gpkg") and ".part-" in str(src):
            calls["failed"] = True
            raise OSError(errno.EIO, "Input/output error")
        calls["n"] += 1
        return real(src, dst)

    monkeypatch.setattr(os, "replace", flaky)
    assert main(*PLAN, SAMPLES / "football_field.kml", "--height", 40, "--out", out, "--format", "kml,gpkg") == 2
    monkeypatch.setattr(os, "replace", real)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert calls["n"] > 0  # the kml had been renamed in, and was taken out again


def test_stale_flight_files_are_removed(tmp_path, capsys):
    out = tmp_path / "out"
    args = [
        "plan",
        "--camera",
        "DJI Phantom 4 RTK",
        "--gsd",
        "2",
        "--epoch",
        "2.5",
        str(SAMPLES / "paddock_with_dam.kml"),
        "--out",
        str(out),
        "--format",
        "qgc,wpl",
    ]
    assert main(*args, "--endurance-min", 8) == 0
    assert (out / "paddock_with_dam_f2.plan").exists()
    assert main(*args) == 0
    assert sorted(p.name for p in out.iterdir()) == ["paddock_with_dam.plan", "paddock_with_dam.waypoints"]


def test_interrupt_removes_every_temporary(tmp_path, monkeypatch, capsys):
    """SIGTERM is turned into the same unwinding as Ctrl-C (cli.app._terminate), which removes
    the staged files and SQLite's journal beside a half-written GeoPackage."""
    from flightplan_gis.export import gpkg

    real = gpkg.write

    def killed(plan, path, **kw):
        real(plan, path, **kw)
        open(f"{path}-journal", "w").close()
        cli._terminate(15, None)

    monkeypatch.setattr(gpkg, "write", killed)
    out = tmp_path / "out"
    assert main(*PLAN, SAMPLES / "football_field.kml", "--out", out, "--format", "kml,gpkg") == 130
    assert list(out.iterdir()) == []


def test_long_feature_names_fit_in_a_file_name(tmp_path, capsys):
    long = "Ü" * 200
    fc = json.loads((SAMPLES / "football_field.geojson").read_text())
    fc["features"][0]["properties"]["name"] = long
    (tmp_path / "long.geojson").write_text(json.dumps(fc))
    out = tmp_path / "out"
    assert main(*PLAN, tmp_path / "long.geojson", "--out", out, "--format", "all") == 0
    assert all(len(p.name.encode()) <= 255 for p in out.iterdir())


# --- case 13: valid inputs -----------------------------------------------------------------------


def test_kml_with_a_one_point_track(tmp_path, capsys):
    kml = (SAMPLES / "football_field.kml").read_text()
    kml = kml.replace(
        "</Document>",
        "<Placemark><name>track</name><gx:Track><when>2020-01-01T00:00:00Z</when>"
        "<gx:coord>151.7037 -32.8938 10</gx:coord></gx:Track></Placemark></Document>",
    )
    if "xmlns:gx" not in kml:
        kml = kml.replace(
            'xmlns="http://www.opengis.net/kml/2.2"',
            'xmlns="http://www.opengis.net/kml/2.2" xmlns:gx="http://www.google.com/kml/ext/2.2"',
            1,
        )
    (tmp_path / "track.kml").write_text(kml)
    assert main(*PLAN, tmp_path / "track.kml", "--json") == 0
    assert json.loads(capsys.readouterr().out)["area_m2"] == pytest.approx(6000, rel=0.01)


def test_wgs84_geopackage_across_the_antimeridian(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(
            *PLAN,
            "--height",
            60,
            "--corners",
            "-16.49,179.99;-16.49,-179.99;-16.5,-179.99;-16.5,179.99",
            "--out",
            out,
            "--format",
            "gpkg",
            "--crs",
            "wgs84",
        )
        == 0
    )
    for layer in ("footprints", "survey_area", "flight_lines"):
        df = pyogrio.read_dataframe(out / "corners.gpkg", layer=layer)
        widest = max(p.bounds[2] - p.bounds[0] for g in df.geometry for p in shapely.get_parts(g))
        assert widest < 0.05, layer  # no part 359 degrees wide


def test_unclosed_ring_is_one_line(tmp_path):
    (tmp_path / "open.geojson").write_text(
        json.dumps(
            {
                "type": "FeatureCollection",
                "features": [
                    {
                        "type": "Feature",
                        "properties": {},
                        "geometry": {
                            "type": "Polygon",
                            "coordinates": [[[151.7, -32.9], [151.701, -32.9], [151.701, -32.899]]],
                        },
                    }
                ],
            }
        )
    )
    check(run(*PLAN, tmp_path / "open.geojson"), "closed", tmp_path / "none")
