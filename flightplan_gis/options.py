"""The WADE_flight2014 options table: eight flying heights side by side (Appendix A)."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import photogrammetry as pg
from .errors import InputError
from .imaging import ImagingSetup, check_positive

if TYPE_CHECKING:
    from .area import SurveyArea

#: The table's columns, in order: (key, heading, unit, format).
COLUMNS = (
    ("height_m", "Height", "m", "{:.0f}"),
    ("gsd_mm", "GSD", "mm", "{:.1f}"),
    ("footprint_along_m", "Foot along", "m", "{:.1f}"),
    ("footprint_across_m", "Foot across", "m", "{:.1f}"),
    ("base_m", "Base", "m", "{:.2f}"),
    ("line_spacing_m", "Spacing", "m", "{:.2f}"),
    ("images_per_strip", "Img/strip", "", "{:d}"),
    ("strips", "Strips", "", "{:d}"),
    ("images_thesis", "Images", "", "{:d}"),
    ("sigma_xy_mm", "σxy", "mm", "{:.1f}"),
    ("sigma_z_mm", "σz", "mm", "{:.1f}"),
    ("sigma_z_all_rays_mm", "σz all rays", "mm", "{:.1f}"),
    ("max_speed_ms", "Max speed", "m/s", "{:.2f}"),
    ("shutter_s", "Shutter", "s", "1/{:.0f}"),
    ("flight_time_min", "Time", "min", "{:.1f}"),
)


@dataclass(frozen=True)
class OptionsTable:
    setup: ImagingSetup
    dx_m: float
    dy_m: float
    rows: tuple[dict[str, float], ...]  # the counts are ints

    def to_dict(self) -> dict[str, object]:
        s = self.setup
        return {
            "camera": s.camera.name,
            "focal_mm": s.focal_mm,
            "dx_m": self.dx_m,
            "dy_m": self.dy_m,
            "forward_overlap_pct": s.forward * 100,
            "side_overlap_pct": s.side * 100,
            "epoch_s": s.epoch_s,
            "long_side": s.long_side,
            "pixel_error_px": s.pixel_error,
            "rays_along_strip": s.rays_along,
            "rows": [dict(r) for r in self.rows],
        }


def heights(min_height_m: float, step_m: float = 5.0, count: int = 8) -> np.ndarray:
    check_positive("minimum height", min_height_m, "metres")
    check_positive("height step", step_m, "metres")
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= 100:
        raise InputError(f"count must be a whole number of heights from 1 to 100, got {count!r}")
    return min_height_m + step_m * np.arange(count, dtype=float)


def flight_options(
    setup: ImagingSetup,
    dx_m: float,
    dy_m: float,
    min_height_m: float,
    step_m: float = 5.0,
    count: int = 8,
    planned_images: Callable[[float], int] | None = None,
) -> OptionsTable:
    """The options table over ``count`` heights from ``min_height_m`` in ``step_m`` steps.

    ``dx_m`` is the area's extent along the strips, ``dy_m`` across them (the thesis's Dx,
    Dy). ``planned_images``, when given, is a callable height -> the count a real layout
    plans; it adds an ``images`` column.
    """
    check_positive("Dx", dx_m, "metres")
    check_positive("Dy", dy_m, "metres")
    h = heights(min_height_m, step_m, count)
    g = setup.at(h)
    per_strip, strips, total = pg.images_thesis(dx_m, dy_m, g.base_m, g.line_spacing_m)
    t = pg.flight_time_thesis_s(dx_m, strips, g.max_speed_ms)
    rows = []
    for i in range(len(h)):
        row = {
            "height_m": float(h[i]),
            "gsd_mm": float(g.gsd_m[i] * 1000),
            "footprint_along_m": float(g.footprint_along_m[i]),
            "footprint_across_m": float(g.footprint_across_m[i]),
            "base_m": float(g.base_m[i]),
            "line_spacing_m": float(g.line_spacing_m[i]),
            "images_per_strip": int(per_strip[i]),
            "strips": int(strips[i]),
            "images_thesis": int(total[i]),
            "sigma_xy_mm": float(g.sigma_xy_m[i] * 1000),
            "sigma_z_mm": float(g.sigma_z_m[i] * 1000),
            "sigma_z_all_rays_mm": float(g.sigma_z_all_rays_m[i] * 1000),
            "max_speed_ms": float(g.max_speed_ms[i]),
            "shutter_s": float(g.shutter_s[i]),
            "flight_time_min": float(t[i] / 60.0),
        }
        if planned_images is not None:
            row["images"] = int(planned_images(float(h[i])))
        rows.append(row)
    return OptionsTable(setup=setup, dx_m=float(dx_m), dy_m=float(dy_m), rows=tuple(rows))


def format_table(table: OptionsTable) -> str:
    """The table as a person reads it: one line a height, units in the header."""
    cols = list(COLUMNS)
    if table.rows and "images" in table.rows[0]:
        cols.insert(9, ("images", "Planned", "", "{:d}"))
    cells = []
    for row in table.rows:
        line = []
        for key, _, _, fmt in cols:
            v = row[key]
            line.append(fmt.format(1.0 / v) if key == "shutter_s" else fmt.format(v))
        cells.append(line)
    head1 = [h for _, h, _, _ in cols]
    head2 = [f"({u})" if u else "" for _, _, u, _ in cols]
    widths = [max(len(head1[i]), len(head2[i]), *(len(c[i]) for c in cells)) for i in range(len(cols))]
    out = ["  ".join(x.rjust(w) for x, w in zip(r, widths)) for r in (head1, head2, *cells)]
    s = table.setup
    notes = (
        f"{s.camera.name}, {s.focal_mm:g} mm lens, long side {s.long_side} the strip; area Dx {table.dx_m:g} m "
        f"x Dy {table.dy_m:g} m; overlap {s.forward * 100:g} % forward, {s.side * 100:g} % side; "
        f"one photo every {s.epoch_s:g} s; pixel error {s.pixel_error:g} px."
    )
    legend = (
        "Images: Wade (2014) eq. 8, ceil(Dx/base) x ceil(Dy/spacing), no photos past the ends. "
        f"σz: eq. 13 (neighbouring pair); σz all rays: the {s.rays_along} images of a strip that see a point. "
        f"Shutter: longest exposure for {s.blur_px:g} px blur at the max speed. "
        "Time: strips x Dx / max speed, no turns."
    )
    if table.rows and "images" in table.rows[0]:
        legend += " Planned: the images the real layout takes (edges covered, strips past each side)."
    return "\n".join([notes, "", *out, "", legend])


def write_csv(table: OptionsTable, path: str | os.PathLike[str]) -> None:
    from .atomic import atomic_write_text

    keys = list(table.rows[0].keys())
    lines = [",".join(keys)]
    for row in table.rows:
        lines.append(",".join(f"{row[k]:.6g}" if isinstance(row[k], float) else str(row[k]) for k in keys))
    atomic_write_text(path, "\n".join(lines) + "\n")


def to_html(table: OptionsTable, title: str = "Flight options") -> str:
    """The table as a small standalone HTML page."""
    import html

    s = table.setup
    keys = list(table.rows[0].keys()) if table.rows else []
    head = "".join(f"<th>{html.escape(k)}</th>" for k in keys)
    body = "".join(
        "<tr>"
        + "".join(f"<td>{r[k]:.4g}</td>" if isinstance(r[k], float) else f"<td>{r[k]}</td>" for k in keys)
        + "</tr>"
        for r in table.rows
    )
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title></head><body>"
        f"<h1>{html.escape(title)}</h1><p>{html.escape(s.camera.name)}, {s.focal_mm:g} mm; Dx {table.dx_m:.1f} m, "
        f"Dy {table.dy_m:.1f} m; overlap {s.forward * 100:g} / {s.side * 100:g} %; one photo every {s.epoch_s:g} s"
        f"</p><table border=1><tr>{head}</tr>{body}</table></body></html>"
    )


def area_options(
    area: SurveyArea, setup: ImagingSetup, min_height_m: float, step_m: float = 5.0, count: int = 8
) -> OptionsTable:
    """The options table for a real area: Dx, Dy along and across its best azimuth, and an
    ``images`` column with the count the layout really plans at each height."""
    from .model import PlanSettings
    from .planning.azimuth import best_extent
    from .planning.pipeline import plan_survey

    dx, dy, az_grid = best_extent(area, setup, min_height_m)
    az = az_grid + area.convergence_deg

    def planned(h: float) -> int:
        return plan_survey(area, setup, PlanSettings(height_m=h, azimuth_deg=az)).images

    return flight_options(setup, dx, dy, min_height_m, step_m, count, planned_images=planned)
