"""A written plan read back: the GeoPackage `flightplan plan` writes, typed again.

``read_plan`` gives its summary (the ``plan_summary`` table, :meth:`.results.PlanSummary.
from_rows`) and its camera stations' positions and strips: what ``flightplan check --plan``
compares the photos with, and what any shell can show of a plan it did not make. A file
adapter at the edge (pyogrio); the planning core does not import it.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import InputError
from .results import PlanSummary


@dataclass(frozen=True)
class WrittenPlan:
    """A plan GeoPackage's summary and stations (lon/lat, strip number), in flight order."""

    summary: PlanSummary
    lon: np.ndarray
    lat: np.ndarray
    strip: np.ndarray


def read_plan(path: str | os.PathLike[str], option: str = "⟦plan⟧") -> WrittenPlan:
    """The plan GeoPackage at ``path`` (``option``: how the user named it, for the message)."""
    import pyogrio

    p = Path(path)
    if not p.is_file():
        raise InputError(f"{option} {path} does not exist; give the GeoPackage `flightplan plan` wrote")
    try:
        table = pyogrio.read_dataframe(p, layer="plan_summary")
        st = pyogrio.read_dataframe(p, layer="camera_stations", columns=["strip", "lon", "lat"])
    except Exception:
        raise InputError(
            f"{option} {path} is not a plan GeoPackage (no plan_summary and camera_stations layers); "
            "give the .gpkg `flightplan plan` wrote"
        ) from None
    try:
        summary = PlanSummary.from_rows(zip(table["key"], table["value"]))
    except (TypeError, ValueError) as exc:
        raise InputError(f"{option} {path}: its plan_summary table cannot be read ({exc})") from None
    return WrittenPlan(summary, st["lon"].to_numpy(), st["lat"].to_numpy(), st["strip"].to_numpy())
