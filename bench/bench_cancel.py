"""Cancel benchmark: how soon each long stage stops when cancelled, against the 1 s goal.

Runs the stages of a plan on large inputs, each under :func:`flightplan_gis.hooks.running`
with a ``cancelled`` hook that notes the time of every poll: a flat plan of bench_scale's
concave site with holes (the azimuth search, strips, stations, coverage, ground control,
writing every format, the missions as flown, the report), a plan over a DEM of fractal
relief (filling its holes, the ray cast, the promise on the ground, the ground fit), a
corridor plan along a bent centreline, and a photo check of a folder of photos (reading
them, checking them). For each stage it prints the calls, the stage's time, the longest
gap between two polls inside it (from its start to its first poll, between polls, and from
its last poll to its end) and that over the 1 s goal; then, the stage run again and
cancelled halfway through its longest call, the time from the cancel to the ``Cancelled``
raised, over the goal, and the stage the message names. Every figure is measured in this
run, so a busy machine slows the stage and its gaps alike.

    python bench/bench_cancel.py            # the large inputs
    python bench/bench_cancel.py --smoke    # small ones (CI)
    python bench/bench_cancel.py --scale 1  # bench_scale's full 100 km² site
"""

from __future__ import annotations

import argparse
import bisect
import contextlib
import functools
import importlib
import math
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "scripts"))

from flightplan_gis import hooks  # noqa: E402
from flightplan_gis.errors import Cancelled  # noqa: E402

GOAL_S = 1.0

#: stage -> the function (module, attribute) a call of it is
STAGES = {
    "filling the DEM's holes": ("flightplan_gis.terrain", "Dem.with_holes_filled"),
    "azimuth search": ("flightplan_gis.planning.pipeline", "rank_azimuths_both"),
    "strips": ("flightplan_gis.planning.pipeline", "_passes"),
    "run ends": ("flightplan_gis.planning.run_ends", "prune_run_ends"),
    "corridor bends": ("flightplan_gis.planning.bends", "prune_joints"),
    "stations": ("flightplan_gis.planning.pipeline", "sequence_stations"),
    "corridor stations": ("flightplan_gis.planning.pipeline", "sequence_corridor"),
    "altitudes": ("flightplan_gis.planning.pipeline", "altitudes"),
    "route": ("flightplan_gis.planning.pipeline", "route"),
    "coverage": ("flightplan_gis.planning.pipeline", "coverage"),
    "corridor coverage": ("flightplan_gis.planning.bends", "corridor_coverage"),
    "the ray cast onto the DEM": ("flightplan_gis.terrain", "ray_depths"),
    "the promise on the ground": ("flightplan_gis.planning.ground_fit", "promise_on_the_ground"),
    "the ground fit": ("flightplan_gis.planning.pipeline", "_fitted"),
    "placing ground control": ("flightplan_gis.ground_control", "place"),
    "writing the outputs": ("flightplan_gis.export", "_write_outputs"),
    "the missions as flown": ("flightplan_gis.flown", "as_flown_by_format"),
    "the report": ("flightplan_gis.report", "write_report"),
    "reading the photos": ("flightplan_gis.photos", "read_photos"),
    "the photo check": ("flightplan_gis.check", "check_photos"),
}


@dataclass
class Probe:
    """Each stage's calls (start, end, the step of the run they were in) and the time of every
    poll; armed, the cancel flips in the ``call``-th call of ``stage``, ``delay`` s after it began."""

    calls: dict[str, list[tuple[float, float, int]]] = field(default_factory=dict)
    polls: list[float] = field(default_factory=list)
    step: int = 0
    armed: tuple[str, int, float] | None = None
    flip_at: float | None = None
    seen: dict[str, int] = field(default_factory=dict)

    def cancelled(self) -> bool:
        t = time.perf_counter()
        self.polls.append(t)
        return self.flip_at is not None and t >= self.flip_at

    def wrap(self, stage: str, fn: Callable) -> Callable:
        depth = [0]

        @functools.wraps(fn)
        def inner(*a, **kw):
            if depth[0]:  # a call within a call of the same stage is part of it
                return fn(*a, **kw)
            k = self.seen.get(stage, 0)
            self.seen[stage] = k + 1
            t0 = time.perf_counter()
            if self.armed is not None and self.armed[:2] == (stage, k):
                self.flip_at = t0 + self.armed[2]
            depth[0] += 1
            try:
                return fn(*a, **kw)
            finally:
                depth[0] -= 1
                self.calls.setdefault(stage, []).append((t0, time.perf_counter(), self.step))

        return inner

    @contextlib.contextmanager
    def installed(self):
        undo = []
        for stage, (mod, attr) in STAGES.items():
            owner = importlib.import_module(mod)
            *path, name = attr.split(".")
            for p in path:
                owner = getattr(owner, p)
            if not hasattr(owner, name):
                continue
            old = owner.__dict__[name] if isinstance(owner, type) else getattr(owner, name)
            fn = old.__func__ if isinstance(old, classmethod | staticmethod) else old
            new = self.wrap(stage, fn)
            setattr(owner, name, type(old)(new) if isinstance(old, classmethod | staticmethod) else new)
            undo.append((owner, name, old))
        try:
            yield self
        finally:
            for owner, name, old in undo:
                setattr(owner, name, old)

    def gap(self, t0: float, t1: float) -> float:
        """The longest time inside [t0, t1] with no poll."""
        i, j = bisect.bisect_right(self.polls, t0), bisect.bisect_left(self.polls, t1)
        times = [t0, *self.polls[i:j], t1]
        return max(b - a for a, b in zip(times[:-1], times[1:]))


