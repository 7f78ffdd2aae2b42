"""plan_survey(): an area, a camera setup and the survey's wishes in, a FlightPlan out.

The planner's public face; its stages are :mod:`flightplan_gis.planning`'s, one module each.
"""

from __future__ import annotations

from .model import FlightPlan, PlanSettings
from .options import area_options
from .planning.azimuth import best_extent, choose_azimuth, rank_azimuths
from .planning.coverage import coverage
from .planning.figures import promise_of
from .planning.pipeline import STAGES, plan_survey

__all__ = [
    "STAGES",
    "FlightPlan",
    "PlanSettings",
    "area_options",
    "best_extent",
    "choose_azimuth",
    "coverage",
    "plan_survey",
    "promise_of",
    "rank_azimuths",
]
