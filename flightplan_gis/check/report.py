"""The photo check's report: ``check_report.html``, one self-contained page for the field
crew and the office - the verdict, the gap map, the gaps with their causes, planned versus
taken per strip, the flagged and the skipped photos. Drawn with matplotlib (Agg), like the
survey report; every number sits in an element with a ``data-key`` attribute.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from ..fields import render
from ..report import CSS
from ..report_figures import mpl_pyplot, png_bytes
from .faults import Fault

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..area import SurveyArea
    from ..model import FlightPlan
    from .layers import CheckSummary
    from .verdict import CheckResult

CAUSE_COLOURS = {"missing photos": "#d62728", "too_high": "#9467bd", "tilted": "#1f77b4", "blurred": "#8c564b"}


def gap_map(
    area_utm: BaseGeometry,
    footprints: Iterable[BaseGeometry],
    faults: Iterable[Fault],
    gaps: Iterable[BaseGeometry],
    causes: Iterable[str],
    lines: Iterable[BaseGeometry] = (),
    title: str = "",
    epsg: int | None = None,
) -> Figure:
    """The area's outline, every footprint as flown (the flagged ones filled orange), the gaps
    filled by cause and labelled with their area, and the reflight's lines dashed."""
    mpl_pyplot()  # matplotlib on Agg, in the reports' style
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    fig, ax = plt.subplots(figsize=(8, 6), dpi=110)
    rings = [np.asarray(g.exterior.coords) for g in footprints]
    bad = np.array([bool(f) for f in faults], dtype=bool)
    ax.add_collection(
        PolyCollection(
            [r for r, b in zip(rings, bad) if not b],
            facecolors="none",
            edgecolors="#2e8b57",
            linewidths=0.25,
            alpha=0.5,
        )
    )
    ax.add_collection(
        PolyCollection(
            [r for r, b in zip(rings, bad) if b], facecolors="#ffa50033", edgecolors="#e08000", linewidths=0.8
        )
    )
    for g, cause in zip(gaps, causes):
        for poly in shapely.get_parts(g):
            x, y = poly.exterior.xy
            ax.fill(
                x,
                y,
                facecolor=CAUSE_COLOURS.get(cause.split(", ")[0], "#d62728"),
                alpha=0.75,
                edgecolor="black",
                linewidth=0.6,
            )
        c = g.representative_point()
        ax.annotate(
            f"{cause}\n{g.area:,.0f} m²",
            (c.x, c.y),
            fontsize=8,
            ha="center",
            va="center",
            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8},
        )
    for line in lines:
        for part in shapely.get_parts(line):
            x, y = np.asarray(part.coords)[:, 0], np.asarray(part.coords)[:, 1]
            ax.plot(x, y, color="#1f3a93", linewidth=0.9, linestyle="--")
    for poly in shapely.get_parts(area_utm):
        for ring in [poly.exterior, *poly.interiors]:
            x, y = ring.xy
            ax.plot(x, y, color="black", linewidth=1.4)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(f"UTM easting (m){f', EPSG:{epsg}' if epsg else ''}")
    ax.set_ylabel("northing (m)")
    ax.ticklabel_format(useOffset=False, style="plain")
    fig.tight_layout()
    return fig


def _map_of(result: CheckResult, area: SurveyArea, again: FlightPlan | None = None) -> Figure:
    lines = [shapely.LineString(np.asarray(f.path)) for f in again.flights] if again is not None else []
    title = (
        f"{area.name}: promise kept on {100 * result.promised:.1f} % ({len(result.photos)} photos, "
        f"{len(result.gaps)} gaps)" + ("; dashed: the reflight" if lines else "")
    )
    return gap_map(
        area.utm,
        result.footprints,
        result.flags,
        [g.polygon for g in result.gaps],
        [g.cause for g in result.gaps],
        lines,
        title,
        area.utm_epsg,
    )


