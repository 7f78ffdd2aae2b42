"""The plugin's dependency handling outside QGIS: its own wheel installer (for a QGIS whose
Python has no pip) and the import that keeps a wheel's bundled GEOS apart from QGIS's.

The GEOS test reproduces what ``qgis.bin`` does: the system's GEOS loaded into the global
symbol scope before shapely's wheel is imported (which gave ``free(): invalid size`` in the
QGIS desktop on the first plan). It runs in QGIS's Python (/usr/bin/python3), not the venv.
"""

import hashlib
import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from tests.conftest import ROOT

sys.path.insert(0, str(ROOT / "plugin"))
from flightplan_qgis import wheels

LINUX_311 = [
    ("cp311", "cp311", "manylinux_2_28_x86_64"),
    ("cp311", "cp311", "manylinux2014_x86_64"),
    ("cp311", "abi3", "manylinux2014_x86_64"),
    ("py3", "none", "any"),
]


def test_requirements_and_versions():
    r = wheels.Requirement.parse("Shapely>=2,<3")
    assert r.name == "shapely"
    assert r.admits("2.0.0") and r.admits("2.2.1") and not r.admits("3.0") and not r.admits("1.8.5")
    assert not r.admits("2.1.0rc1")  # pre-releases are never picked
    assert wheels.Requirement.parse("pyproj~=3.4").admits("3.7.1")
    assert not wheels.Requirement.parse("pyproj~=3.4").admits("4.0")
    with pytest.raises(wheels.WheelError, match="version rule"):
        wheels.Requirement.parse("shapely>=two")


def test_the_newest_loadable_release_wins():
    names = [
        "shapely-2.2.0-cp312-cp312-manylinux_2_28_x86_64.whl",  # another Python
        "shapely-2.1.1-cp311-cp311-manylinux2014_x86_64.manylinux_2_17_x86_64.whl",
        "shapely-2.2.0-cp311-cp311-win_amd64.whl",  # another platform
        "shapely-3.0.0-cp311-cp311-manylinux_2_28_x86_64.whl",  # outside <3
        "shapely-2.0.7-cp311-cp311-manylinux_2_28_x86_64.whl",
        "Shapely-1.8.5-cp311-cp311-manylinux2014_x86_64.whl",
    ]
    cands = [wheels.Candidate(wheels.WheelName.parse(n), n) for n in names]
    assert wheels.best(wheels.Requirement.parse("shapely>=2,<3"), cands, LINUX_311).location == names[1]
    with pytest.raises(wheels.WheelError, match="none for this Python"):
        wheels.best(wheels.Requirement.parse("shapely>=2,<3"), cands[:1], LINUX_311)


def test_this_machine_loads_what_its_tags_say():
    """The tags of this interpreter include the ones pip itself (packaging) computes first."""
    from packaging import tags as ptags

    ours = wheels.supported_tags()
    theirs = [(t.interpreter, t.abi, t.platform) for t in ptags.sys_tags()]
    assert ours[0] in theirs[:20]
    assert ("py3", "none", "any") in ours
    assert set(ours) <= set(theirs) | {(i, a, p) for i, a, p in ours if p.startswith("linux_")}


def _wheel(files: dict[str, bytes], name="demo", version="1.0") -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        for path, data in files.items():
            z.writestr(path, data)
        record = "".join(f"{p},,\n" for p in files) + f"{name}-{version}.dist-info/RECORD,,\n"
        z.writestr(f"{name}-{version}.dist-info/RECORD", record)
    return buf.getvalue()


def test_unpack_replaces_the_older_copy_and_keeps_to_its_folder(tmp_path):
    old = _wheel({"demo/__init__.py": b"V = 1\n", "demo/gone.py": b"", "demo-1.0.dist-info/METADATA": b""})
    new = _wheel(
        {
            "demo/__init__.py": b"V = 2\n",
            "demo-2.0.data/purelib/demo/extra.py": b"",
            "demo-2.0.data/scripts/tool": b"#!/bin/sh\n",
            "demo-2.0.dist-info/METADATA": b"",
        },
        version="2.0",
    )
    target = tmp_path / "deps"
    wheels.unpack(old, wheels.WheelName.parse("demo-1.0-py3-none-any.whl"), str(target))
    assert (target / "demo" / "gone.py").exists()
    wheels.unpack(new, wheels.WheelName.parse("demo-2.0-py3-none-any.whl"), str(target))
    assert (target / "demo" / "__init__.py").read_text() == "V = 2\n"
    assert not (target / "demo" / "gone.py").exists() and (target / "demo" / "extra.py").exists()
    assert not (target / "demo-1.0.dist-info").exists() and not (target / "tool").exists()
    assert (target / "demo-2.0.dist-info" / "INSTALLER").read_text().strip() == "flightplan_qgis"
    evil = _wheel({"../outside.py": b"", "demo-3.0.dist-info/METADATA": b""}, version="3.0")
    with pytest.raises(wheels.WheelError, match="outside its folder"):
        wheels.unpack(evil, wheels.WheelName.parse("demo-3.0-py3-none-any.whl"), str(target))
    assert not (tmp_path / "outside.py").exists()


