"""Build test areas in metres and plan them."""

import numpy as np
import shapely
from pyproj import Transformer
from shapely.geometry import Polygon

from flightplan_gis.area import SurveyArea
from flightplan_gis.camera import Camera
from flightplan_gis.imaging import ImagingSetup
from flightplan_gis.plan import PlanSettings, plan_survey

#: A full-frame test camera: at 25 m with a 24 mm lens the across footprint is 25 m, so
#: 60 % side overlap gives 10 m between strips, and the base at 80 % is 7.5 m.
TEST_CAMERA = Camera("Test FF", 36.0, 24.0, 6000, 4000, (24.0,), "tests")
EPSG = 32633  # UTM 33N
ORIGIN = (500000.0, 5000000.0)  # on the central meridian, 45 N


#: An endurance (min) no test plan reaches: for tests of something other than the battery
#: split, on cameras whose aircraft's rated flight time would otherwise split them.
ONE_FLIGHT = 600.0


def area_from_metres(geom, name="test"):
    """A geometry in metres around ORIGIN (UTM 33N) as a SurveyArea."""
    inv = Transformer.from_crs(EPSG, 4326, always_xy=True)
    moved = shapely.transform(
        geom, lambda xy: np.column_stack(inv.transform(xy[:, 0] + ORIGIN[0], xy[:, 1] + ORIGIN[1]))
    )
    return SurveyArea.from_geometry(moved, name=name)


def imaging_setup(**kw):
    return ImagingSetup(TEST_CAMERA, 24.0, **kw)


def rotated_rect(w, h, deg):
    r = Polygon([(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)])
    return shapely.affinity.rotate(r, deg, origin=(0, 0))


def plan(geom, height=25.0, **kw):
    area = area_from_metres(geom) if not isinstance(geom, SurveyArea) else geom
    return plan_survey(area, imaging_setup(), PlanSettings(height_m=height, **kw))


def flightplan_in_process(*args, cwd=None):
    """The command line run in this interpreter (``main(argv)``), as a CompletedProcess with
    its exit code, stdout and stderr; an uncaught exception is written to stderr as its
    traceback, so a "no traceback" check still sees one."""
    import contextlib
    import io
    import os
    import subprocess
    import traceback

    from flightplan_gis.cli import main

    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as exc:  # argparse's --help and --version
                code = exc.code if isinstance(exc.code, int) else 0
            except Exception:
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(old)
    return subprocess.CompletedProcess(["flightplan", *map(str, args)], code, out.getvalue(), err.getvalue())


#: Python source that makes the GDAL Python stack (and pandas, matplotlib) unimportable: the
#: first lines of a subprocess that proves a path needs only numpy, shapely and pyproj.
BLOCK_GDAL_STACK = """
import importlib.abc, sys
BLOCKED = {"geopandas", "pandas", "pyogrio", "fiona", "rasterio", "matplotlib"}
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"{name} is blocked")
sys.meta_path.insert(0, Block())
"""


class PageLinks:
    """An HTML page's element ids, its links and image sources, and its tags, as a browser
    finds them (html.parser)."""

    def __init__(self, html: str):
        from html.parser import HTMLParser

        self.ids: set[str] = set()
        self.refs: list[str] = []
        self.tags: set[str] = set()
        page = self

        class _Reader(HTMLParser):
            def handle_starttag(self, tag, attrs):
                page.tags.add(tag)
                a = dict(attrs)
                if a.get("id"):
                    page.ids.add(a["id"])
                for key in ("href", "src"):
                    if a.get(key):
                        page.refs.append(a[key])

        reader = _Reader()
        reader.feed(html)
        reader.close()


def fractal_relief(n: int, relief: float = 150.0, seed: int = 3) -> np.ndarray:
    """An n x n fractal terrain by spectral synthesis (a 1/f^1.6 spectrum, the shortest
    wavelengths damped), scaled to 0 .. ``relief`` metres."""
    rng = np.random.default_rng(seed)
    f = np.fft.fftfreq(n)
    k = np.hypot(*np.meshgrid(f, f))
    k[0, 0] = 1.0
    spec = (rng.normal(size=(n, n)) + 1j * rng.normal(size=(n, n))) / k**1.6 * np.exp(-((2 * k) ** 2))
    spec[0, 0] = 0.0
    z = np.real(np.fft.ifft2(spec))
    return (z - z.min()) / np.ptp(z) * relief


def same_stations(a, b) -> bool:
    """Whether two plans have the same stations (grid x, y to a micrometre), in any order."""
    pa = np.sort(np.round(np.column_stack([a.stations.x, a.stations.y]), 6), axis=0)
    pb = np.sort(np.round(np.column_stack([b.stations.x, b.stations.y]), 6), axis=0)
    return pa.shape == pb.shape and bool(np.array_equal(pa, pb))


def plans_switched(area, setup, settings, switch: str, values, laid_out: dict | None = None, **pinned) -> dict:
    """``area`` planned once for each of ``values`` of the pipeline's switch ``switch`` (the
    other switches in ``pinned`` set alike for every plan, and the layout's in ``laid_out``),
    by value."""
    import pytest

    from flightplan_gis.plan import plan_survey
    from flightplan_gis.planning import layout, pipeline

    out = {}
    for value in values:
        with pytest.MonkeyPatch.context() as mp:
            for name, v in (laid_out or {}).items():
                mp.setattr(layout, name, v)
            for name, v in {**pinned, switch: value}.items():
                mp.setattr(pipeline, name, v)
            out[value] = plan_survey(area, setup, settings)
    return out
