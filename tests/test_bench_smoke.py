"""The scale benchmark at its smallest size, as a smoke test (no time is asserted)."""

import subprocess
import sys

import pytest

from tests.conftest import ROOT


@pytest.mark.slow
def test_bench_smoke():
    r = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bench_scale.py"), "--smoke"], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    row = lines[2].split()
    assert int(row[2]) > 10000  # stations planned
    assert float(row[-1]) == 1.0  # promised: the overlap promise kept at scale too
    assert lines[-1].startswith("peak memory:")


@pytest.mark.slow
def test_bench_check_smoke():
    """The photo check's benchmark at 200 photos: every stage reported, the promise kept."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bench_check.py"), "--smoke"], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    # at exactly 80 % forward the base is a fifth of the footprint, so every point is in
    # exactly 5 images of its strip, none to spare: the photos' positions and yaw, rounded in
    # their EXIF and XMP, lose it on a sliver at some heights (99.98 % here)
    kept = float(lines[0].split("promise kept on ")[1].split()[0])
    assert kept >= 99.9 and 150 < int(lines[0].split()[0]) < 260, lines[0]
    assert [ln.split()[0] for ln in lines[2:]] == ["read", "check", "write", "all"]
    assert float(lines[-1].split()[-1]) == 1.0


@pytest.mark.slow
def test_bench_cancel_smoke():
    """The cancel benchmark on small inputs: every long stage measured and cancelled (no time
    is asserted: the gaps are the benchmark's to print)."""
    r = subprocess.run(
        [sys.executable, str(ROOT / "bench" / "bench_cancel.py"), "--smoke"],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[1].split()[:3] == ["input", "stage", "calls"]
    rows = lines[2:-1]
    stages = {ln[10:37].strip() for ln in rows}
    for stage in (
        "azimuth search",
        "coverage",
        "the ray cast onto the DEM",
        "the promise on the ground",
        "the ground fit",
        "corridor coverage",
        "placing ground control",
        "writing the outputs",
        "the missions as flown",
        "the report",
        "reading the photos",
        "the photo check",
    ):
        assert stage in stages, (stage, r.stdout)
    assert lines[-1].startswith("worst: gap ")
