"""The planner's typed results: what a plan promises and measures (:class:`Coverage`) and the
figures every shell prints (:class:`PlanSummary`). The CLI's ``--json``, the report, the KML
description, the GeoPackage's ``plan_summary`` table and the QGIS plugin read these; their
``to_dict`` gives the JSON keys."""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, fields
from typing import Any


@dataclass(frozen=True)
class Coverage:
    """The overlap promise measured on a raster of the area (holes excluded), and over a DEM
    the least overlap of neighbouring photos on the real ground."""

    promised: float  # share of the area that keeps the promise
    forward_images: int = 0  # the promise: images of one strip ...
    side_strips: int = 0  # ... and strips that see every point
    images_min: int = 0  # the worst cell's images of its best strip
    strips_min: int = 0  # the worst cell's strips
    seen_1: float = 0.0  # share in at least one image
    seen_2: float = 0.0  # share in at least two
    cell_m: float = 0.0  # the raster's cell
    cells: int = 0
    gap_m2: float | None = None  # where the promise is not kept; None: nowhere
    ground_forward_min: float | None = None  # over a DEM: the least forward overlap on the ground
    ground_side_min: float | None = None
    ground_narrowed: tuple[float, float] | None = None  # base and spacing over the flat ground's
    #: over a DEM, True: the promise was counted on the footprints cast onto the ground
    on_ground: bool | None = None
    #: over a DEM whose relief hides ground from cameras whose images frame it: the share of
    #: the area that keeps the promise in the frames but not in sight (the promise above
    #: counts what the cameras see); None where nothing in a frame is hidden
    hidden: float | None = None

    def to_dict(self) -> dict[str, object]:
        """The fields, those that do not apply (None) left out."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is not None:
                out[f.name] = list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Coverage:
        """The coverage of :meth:`to_dict` (keys left out are None, or their defaults)."""
        kw = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        if kw.get("ground_narrowed") is not None:
            kw["ground_narrowed"] = tuple(kw["ground_narrowed"])
        return cls(**kw)


def percent(share: float) -> str:
    """A share as a percentage to a tenth, never rounded up to 100.0 when short of it."""
    pct = 100.0 * share
    return f"{min(pct, 99.9):.1f}" if share < 1.0 and round(pct, 1) >= 100.0 else f"{pct:.1f}"


@dataclass(frozen=True)
class Counted:
    """The promise counted on a plan's photos: its figures, and where it is not kept (a UTM
    geometry; None: nowhere)."""

    coverage: Coverage
    gaps: Any = None


#: The summary's keys that only a plan in the wind has (a calm plan's summary is as it was).
WIND_KEYS = frozenset(
    ("wind_ms", "wind_from_deg", "airframe", "ground_speed_min_ms", "ground_speed_max_ms", "battery_min")
)
#: The keys only a plan flown slower somewhere has (follow mode over steep ground).
SLOW_KEYS = frozenset(("slowest_ms", "slow_share"))


@dataclass(frozen=True)
class PlanSummary:
    """Every figure a plan prints, with its unit in its name."""

    area_name: str
    utm_epsg: int
    area_m2: float
    camera: str
    focal_mm: float
    long_side: str
    long_side_auto: bool
    forward_overlap_pct: float
    side_overlap_pct: float
    epoch_s: float
    height_m: float
    azimuth_deg: float
    grid_azimuth_deg: float
    crosshatch: bool
    strips: int
    images: int
    images_thesis: int
    images_own_bands: int
    images_laid_out: int
    images_promise_bound: int | None
    base_m: float
    line_spacing_m: float
    footprint_along_m: float
    footprint_across_m: float
    path_length_m: float
    flight_time_min: float
    flights: int
    gsd_cm: float
    gsd_cm_min: float
    gsd_cm_max: float
    gsd_within_10pct: float
    sigma_xy_mm: float
    sigma_z_mm: float
    sigma_z_all_rays_mm: float
    max_speed_ms: float
    speed_ms: float
    shutter_s: float
    shutter_at_max_speed_s: float
    terrain: str | None
    home_ground_m: float | None
    home_lonlat: tuple[float, float]
    coverage: Coverage
    warnings: tuple[str, ...]
    notes: tuple[str, ...]
    #: how far from its station each photo may be taken with the promise kept (m)
    position_error_m: float | None = None
    #: the wind the plan is flown in (m/s, and the direction it blows from, deg); None: calm air
    wind_ms: float | None = None
    wind_from_deg: float | None = None
    #: in the wind: the airframe, and the least and most ground speed on the strips (m/s)
    airframe: str | None = None
    ground_speed_min_ms: float | None = None
    ground_speed_max_ms: float | None = None
    #: in the wind: the battery the flights draw, in minutes of the calm-air survey's draw
    battery_min: float | None = None
    #: the slowest speed any photo line is flown at (m/s; follow mode slows down where the
    #: ground is steep), and the share of the photo lines' length flown slower than
    #: ``speed_ms``; None: every photo line at ``speed_ms``
    slowest_ms: float | None = None
    slow_share: float | None = None
    #: metres of the flight path outside the area's outline (holes count as inside), and the
    #: farthest it goes out (m); None in a summary written before they were counted
    outside_m: float | None = None
    farthest_out_m: float | None = None
    #: the shortest path (m) any plan of these strips flies to keep the promise where this one
    #: keeps it, from its home and back (flightplan_gis.planning.path_bound); None over a DEM,
    #: along a corridor, and in a summary written before it was counted
    path_promise_bound_m: float | None = None
    #: how much more a metre of the path outside the outline cost than one inside when the
    #: azimuth and the sensor's side were chosen (PlanSettings.outside_weight); None in a
    #: summary written before it was weighed
    outside_weight: float | None = None

    def to_dict(self) -> dict[str, object]:
        """The summary as JSON keys and values (lists for tuples, the coverage as a dict);
        the wind's keys only for a plan flown in a wind."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.name in WIND_KEYS | SLOW_KEYS:
                continue
            out[f.name] = v.to_dict() if isinstance(v, Coverage) else list(v) if isinstance(v, tuple) else v
        return out

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> PlanSummary:
        """The summary of :meth:`to_dict`, typed again. A key a plan written by an older
        version lacks is None (``images_lower_bound`` was ``images_own_bands``)."""
        d = dict(d)
        if "images_own_bands" not in d and "images_lower_bound" in d:
            d["images_own_bands"] = d["images_lower_bound"]
        kw: dict[str, Any] = {}
        for f in fields(cls):
            v = d.get(f.name)
            if f.name == "coverage":
                v = Coverage.from_dict(v or {"promised": 0.0})
            elif isinstance(v, list):
                v = tuple(v)
            elif v is None and f.name in ("warnings", "notes"):
                v = ()
            kw[f.name] = v
        return cls(**kw)

    def to_rows(self) -> list[tuple[str, str]]:
        """(key, text) rows, as the GeoPackage's ``plan_summary`` table holds them: strings
        as they are, every other value as JSON."""
        return [(k, v if isinstance(v, str) else json.dumps(v)) for k, v in self.to_dict().items()]

    @classmethod
    def from_rows(cls, rows: Iterable[tuple[str, str | None]]) -> PlanSummary:
        """The summary of :meth:`to_rows`' (key, text) rows: the text of a field that holds
        a string is that string, any other text is JSON (``null`` for None)."""
        texts = {f.name for f in fields(cls) if f.type == "str"}
        maybe = {f.name for f in fields(cls) if f.type == "str | None"}
        d: dict[str, Any] = {}
        for k, v in rows:
            if v is None:
                d[k] = None
            elif k in texts or (k in maybe and v != "null"):
                d[k] = v
            else:
                try:
                    d[k] = json.loads(v)
                except (TypeError, ValueError):
                    d[k] = v
        return cls.from_dict(d)