def flat_steps(scale: float, out: Path):
    """A plan of bench_scale's site at ``scale``, its ground control, every output, the
    missions as flown and the report, as steps."""
    from bench_scale import CAMERA, site

    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey

    area = site(scale)
    setup = ImagingSetup(CAMERA, 35.0, forward=0.80, side=0.70, epoch_s=1.0)
    settings = PlanSettings(height_m=100.0, max_speed_ms=15.0, long_side="auto", endurance_min=30.0)
    return _plan_steps(lambda c: plan_survey(area, setup, settings, cancelled=c), out, report=True)


def _plan_steps(plan_it, out: Path, report: bool = False, gcps: bool = True, formats=None):
    import dataclasses

    from flightplan_gis import flown as flown_mod
    from flightplan_gis import ground_control, report
    from flightplan_gis.export import FORMATS, mission_formats, write_outputs

    kept: dict = {}

    def planned(c):
        kept["plan"] = plan_it(c)

    def control(c):
        kept["plan"] = dataclasses.replace(kept["plan"], ground_control=ground_control.place(kept["plan"]))

    def written(c):
        chosen, _ = mission_formats(kept["plan"], formats or FORMATS, every=True)
        kept["files"] = write_outputs(kept["plan"], out / "plan", chosen, cancelled=c)

    def flown(c):
        flown_mod.as_flown_by_format(kept["plan"], kept["files"])

    def reported(c):
        report.write_report(kept["plan"], out / "report")

    steps = [planned] + ([control] if gcps else []) + [written, flown] + ([reported] if report else [])
    return steps, kept


def dem_steps(scale: float, out: Path):
    """A plan over a DEM of 150 m of fractal relief, with a lake of nodata (a hole), in strip
    mode, then its outputs and the missions as flown."""
    from pyproj import CRS

    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from flightplan_gis.terrain import Dem
    from tests.helpers import EPSG, ORIGIN, area_from_metres, fractal_relief, rotated_rect

    k = math.sqrt(scale * 16)  # scale 1/4 (the default): a 3 km square DEM of 4 m cells
    res, n = 4.0, int(375 * k)
    x0, y0 = ORIGIN[0] - n * res / 2, ORIGIN[1] + n * res / 2
    z = fractal_relief(n) + 300.0
    gx, gy = np.meshgrid(np.arange(n) - n / 2, np.arange(n) - n / 2)
    z[np.hypot(gx - n / 8, gy) < n / 20] = np.nan  # a lake the DEM does not see
    dem = Dem.from_array(z, (res, 0, x0, 0, -res, y0), CRS.from_epsg(EPSG).to_wkt())
    area = area_from_metres(rotated_rect(n * res * 0.5, n * res * 0.35, 12), name="dem")
    setup = ImagingSetup(CameraDatabase.load().get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5, long_side="across")
    settings = PlanSettings(height_m=100.0, dem=dem, terrain="strip", long_side="across", endurance_min=25.0)
    return _plan_steps(lambda c: plan_survey(area, setup, settings, cancelled=c), out, gcps=True)


def corridor_steps(scale: float, out: Path, legs: int = 8):
    """A corridor 200 m wide along a centreline of ``30 * sqrt(scale * 4)`` km with bends
    (``legs`` straight legs)."""
    from pyproj import Transformer
    from shapely.geometry import LineString

    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.corridor import corridor_area
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.plan import PlanSettings, plan_survey
    from tests.helpers import EPSG, ONE_FLIGHT, ORIGIN

    length = 30_000.0 * math.sqrt(scale * 4)
    pts = [(0.0, 0.0)]
    for i in range(legs):
        a = math.radians(60.0 + (15.0 if i % 2 else -15.0))
        x, y = pts[-1]
        pts.append((x + length / legs * math.sin(a), y + length / legs * math.cos(a)))
    inv = Transformer.from_crs(EPSG, 4326, always_xy=True)
    line = LineString([inv.transform(x + ORIGIN[0], y + ORIGIN[1]) for x, y in pts])
    area, corridor = corridor_area(line, 200.0, "corridor", "bench")
    setup = ImagingSetup(CameraDatabase.load().get("DJI Phantom 4 RTK"), 8.8, epoch_s=2.5)
    settings = PlanSettings(height_m=60.0, corridor=corridor, endurance_min=ONE_FLIGHT)
    formats = ["kml", "gpkg", "csv", "wpl"]  # a corridor's one long flight has more items than PX4 stores
    return _plan_steps(lambda c: plan_survey(area, setup, settings, cancelled=c), out, gcps=False, formats=formats)