def test_install_from_an_index_checks_the_hash(tmp_path):
    data = _wheel({"demo/__init__.py": b"", "demo-1.0.dist-info/METADATA": b""})
    page = {
        "files": [
            {
                "filename": "demo-1.0-py3-none-any.whl",
                "url": "https://x/demo-1.0-py3-none-any.whl",
                "hashes": {"sha256": hashlib.sha256(data).hexdigest()},
            },
            {"filename": "demo-1.1-py3-none-any.whl", "url": "https://x/yanked.whl", "yanked": True},
        ]
    }
    served = {"https://pypi.org/simple/demo/": json.dumps(page).encode(), "https://x/demo-1.0-py3-none-any.whl": data}
    assert wheels.install(["demo>=1"], str(tmp_path), fetch=served.__getitem__, log=lambda s: None) == [
        "demo-1.0-py3-none-any.whl"
    ]
    assert (tmp_path / "demo" / "__init__.py").exists()
    served["https://x/demo-1.0-py3-none-any.whl"] = data + b"tampered"
    with pytest.raises(wheels.WheelError, match="SHA-256"):
        wheels.install(["demo>=1"], str(tmp_path / "b"), fetch=served.__getitem__, log=lambda s: None)


QGIS_PYTHON = "/usr/bin/python3"
GEOS_C = "libgeos_c.so.1"

CHILD = r"""
import ctypes, os, sys
ctypes.CDLL({geos!r}, mode=os.RTLD_NOW | os.RTLD_GLOBAL)  # what qgis.bin does: QGIS's GEOS, global
sys.path[:0] = [{deps!r}, {plugin!r}]
if {isolated!r}:
    from flightplan_qgis import deps
    shapely = deps.isolated_import("shapely")
import shapely
p = shapely.Polygon([(0, 0), (0, 1), (1, 1), (1, 0)], [[(0.2, 0.2), (0.4, 0.2), (0.4, 0.4)]])
out = [shapely.orient_polygons(p).exterior.is_ccw, round(shapely.buffer(p, 0.5).area, 6),
       round(shapely.union_all([p, shapely.box(0.5, 0.5, 2, 2)]).area, 6), shapely.make_valid(p).is_valid]
print(out)
"""


@pytest.fixture(scope="module")
def shapely_wheel(tmp_path_factory):
    """The shapely wheel 'Install dependencies' installs, unpacked by the plugin's installer."""
    if (
        not os.access(QGIS_PYTHON, os.X_OK)
        or subprocess.run(
            [QGIS_PYTHON, "-c", f"import ctypes; ctypes.CDLL({GEOS_C!r})"], capture_output=True
        ).returncode
    ):
        reason = f"{QGIS_PYTHON} or the system's GEOS ({GEOS_C}) is missing (Debian: python3, libgeos-c1v5)"
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true: " + reason)
        pytest.skip(reason)
    from tests.qgis.apps import wheels_folder

    target = tmp_path_factory.mktemp("deps")
    wheels.install(["shapely>=2,<3"], str(target), wheels=str(wheels_folder()), log=lambda s: None)
    return target


def _child(deps: Path, isolated: bool):
    code = CHILD.format(geos=GEOS_C, deps=str(deps), plugin=str(ROOT / "plugin"), isolated=isolated)
    return subprocess.run(
        [QGIS_PYTHON, "-I", "-c", code], capture_output=True, text=True, env={"PATH": "/usr/bin:/bin"}
    )


def test_shapely_wheel_beside_qgis_geos_runs_on_its_own_geos(shapely_wheel):
    r = _child(shapely_wheel, isolated=True)
    assert r.returncode == 0, r.stderr[-2000:]
    # oriented; buffered by 0.5 (the hole closes: 1 + perimeter * 0.5 + pi * 0.5², polygonal corners); the union
    ccw, buffered, union, valid = eval(r.stdout.strip())
    assert ccw is True and valid is True
    assert buffered == pytest.approx(1 + 4 * 0.5 + 3.14159 * 0.25, rel=2e-3)
    assert union == pytest.approx(1 - 0.02 + 2.25 - 0.25, rel=1e-6)


def test_without_the_isolated_import_the_same_process_breaks(shapely_wheel):
    """The control: the plain import in the same set-up aborts (QGIS's crash), or at least does
    not give the right answers. If this ever passes, the reproduction above proves nothing."""
    r = _child(shapely_wheel, isolated=False)
    right = subprocess.run(
        [
            QGIS_PYTHON,
            "-I",
            "-c",
            CHILD.replace("ctypes.CDLL(", "(lambda *a, **k: 0)(").format(
                geos=GEOS_C, deps=str(shapely_wheel), plugin=str(ROOT / "plugin"), isolated=False
            ),
        ],
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin"},
    )
    assert right.returncode == 0, right.stderr[-1000:]
    assert r.returncode != 0 or r.stdout != right.stdout
