"""No-fly zones, and the ground a plan stays inside, as the autopilot's own fence, so that it
enforces what the plan avoided.

- QGroundControl's ``.plan`` ``geoFence`` (version 2): one exclusion polygon a zone
  (``{"inclusion": false, "polygon": [[lat, lon], ...], "version": 1}``, as QGroundControl's
  QGCFencePolygon saves it), and with ``--stay-inside`` one inclusion polygon (``true``), which
  QGC uploads to PX4 and ArduPilot alike.
- ArduPilot's fence as a ``QGC WPL 110`` file (``NAME_fence.waypoints``) of
  MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001) and _EXCLUSION (5002) items (param 1 the
  polygon's vertex count),
  which MAVProxy's ``fence load`` and Mission Planner's fence upload read; no home row (MAVProxy
  would take it as a fence item).

ArduPilot takes polygons of up to 70 points (ardupilot.org, "Polygon Fence"): a zone with more
is drawn around: grown by twice a tolerance, then simplified by it, so the fence still holds
the whole zone. A zone's holes (ground inside it that may be flown) are not fenced: the fence
keeps the aircraft out of all of it, holes included.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import shapely
from shapely.geometry import Polygon

if TYPE_CHECKING:
    from ..model import FlightPlan

FENCE_INCLUSION_VERTEX = 5001
FENCE_EXCLUSION_VERTEX = 5002
MAX_VERTICES = 70  # ArduPilot's polygon fence


def fenced(plan: FlightPlan) -> bool:
    """Whether the plan has a fence: no-fly zones, or ground it stays inside."""
    nf = plan.settings.no_fly
    return plan.settings.inside_of is not None or (nf is not None and not nf.is_empty)


def zones(plan: FlightPlan) -> list[tuple[bool, list[tuple[float, float]]]]:
    """The fence's polygons as (inclusion, (lat, lon) vertices): what the plan stays inside
    (``--stay-inside``: the outline and the way in, grown by :func:`inclusion_margin_m`), then
    each no-fly zone's outline; open
    rings of at most MAX_VERTICES, grown where they had to be simplified (an inclusion so
    still holds the whole path, an exclusion the whole zone)."""
    out: list[tuple[bool, list[tuple[float, float]]]] = []
    inside = plan.settings.fenced_in
    if inside is not None:  # room for the aircraft's position error along the edge
        inside = inside.buffer(inclusion_margin_m(plan) * plan.area.scale_factor, join_style="mitre")
    for inclusion, geom in ((True, inside), (False, plan.settings.no_fly)):
        if geom is None or geom.is_empty:
            continue
        for part in shapely.get_parts(geom):
            out.append((inclusion, _vertices(plan, part)))
    return out


#: The least room the inclusion fence leaves beyond the path's edge (m); it leaves twice the
#: plan's position error where that is more: a photo line along the outline flown that far off
#: breaches no fence.
INCLUSION_MARGIN_M = 2.0


def inclusion_margin_m(plan: FlightPlan) -> float:
    """How far the inclusion fence lies beyond what the plan stays in (ground metres)."""
    return max(INCLUSION_MARGIN_M, 2.0 * float(plan.settings.position_error_m or 0.0))


def _vertices(plan: FlightPlan, part: Polygon) -> list[tuple[float, float]]:
    ring = shapely.Polygon(part.exterior)
    tol = 0.5
    while len(ring.exterior.coords) - 1 > MAX_VERTICES:
        ring = shapely.Polygon(part.exterior).buffer(2.0 * tol, join_style="mitre").simplify(tol)
        tol *= 2.0
    xy = shapely.get_coordinates(ring.exterior)[:-1]
    lon, lat = plan.area.lonlat(xy[:, 0], xy[:, 1])
    return [(float(a), float(o)) for a, o in zip(lat, lon)]


def geofence(plan: FlightPlan) -> dict[str, object]:
    """The ``.plan``'s ``geoFence`` object."""
    return {
        "circles": [],
        "polygons": [
            {"inclusion": inclusion, "polygon": [[round(a, 8), round(o, 8)] for a, o in z], "version": 1}
            for inclusion, z in zones(plan)
        ],
        "version": 2,
    }


def write_wpl(plan: FlightPlan, path: str | os.PathLike[str]) -> None:
    """ArduPilot's fence file: the polygons' vertices as inclusion and exclusion items."""
    lines = ["QGC WPL 110"]
    for inclusion, z in zones(plan):
        cmd = FENCE_INCLUSION_VERTEX if inclusion else FENCE_EXCLUSION_VERTEX
        for lat, lon in z:
            row = [len(lines) - 1, 0, 0, cmd, len(z), 0, 0, 0, f"{lat:.8f}", f"{lon:.8f}", 0, 1]
            lines.append("\t".join(str(v) for v in row))
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
