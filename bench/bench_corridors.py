"""Corridors through their bends: how each offset line is flown.

Prints, for the bundled road (60 m wide, a Phantom 4 RTK at 60 m, long side along: 4 offset
lines over 3 legs) and three corridors of tests/test_corridor_paths.py (an L with a 90°
bend, a gentle 20° bend, a river's meander, 100 m wide):

- the photo runs, offset lines and flight lines flown (runs flown on one into the next are
  one), the images;
- the turnarounds at the corridor's ends and at each bend (counted from the flights' paths
  as tests/test_corridor_paths.py counts them: a join between two photo segments whose
  heading swings through 150° or more);
- the path from the first photo to the last against the offset lines' own length plus the
  end turns (the ratio, measured in this run), and the whole flight's path;
- the promise, counted independently (tests/independent.py) on the written footprints;
- the time the plan takes (the least of two), and its ratio to the time it takes without the
  bends' last stage (the shortest way through each, ``bends._shortest``).

    python bench/bench_corridors.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from flightplan_gis.planning import bends
from tests.test_corridor_paths import (
    LINES,
    Case,
    metres_case,
    offset_lines_m,
    photo_path_m,
    promise,
    road_case,
    turnarounds,
)


def _timed(make: Callable[[], Case], runs: int = 2) -> tuple[Case, float, float]:
    """The case, and the least time (s) of ``runs`` plans of it with the bends' last stage and
    of ``runs`` without it (:func:`flightplan_gis.planning.bends._shortest` left out), in turn."""
    shortest = bends._shortest
    took, without = [], []
    for _ in range(runs):
        t = time.perf_counter()
        case = make()
        took.append(time.perf_counter() - t)
        bends._shortest = lambda passes, *args: passes  # type: ignore[assignment]
        try:
            t = time.perf_counter()
            make()
            without.append(time.perf_counter() - t)
        finally:
            bends._shortest = shortest
    return case, min(took), min(without)


def main() -> None:
    makers = {"road 60 m": road_case, **{name: (lambda pts=pts: metres_case(pts)) for name, pts in LINES.items()}}
    print(
        f"{'corridor':<11} {'legs':>4} {'lines':>5} {'runs':>4} {'flown':>5} {'images':>6} {'turns ends':>10} "
        f"{'turns at bends':<18} {'path km':>7} {'lines+ends km':>13} {'ratio':>6} {'flight km':>9} "
        f"{'promise':>8} {'plan s':>6} {'on/off':>6}"
    )
    for name, make in makers.items():
        case, took, without = _timed(make)
        plan = case.plan
        legs = sum(1 for leg in plan.settings.corridor.legs if not leg.part.is_empty)
        flown = len({sg.line for sg in plan.segments})
        ends, at_bends = turnarounds(case)
        path = photo_path_m(plan)
        lines, hops = offset_lines_m(plan)
        k = plan.area.scale_factor
        with tempfile.TemporaryDirectory() as tmp:
            share = promise(case, Path(tmp))
        print(
            f"{name:<11} {legs:>4} {plan.strips:>5} {len(plan.segments):>4} {flown:>5} {plan.images:>6} {ends:>10} "
            f"{' '.join(map(str, at_bends)) or '-':<18} {path / k / 1000:>7.2f} {(lines + hops) / k / 1000:>13.2f} "
            f"{path / (lines + hops):>6.3f} {sum(f.length_m for f in plan.flights) / 1000:>9.2f} "
            f"{share * 100:>7.2f}% {took:>6.1f} {took / without:>6.2f}"
        )


if __name__ == "__main__":
    main()