def render_html(
    result: CheckResult,
    area: SurveyArea,
    summary: CheckSummary,
    skipped: Sequence[tuple[str, str]] = (),
    per_strip: Sequence[tuple[int, int, int]] | None = None,
    again: FlightPlan | None = None,
) -> str:
    s = summary
    rule = result.rules()
    png = png_bytes(_map_of(result, area, again))
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Photo check: "
        f"{html.escape(area.name)}</title><style>{CSS}</style></head><body>",
        f"<h1>Photo check: {html.escape(area.name)}</h1>",
        "<p class='muted'>The flight's photos against the overlap promise, checked with flightplan_gis.</p>",
        "<h2>Verdict</h2><table>",
    ]
    rows = [
        ("Photos read", "photos", s["photos"], ""),
        ("Skipped", "skipped", s["skipped"], "no GPS or unreadable"),
        ("Usable", "usable", s["usable"], ""),
        ("Too high", "too_high", s["too_high"], rule[Fault.TOO_HIGH]),
        ("Tilted", "tilted", s["tilted"], rule[Fault.TILTED]),
        ("Blurred", "blurred", s["blurred"], rule[Fault.BLURRED]),
        ("Outside the area", "outside_area", s["outside_area"], ""),
        ("Strips flown", "strips", s["strips"], ""),
        (
            "Promise kept",
            "promised_pct",
            f"{s['promised_pct']:.2f}",
            f"% of the area ({s['forward_images']} photos of one strip, {s['side_strips']} strips)",
        ),
        ("Gaps", "gaps", s["gaps"], f"{s['gap_m2']:,.0f} m²"),
        ("Planned height", "planned_height_m", f"{s['planned_height_m']:.1f}", "m above ground"),
        (
            "GSD planned / median / worst",
            "gsd_cm_median",
            f"{s['planned_gsd_cm']:.2f} / {s['gsd_cm_median']:.2f} / {s['gsd_cm_max']:.2f}",
            "cm",
        ),
        ("Worst blur", "blur_px_max", f"{s['blur_px_max']:.2f}", "px"),
    ]
    for label, key, value, unit in rows:
        parts.append(f"<tr><th class='l'>{label}</th><td data-key='{key}'>{value}</td><td class='l'>{unit}</td></tr>")
    parts.append("</table>")
    parts.append(f"<p data-key='heights'>Heights: {html.escape(s.get('heights', ''))}.</p>")
    if result.warnings:
        parts.append("<ul>" + "".join(f"<li>{html.escape(render(w))}</li>" for w in result.warnings) + "</ul>")
    parts.append("<h2>Gap map</h2>")
    parts.append(f"<img alt='gap map' src='data:image/png;base64,{base64.b64encode(png).decode()}'>")
    parts.append("<h2>Gaps</h2><table><tr><th>#</th><th class='l'>Cause</th><th>Area (m²)</th></tr>")
    for i, gap in enumerate(result.gaps, 1):
        parts.append(
            f"<tr><td>{i}</td><td class='l' data-key='gap{i}_cause'>{html.escape(gap.cause)}</td>"
            f"<td data-key='gap{i}_m2'>{gap.area_m2:,.0f}</td></tr>"
        )
    parts.append("</table>")
    if per_strip:
        parts.append("<h2>Planned and taken per strip</h2><table><tr><th>Strip</th><th>Planned</th><th>Taken</th></tr>")
        for st, n, t in per_strip:
            parts.append(
                f"<tr{' class=chosen' if t < n else ''}><td>{st}</td><td>{n}</td>"
                f"<td data-key='strip{st}_taken'>{t}</td></tr>"
            )
        parts.append("</table>")
    flagged = [(p, f, i) for i, (p, f) in enumerate(zip(result.photos, result.flags)) if f]
    parts.append(
        "<h2>Flagged photos</h2><table><tr><th class='l'>File</th><th class='l'>Why</th><th>Height (m)</th>"
        "<th>Tilt (°)</th><th>Blur (px)</th></tr>"
    )
    for p, f, i in flagged:
        parts.append(
            f"<tr><td class='l'>{html.escape(Path(p.path).name)}</td><td class='l'>{f}</td>"
            f"<td>{result.height_m[i]:.1f}</td><td>{result.tilt_deg[i]:.1f}</td><td>{result.blur_px[i]:.2f}"
            "</td></tr>"
        )
    parts.append("</table>")
    if skipped:
        parts.append(
            "<h2>Skipped files</h2><ul>"
            + "".join(f"<li>{html.escape(f)}: {html.escape(w)}</li>" for f, w in skipped)
            + "</ul>"
        )
    if again is not None:
        parts.append(
            f"<h2>Reflight</h2><p data-key='reflight'>{again.images} images on {again.strips} strips over "
            f"the gaps, {again.flight_time_s / 60:.1f} min; the promise kept on "
            f"{100 * again.coverage.promised:.1f} % of them.</p>"
        )
    parts.append("</body></html>")
    return "\n".join(parts)
