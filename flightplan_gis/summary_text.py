"""A plan's summary in words: the lines the command line prints and the plugin logs."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

from .fields import Shell
from .results import PlanSummary, percent

if TYPE_CHECKING:
    from .flown import AsFlown
    from .model import FlightPlan


def summary_lines(plan: FlightPlan, warnings: bool = True, shell: Shell = Shell.CLI) -> list[str]:
    """The plan's summary as the command line prints it, a line a figure, each with its unit;
    its notes, and its warnings unless ``warnings`` is False (a shell that shows them its own
    way)."""
    s = plan.summary(shell)
    cov = s.coverage
    lines = [
        f"Survey area   {s.area_name}: {s.area_m2:,.0f} m² ({s.area_m2 / 1e4:.2f} ha), UTM EPSG:{s.utm_epsg}",
        f"Camera        {s.camera}, {s.focal_mm:g} mm, long side {s.long_side} the strip"
        + (f" (auto: {auto_side(s)})" if s.long_side_auto else ""),
        f"Height        {s.height_m:.1f} m above ground; GSD {s.gsd_cm:.2f} cm"
        + (
            f" ({s.gsd_cm_min:.2f} to {s.gsd_cm_max:.2f} cm over the terrain, "
            f"{s.gsd_within_10pct * 100:.0f} % of the stations within 10 %; terrain mode {s.terrain})"
            if s.terrain
            else ""
        ),
        f"Footprint     {s.footprint_along_m:.1f} m along x {s.footprint_across_m:.1f} m across; "
        f"base {s.base_m:.2f} m, strip spacing {s.line_spacing_m:.2f} m",
        f"Strips        {s.strips} at azimuth {s.azimuth_deg:.1f}° (true north)"
        + (" with a crosshatch pass" if s.crosshatch else ""),
        f"Images        {s.images} planned ("
        + (
            f"{s.images_laid_out - s.images} stations of {s.images_laid_out} left to neighbouring strips; "
            if s.images_laid_out > s.images
            else ""
        )
        + f"Wade 2014 eq. 8 estimate: {s.images_thesis})",
        (
            f"Lower bound   any plan of parallel strips needs at least {s.images_promise_bound} images to keep the "
            f"promise on this area; this one takes {s.images / s.images_promise_bound:.2f}x that"
            if s.images_promise_bound
            else "Lower bound   none over a DEM (it counts flat footprints)"
        ),
        f"Accuracy      σxy {s.sigma_xy_mm:.1f} mm, σz {s.sigma_z_mm:.1f} mm (neighbouring pair; "
        f"{s.sigma_z_all_rays_mm:.1f} mm with all rays along the strip)",
        f"Speed         {s.speed_ms:.2f} m/s"
        + (" through the air" if s.airframe == "fixed-wing" else "")
        + (
            f", down to {s.slowest_ms:.2f} m/s on {s.slow_share * 100:.0f} % of the photo lines "
            + (
                "(steep ground, or a stretch spaced closer than the base)"
                if s.terrain is not None
                else "(the stretches spaced closer than the base)"
            )
            if s.slowest_ms is not None and s.slow_share is not None
            else ""
        )
        + f" (trigger interval allows {s.max_speed_ms:.2f} m/s"
        + (" over the ground" if s.airframe == "fixed-wing" else "")
        + f"); shutter 1/{1 / s.shutter_s:.0f} s or faster",
        *(
            [
                f"Wind          {s.wind_ms:g} m/s from {s.wind_from_deg:g}°, {s.airframe}: "
                f"{s.ground_speed_min_ms:.2f} to {s.ground_speed_max_ms:.2f} m/s over the ground on the strips"
            ]
            if s.wind_ms is not None
            else []
        ),
        f"Flight        {s.path_length_m / 1000:.2f} km, {s.flight_time_min:.1f} min in {s.flights} flight(s)"
        + (f", the battery of {s.battery_min:.1f} min in calm air" if s.battery_min is not None else "")
        + _outside(s),
        *_path_bound(s),
        f"Promise       {percent(cov.promised)} % of the area seen by ≥{cov.forward_images} images of one strip "
        f"and from ≥{cov.side_strips} strips"
        + (" on the real ground (every ground cell of the DEM projected into the images)" if cov.on_ground else "")
        + (f", each photo up to {s.position_error_m:g} m off its station" if s.position_error_m else "")
        + (f"; {cov.gap_m2:,.0f} m² short of it" if cov.gap_m2 is not None else ""),
        f"Coverage      {cov.seen_1 * 100:.1f} % of the area in ≥1 image, {cov.seen_2 * 100:.1f} % in ≥2",
    ]
    if cov.hidden:
        lines.append(
            f"Hidden        {percent(cov.hidden)} % of the area keeps the promise in the images' frames but is "
            "hidden from their cameras by the DEM's relief (roofs, walls, trees, crests); the promise counts what "
            "they see"
        )
    if cov.ground_forward_min is not None:
        assert cov.ground_narrowed is not None and cov.ground_side_min is not None  # measured together
        kf, ks = cov.ground_narrowed
        lines.append(
            f"On the ground neighbouring photos overlap ≥{cov.ground_forward_min * 100:.1f} % forward and "
            f"≥{cov.ground_side_min * 100:.1f} % side (footprints cast onto the DEM)"
            + (
                f"; base down to {kf * 100:.0f} % of the flat ground's where it needs more images along the "
                f"strips, spacing {ks * 100:.0f} %"
                if (kf, ks) != (1.0, 1.0)
                else ""
            )
        )
    for note in s.notes:
        lines.append(f"Note          {note}")
    if plan.ground_control is not None:
        from .ground_control import summary_lines as control_lines

        lines += control_lines(plan.ground_control)
    return lines + _warning_lines(s, warnings)


def as_flown_lines(results: Iterable[AsFlown]) -> list[str]:
    """The promise on the photos each written mission takes, flown as its target flies it
    (:func:`flightplan_gis.flown.as_flown`), a line a format."""
    return [
        f"As flown      {r.label}: {r.photos} photos keep the promise on {percent(r.promised)} % of the area, "
        f"each up to {r.position_error_m:g} m off" + (f" ({'; '.join(r.notes)})" if r.notes else "") + _held(r)
        for r in results
    ]


def _held(r: AsFlown) -> str:
    """What the photos a camera held to its trigger interval for every photo take keep, where
    they keep less: a run's last photo asked for sooner after the trigger's."""
    if r.held_photos is None or r.held_promised is None or r.held_promised >= r.promised:
        return ""
    return (
        f"; a camera that takes no photo sooner than {r.interval_s:g} s after the last, a run's last photo "
        f"included, takes {r.held_photos}, and they keep it on {percent(r.held_promised)} %"
    )


def _warning_lines(s: PlanSummary, warnings: bool) -> list[str]:
    lines = []
    if warnings:
        for w in s.warnings:
            lines.append(f"Warning       {w}")
    return lines


def _path_bound(s: PlanSummary) -> list[str]:
    """The shortest path any plan of these strips flies to keep the promise, and this one's
    ratio to it (:mod:`flightplan_gis.planning.path_bound`); no line where none is counted."""
    if not s.path_promise_bound_m or not s.path_length_m:
        return []
    where = "on this area" if s.coverage.promised >= 1.0 else "where this one keeps it"
    return [
        f"Path bound    any plan of these strips flies at least {s.path_promise_bound_m / 1000:.2f} km to keep the "
        f"promise {where}; this one flies {s.path_length_m / s.path_promise_bound_m:.2f}x that"
    ]


def auto_side(s: PlanSummary) -> str:
    """How ``--long-side auto`` chose: by flight time, with the path outside weighed in (each
    metre counted ``1 + outside_weight`` times)."""
    w = s.outside_weight or 0.0
    return f"the cheaper in flight time, a metre outside counted as {1 + w:g}" if w > 0 else "the faster"


def _outside(s: PlanSummary) -> str:
    """How much of the path is flown beyond the area's outline, and how far out."""
    if not s.outside_m or not s.path_length_m:
        return "" if s.outside_m is None else "; none of it outside the area's outline"
    # under 100 m in metres and the farthest under 10 m to a tenth, under 0.1 m to a
    # hundredth: never "0.00 km (1 %) ... 0 m out", nor "0 m of it (0 %) ... 0.0 m out"
    if s.outside_m < 0.5:
        length = "under 1 m"
    else:
        length = f"{s.outside_m:.0f} m" if s.outside_m < 100.0 else f"{s.outside_m / 1000:.2f} km"
    far = s.farthest_out_m or 0.0
    share = 100 * s.outside_m / s.path_length_m
    pct = "under 1 %" if share < 0.5 else f"{share:.0f} %"
    digits = 2 if far < 0.1 else 1 if far < 10.0 else 0
    return f"; {length} of it ({pct}) outside the area's outline, up to {far:.{digits}f} m out"
