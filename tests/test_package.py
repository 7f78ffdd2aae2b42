"""The package as a user installs it: the wheel and the sdist built by ``python -m build``,
checked by ``twine check``, the wheel installed into a fresh venv outside the tree, and the
installed ``flightplan`` run on a bundled sample with ``--format all``. An editable install,
or a test inside the tree, would hide a module left out of the wheel.
"""

import json
import os
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

from tests.conftest import ROOT, SAMPLES


@pytest.fixture(scope="module")
def dists(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    r = subprocess.run([sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    wheel = next(out.glob("flightplan_gis-*.whl"))
    sdist = next(out.glob("flightplan_gis-*.tar.gz"))
    return wheel, sdist


@pytest.fixture(scope="module")
def installed(dists, tmp_path_factory):
    """A fresh venv (no system packages, outside the tree) with only the wheel and its
    declared dependencies; returns its bin folder."""
    wheel, _ = dists
    venv = tmp_path_factory.mktemp("user") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    r = subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)],
        capture_output=True,
        text=True,
        cwd=venv.parent,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    return venv / "bin"


@pytest.mark.slow
def test_wheel_and_sdist_hold_every_module_and_data_file(dists):
    wheel, sdist = dists
    import flightplan_gis

    src = {
        p.relative_to(ROOT).as_posix()
        for p in (ROOT / "flightplan_gis").rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        meta = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
        entry = z.read(next(n for n in names if n.endswith(".dist-info/entry_points.txt"))).decode()
    assert src <= names, sorted(src - names)  # cli/, export/, data/cameras.toml, py.typed
    assert f"Version: {flightplan_gis.__version__}" in meta and "License-Expression: MIT" in meta
    assert "Requires-Python: >=3.11" in meta and "Requires-Dist: fiona" not in meta
    assert "flightplan = flightplan_gis.cli:main" in entry
    with tarfile.open(sdist) as t:
        members = {m.name.split("/", 1)[1] for m in t.getmembers() if "/" in m.name}
    assert {"pyproject.toml", "README.md", "LICENSE", "flightplan_gis/data/cameras.toml"} <= members
    r = subprocess.run(
        [sys.executable, "-m", "twine", "check", "--strict", str(wheel), str(sdist)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.slow
def test_installed_command_plans_a_sample_into_every_format(installed, tmp_path):
    import flightplan_gis

    v = subprocess.run([str(installed / "flightplan"), "--version"], capture_output=True, text=True, cwd=tmp_path)
    assert v.returncode == 0 and v.stdout.strip() == f"flightplan {flightplan_gis.__version__}"
    m = subprocess.run(
        [str(installed / "python"), "-m", "flightplan_gis", "--help"], capture_output=True, text=True, cwd=tmp_path
    )
    assert m.returncode == 0 and "plan" in m.stdout
    r = subprocess.run(
        [
            str(installed / "flightplan"),
            "plan",
            str(SAMPLES / "paddock_with_dam.kml"),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "80",
            "--out",
            str(tmp_path / "out"),
            "--format",
            "all",
            "--json",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    outputs = {Path(p).name for p in json.loads(r.stdout)["outputs"]}
    assert {
        "paddock_with_dam.gpkg",
        "paddock_with_dam.kml",
        "paddock_with_dam.kmz",
        "paddock_with_dam.plan",
        "paddock_with_dam.waypoints",
        "paddock_with_dam_wpml.kmz",
    } <= outputs
    assert all((tmp_path / "out" / n).stat().st_size > 0 for n in outputs)
    # the module the venv imports is the installed one, not the tree's
    where = subprocess.run(
        [str(installed / "python"), "-c", "import flightplan_gis; print(flightplan_gis.__file__)"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    ).stdout.strip()
    assert "site-packages" in where and not where.startswith(str(ROOT))


@pytest.mark.slow
def test_an_extra_left_out_is_named_in_one_line(installed, tmp_path):
    """Without the report extra (matplotlib), ``flightplan report`` says which extra to
    install: one line, exit 2, no traceback."""
    r = subprocess.run(
        [
            str(installed / "flightplan"),
            "report",
            str(SAMPLES / "football_field.kml"),
            "--camera",
            "DJI Mavic 3 Enterprise",
            "--height",
            "40",
            "--out",
            str(tmp_path / "rep"),
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": ""},
    )
    assert r.returncode == 2, r.stderr
    assert "flightplan_gis[report]" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "rep").exists()


@pytest.mark.slow
def test_the_installed_package_carries_its_geoid(installed, tmp_path):
    """The EGM96 grid is package data: the installed wheel gives NGA's test value at
    0.4667 S, 0.0023 E (17.329 m) from any folder."""
    r = subprocess.run(
        [
            str(installed / "python"),
            "-c",
            "from flightplan_gis.geoid import undulation; print(undulation(0.0023, -0.466744))",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": ""},
    )
    assert r.returncode == 0, r.stderr
    assert abs(float(r.stdout) - 17.329) < 0.06