def check_steps(photos: int, out: Path):
    """A folder of ``photos`` DJI-like photos of a plan (bench_check's), read and checked."""
    from bench_check import photo_set

    from flightplan_gis import check
    from flightplan_gis import photos as photos_mod

    folder = out / "photos"
    folder.mkdir()
    area, setup, height, _ = photo_set(folder, photos)
    kept: dict = {}

    def read(c):
        kept["photos"], _ = photos_mod.read_photos(folder)

    def checked(c):
        check.check_photos(kept["photos"], area, setup, height)

    return [read, checked], kept


def measure(name: str, steps, probe: Probe) -> None:
    for i, step in enumerate(steps):
        probe.step = i
        with hooks.running(cancelled=probe.cancelled):
            step(probe.cancelled)


def cancel_at(steps, stage: str, call: int, delay: float, step: int) -> tuple[float, str]:
    """The step run again, the cancel flipped ``delay`` s into the ``call``-th call of
    ``stage``: the time from the cancel to the raise, and the message."""
    probe = Probe(armed=(stage, call, delay))
    with probe.installed():
        probe.seen = {}
        try:  # on through the steps after it: a cancel after the stage's last poll waits for the next one
            for s in steps[step:]:
                with hooks.running(cancelled=probe.cancelled):
                    s(probe.cancelled)
        except Cancelled as exc:
            assert probe.flip_at is not None
            return time.perf_counter() - probe.flip_at, str(exc)
    return math.nan, "(not cancelled)"


def run(name: str, steps, rows: list) -> None:
    probe = Probe()
    with probe.installed():
        measure(name, steps, probe)
    for stage, calls in probe.calls.items():
        total = sum(t1 - t0 for t0, t1, _ in calls)
        longest = max(range(len(calls)), key=lambda k: calls[k][1] - calls[k][0])
        t0, t1, step = calls[longest]
        gap = max(probe.gap(a, b) for a, b, _ in calls)
        # the call's number among those of its step, as the run of that step alone counts them
        nth = sum(1 for c in calls[:longest] if c[2] == step)
        latency, said = cancel_at(steps, stage, nth, (t1 - t0) / 2, step)
        said = said.removeprefix("cancelled during ").removesuffix("; nothing was written")
        rows.append((name, stage, len(calls), total, gap, latency, said))
        print(
            f"{name:9s} {stage:27s} {len(calls):5d} {total:8.2f} {gap:8.3f} {gap / GOAL_S:6.2f} "
            f"{latency:8.3f} {latency / GOAL_S:6.2f}  {said}",
            flush=True,
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--smoke", action="store_true", help="small inputs")
    ap.add_argument("--scale", type=float, default=1 / 16, help="the inputs' size (bench_scale's scale)")
    ap.add_argument("--photos", type=int, default=2000, help="the photos checked")
    ap.add_argument("--only", choices=("flat", "dem", "corridor", "photos"), action="append", help="these inputs only")
    a = ap.parse_args()
    scale, photos = (1 / 64, 100) if a.smoke else (a.scale, a.photos)
    print(
        f"machine: {platform.machine()}, {platform.python_implementation()} {platform.python_version()}; "
        f"scale {scale:g}, {photos} photos; the goal: a cancel stops a stage within {GOAL_S:g} s"
    )
    print(
        f"{'input':9s} {'stage':27s} {'calls':>5s} {'stage s':>8s} {'gap s':>8s} {'/goal':>6s} "
        f"{'stop s':>8s} {'/goal':>6s}  cancelled during"
    )
    rows: list = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for name, make in (
            ("flat", lambda p: flat_steps(scale, p)),
            ("dem", lambda p: dem_steps(scale, p)),
            # the smoke run's corridor of two legs: each bend costs seconds
            ("corridor", lambda p: corridor_steps(scale, p, legs=2 if a.smoke else 8)),
            ("photos", lambda p: check_steps(photos, p)),
        ):
            if a.only and name not in a.only:
                continue
            (tmp / name).mkdir()
            steps, _ = make(tmp / name)
            run(name, steps, rows)
    worst_gap = max(r[4] for r in rows)
    worst_stop = max(r[5] for r in rows)
    print(
        f"worst: gap {worst_gap:.3f} s ({worst_gap / GOAL_S:.2f} of the goal), stop {worst_stop:.3f} s "
        f"({worst_stop / GOAL_S:.2f} of the goal)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
