"""Record the planner's summaries of the sample areas and the thesis's vectors as JSON.

    python tests/data/make_summaries.py tests/data/summaries.json

The file was first written on commit 14f27a5, before the planner's speed work, and written
again when lengths became ground metres (areas on the ellipsoid, +0.03 to 0.05 %; the
layout at the UTM scale factor; path lengths +0.01 %; no image count changed); given the
key images_promise_bound (no other figure changed); split by the Phantom 4 RTK's rated
30 min when no endurance is given, or warned of (the hill site's 57.3 min in 1 flight are
3 flights; the quarry's 43 min with a Sony is warned of); and with the run ends left to
neighbouring strips where they keep the promise (21 to 34 % fewer images on the football
field, 18 % on the paddock, 8 % on the hill site, the promise still counted 100 %; the
crosshatch unchanged); and with the flight lines' ends drawn in towards the edge by default
(no image count changed; paths 11 to 24 % shorter, the path outside the outline from 324 to
200 m on the football field, 1,198 to 394 m on the paddock, 1,882 to 0 m on the hill site);
and with the path outside the outline weighed in the choice of the azimuth (the football
field with the 6D at 20 m turned 2.5 degrees, 200.1 to 196.9 m outside; nothing else changed);
and with the path bound asking the forward images of every end and the promise on the
counted cells (path_promise_bound_m 0.3 to 1.4 % higher; nothing else changed), and the runs and
transits along asked by the parity of the places they cross (the bound up to 2.3 % higher);
and with the lines' ends slid in off the lattice where they still lie outside (no image count
changed; two paths -0.5 and +0.2 %, their path outside 5 and 14 % less); and with the strips
moved across within their room on concave outlines and the slides counted exactly, their gaps
kept a trigger interval and their room to spare (the quarry's crosshatch 17,106 to 17,109 m,
1,877 to 1,590 m outside; no image count changed); and with the lines flown in a searched
order (the hill site 24,227 to 23,549 m; the paddock from a home point 5,977 to 5,380 m, 374
to 554 m outside; the quarry's crosshatch 17,109 to 17,255 m, 1,590 to 1,331 m outside; no
image count changed), and its first pass, with no home point, searched as a path open at
both ends (the quarry's crosshatch 17,255 to 16,480 m, 1,331 to 1,223 m outside); and with the
ends near a gap taken back the least drawn in first (the football field with the 6D at 20 m
1,014 to 973 m, 197 to 163 m outside; the paddock from a home point on a 12 min battery 5,380
to 6,016 m and 12.33 to 13.72 min: its two flights cut one closed order, which the ends
drawn in otherwise changed); and with a plan of several flights cut into the fewest, where
their legs home cost least, a metre of them outside weighed (the hill site with the Phantom at
60 m 23,549 to 22,486 m, 60.39 to 57.72 min; the paddock from a home point 6,016 to 5,576 m,
13.72 to 12.87 min); and with the lines of a plan of one flight ordered from their cells woven
too, the cheaper order kept (the football field with the D800 at 30 m 512.1 to 501.5 m; with
the 6D at 20 m, the strips turned 2.5 degrees as flown cheaper, 973.4 to 967.0 m, 7.61 to
7.57 min; no image count changed), and a plan cut into flights flown in the cheaper as flown of
that order and the one not woven (the hill site with the Phantom at 60 m 22,486 to 22,245 m,
57.72 to 57.16 min; the paddock from a home point on a 12 min battery 5,576 to 5,417 m, 12.87
to 12.57 min, 341 to 378 m outside); and with a hop or a leg within a centimetre of the edge
on it, not outside (the quarry's crosshatch 16,480 to 16,459 m, 1,223 to 1,042 m outside);
and with a run's inner stretch that the promise does not need dropped, its line parted there
(the paddock from a home point on a 12 min battery 212 to 205 images, 5,417 to 4,936 m, 12.57
to 11.73 min, 378 to 332 m outside; nothing else changed).
tests/test_unchanged.py plans the same cases and compares every figure with it.
"""

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

CASES = {
    # name: (area file, camera, focal, settings)
    "football_field 6D 24mm 20m": ("football_field.kml", "Canon EOS 6D", 24.0, {"height_m": 20.0}),
    "football_field D800 20mm 30m": ("football_field.kml", "Nikon D800", 20.0, {"height_m": 30.0}),
    "paddock P4RTK 2cm home endurance": (
        "paddock_with_dam.kml",
        "DJI Phantom 4 RTK",
        8.8,
        {"gsd_m": 0.02, "endurance_min": 12.0, "home_lonlat": (151.5555, -32.7385)},
    ),
    "quarry A99 20mm 50m crosshatch": (
        "quarry_l_shape.kml",
        "Sony SLT-A99",
        20.0,
        {"height_m": 50.0, "crosshatch": True},
    ),
    "hill_site P4RTK 60m auto side": (
        "hill_site.geojson",
        "DJI Phantom 4 RTK",
        8.8,
        {"height_m": 60.0, "long_side": "auto"},
    ),
}


def summaries() -> dict:
    from flightplan_gis.area import SurveyArea
    from flightplan_gis.camera import CameraDatabase
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.options import flight_options
    from flightplan_gis.plan import PlanSettings, plan_survey

    db = CameraDatabase.load(use_user_file=False)
    out = {}
    for name, (f, cam, focal, kw) in CASES.items():
        setup = ImagingSetup(db.get(cam), focal, epoch_s=2.5 if "Phantom" in cam else 2.0)
        p = plan_survey(SurveyArea.read(ROOT / "sample_areas" / f), setup, PlanSettings(**kw))
        out[name] = p.summary().to_dict()
    # the thesis's vectors: the options table of the football field (Wade 2014, Appendix A)
    setup = ImagingSetup(db.get("Canon EOS 6D"), 24.0, epoch_s=2.0)
    table = flight_options(setup, 100.0, 60.0, 20.0)
    out["options football_field 6D 24mm"] = [dict(r) for r in table.rows]
    return out


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(json.dumps(summaries(), indent=1, sort_keys=True, default=str) + "\n")
