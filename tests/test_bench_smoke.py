"""The scale benchmark at its smallest size, as a smoke test (no time is asserted)."""

import subprocess
import sys

from tests.conftest import ROOT


def test_bench_smoke():
    r = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_scale.py"), "--smoke"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    row = lines[2].split()
    assert int(row[2]) > 10000  # stations planned
    assert float(row[-1]) == 1.0  # promised: the overlap promise kept at scale too
    assert lines[-1].startswith("peak memory:")
