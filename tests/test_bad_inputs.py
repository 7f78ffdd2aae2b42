"""The bad-input corpus (tests/data/bad): exit code 2, one line naming the problem, no
traceback, and no output file left behind."""

import tomllib
from pathlib import Path

import pytest

from tests.conftest import SAMPLES
from tests.helpers import flightplan_in_process

BAD = Path(__file__).parent / "data" / "bad"
EXPECTED = tomllib.loads((BAD / "expected.toml").read_text(encoding="utf-8"))
PLAN = ["plan", "--camera", "Canon EOS 6D", "--focal", "24", "--height", "30", "--format", "all"]


def flightplan(*args):
    """In-process (main(argv)); the subprocess runs stay in test_cli and test_hunt_cli."""
    return flightplan_in_process(*args)


def check(r, needle, out: Path):
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert needle.lower() in lines[0].lower(), lines[0]
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())


@pytest.mark.parametrize("name", sorted(EXPECTED["area"]))
def test_bad_area_file(name, tmp_path):
    out = tmp_path / "out"
    check(flightplan(*PLAN, str(BAD / name), "--out", str(out)), EXPECTED["area"][name], out)


@pytest.mark.parametrize("name", sorted(EXPECTED["cameras"]))
def test_bad_camera_file(name, tmp_path):
    out = tmp_path / "out"
    r = flightplan("--cameras", str(BAD / name), *PLAN, str(SAMPLES / "football_field.kml"), "--out", str(out))
    check(r, EXPECTED["cameras"][name], out)
    assert str(BAD / name) in r.stderr  # names the file


@pytest.mark.parametrize("name", sorted(EXPECTED["dem"]))
def test_bad_dem(name, tmp_path):
    out = tmp_path / "out"
    r = flightplan(*PLAN, str(SAMPLES / "football_field.kml"), "--dem", str(BAD / name), "--out", str(out))
    check(r, EXPECTED["dem"][name], out)


def test_every_corpus_file_has_an_expected_error():
    files = {p.name for p in BAD.iterdir() if p.suffix in (".kml", ".kmz", ".geojson", ".shp", ".toml", ".tif")}
    files.discard("expected.toml")
    assert files == set(EXPECTED["area"]) | set(EXPECTED["cameras"]) | set(EXPECTED["dem"])


@pytest.mark.parametrize(
    "args,needle",
    [
        (["--max-speed", "0"], "speed"),
        (["--max-speed", "80"], "speed"),
        (["--epoch", "-1"], "interval"),
        (["--reserve", "95"], "reserve"),
        (["--home", "200,151"], "latitude"),
        (["--azimuth", "north"], "number"),
        (["--endurance-min", "0.2"], "endurance"),
        # absurd values a real aircraft or camera does not have
        (["--max-speed", "0.004"], "0.5 to 40"),
        (["--epoch", "1e6"], "0.1 to 3600"),
        (["--epoch", "1000"], "slower than the 0.5 m/s"),
        (["--height", "1e300"], "1 to 1500"),
        (["--height", "0.001"], "1 to 1500"),
        (["--focal", "1e-6"], "1 to 2000"),
        (["--max-area-km2", "nan"], "finite"),
        (["--utm-epsg", "4326"], "not a WGS84 UTM zone"),
        (["--format", "shp"], "unknown format"),
        (["--footprints", "-3", "--out", "{out}"], "--footprints"),
    ],
)
def test_bad_plan_arguments(args, needle, tmp_path):
    out = tmp_path / "out"
    args = [a.replace("{out}", str(out)) for a in args]
    r = flightplan(*PLAN, str(SAMPLES / "football_field.kml"), *args)
    check(r, needle, out)


def test_output_folder_that_cannot_be_written(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("")
    r = flightplan(*PLAN, str(SAMPLES / "football_field.kml"), "--out", str(blocker / "sub"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_height_above_the_limit_warns(tmp_path):
    r = flightplan(
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "150",
        "--json",
    )
    assert r.returncode == 0
    assert "above 120 m" in r.stderr
    r = flightplan(
        "plan",
        str(SAMPLES / "football_field.kml"),
        "--camera",
        "Canon EOS 6D",
        "--focal",
        "24",
        "--height",
        "150",
        "--height-warning",
        "200",
        "--json",
    )
    assert "above" not in r.stderr


def test_latin1_names_are_read():
    r = flightplan(*PLAN[:-2], str(BAD.parent / "latin1_names.geojson"), "--feature", "Caf\u00e9 Ried", "--json")
    assert r.returncode == 0, r.stderr
