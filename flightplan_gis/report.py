"""The survey report: one self-contained HTML page and a PDF a surveyor can hand over.

A map of the plan, the summary, the WADE_flight2014 options table with the chosen height
marked, the plots of ground pixel size and accuracy against height (Wade 2014, figures 23
and 25), the camera settings (shutter for 0.5 and 1 px blur, an f-number that keeps the
ground sharp, the thesis's ISO advice), a direct georeferencing budget for two classes of
positioning, and the assumptions. Figures are drawn with matplotlib (Agg); nothing is
fetched at render time. Every number in the HTML sits in an element with a ``data-key``
attribute, so tests (and people) can find it.
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Literal, Protocol, TypedDict

import numpy as np

from . import georef, hooks
from . import photogrammetry as pg
from .atomic import staged
from .fields import render
from .options import COLUMNS, flight_options
from .report_figures import height_plot, mpl_pyplot, plan_map, png_bytes
from .summary_text import auto_side

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .imaging import ImagingSetup
    from .model import FlightPlan
    from .options import OptionsTable

#: Two classes of on-board positioning for the georeferencing table (assumptions, stated).
GNSS_CLASSES = (
    (
        "RTK/PPK GNSS with a survey-grade IMU",
        dict(gnss_h_m=0.02, gnss_v_m=0.03, roll_pitch_deg=0.02, yaw_deg=0.05, sync_s=0.001),
    ),
    (
        "Stand-alone GNSS with a consumer IMU",
        dict(gnss_h_m=1.5, gnss_v_m=3.0, roll_pitch_deg=0.5, yaw_deg=1.0, sync_s=0.05),
    ),
)

ISO_ADVICE = (
    "Set the shutter first (it is fixed by the motion blur), then the aperture for depth of field; raise the ISO "
    "only as far as the light needs: higher ISO makes grainy images whose pixels measure worse "
    "(Wade 2014, section 3.5.4)."
)


# --- the report's numbers -------------------------------------------------------------------


class CameraSettings(TypedDict):
    """:func:`camera_settings`: the shutter for 0.5 and 1 px of motion blur (s), the pixel
    pitch (µm), and for a circle of confusion of 1 and 2 px (``coc1px``, ``coc2px``) the least
    f-number that keeps the ground sharp, the full stop at or above it (None: beyond f/32),
    the f-number where diffraction starts to blur more, and the hyperfocal distance at that
    stop (m; at f/32 beyond it)."""

    shutter_05px_s: float
    shutter_1px_s: float
    pixel_pitch_um: float
    f_min_coc1px: float
    f_stop_coc1px: float | None
    f_diffraction_coc1px: float
    hyperfocal_at_f_stop_coc1px_m: float
    f_min_coc2px: float
    f_stop_coc2px: float | None
    f_diffraction_coc2px: float
    hyperfocal_at_f_stop_coc2px_m: float


def aperture_text(cam: CameraSettings, k: Literal[1, 2]) -> str:
    """The aperture range for a circle of confusion of k pixels, in words."""
    if k == 1:
        lo, hi = cam["f_stop_coc1px"], cam["f_diffraction_coc1px"]
    else:
        lo, hi = cam["f_stop_coc2px"], cam["f_diffraction_coc2px"]
    if lo is None:
        return "no full stop up to f/32 keeps the ground sharp: fly higher or use a shorter lens"
    if lo > hi:
        return f"f/{lo:g} for depth of field, beyond the diffraction limit f/{hi:.1f}: fly higher"
    return (
        f"any f-number from f/{lo:g} (depth of field, focused at the hyperfocal distance) up to "
        f"f/{hi:.1f} (beyond it diffraction blurs more than the circle of confusion)"
    )


def _aperture(nearest_m: float, focal_mm: float, coc_mm: float) -> tuple[float, float | None, float, float]:
    """For a circle of confusion of ``coc_mm``: the least f-number that keeps the ground from
    ``nearest_m`` on sharp, its full stop (None: beyond f/32), the diffraction limit, and the
    hyperfocal distance at that stop (m; at f/32 beyond it)."""
    n_min = float(pg.min_f_number_for_ground(nearest_m, focal_mm, coc_mm))
    stop = pg.round_up_f_stop(max(n_min, 1.0))
    diffraction = float(pg.max_f_number_for_diffraction(coc_mm))
    return n_min, stop, diffraction, float(pg.hyperfocal_m(focal_mm, stop or 32, coc_mm))


def camera_settings(plan: FlightPlan) -> CameraSettings:
    """Shutter, aperture and ISO advice at the plan's speed and height."""
    s = plan.setup
    cam = s.camera
    gsd_min = float(plan.station_gsd_m().min())
    nearest = float(plan.stations.height_agl_m.min())
    f_min1, f_stop1, f_diffraction1, hyperfocal1 = _aperture(nearest, s.focal_mm, 1 * cam.pixel_pitch_mm)
    f_min2, f_stop2, f_diffraction2, hyperfocal2 = _aperture(nearest, s.focal_mm, 2 * cam.pixel_pitch_mm)
    return {
        "shutter_05px_s": float(pg.shutter_s(gsd_min, plan.fastest_ms, 0.5)),
        "shutter_1px_s": float(pg.shutter_s(gsd_min, plan.fastest_ms, 1.0)),
        "pixel_pitch_um": cam.pixel_pitch_mm * 1000,
        "f_min_coc1px": f_min1,
        "f_stop_coc1px": f_stop1,
        "f_diffraction_coc1px": f_diffraction1,
        "hyperfocal_at_f_stop_coc1px_m": hyperfocal1,
        "f_min_coc2px": f_min2,
        "f_stop_coc2px": f_stop2,
        "f_diffraction_coc2px": f_diffraction2,
        "hyperfocal_at_f_stop_coc2px_m": hyperfocal2,
    }


def georef_rows(plan: FlightPlan) -> list[dict[str, Any]]:
    corner = float(plan.figures.footprint_diagonal_half_m)
    rows: list[dict[str, Any]] = []
    for name, kw in GNSS_CLASSES:
        b = georef.budget(
            plan.height_m,
            plan.fastest_ms,
            kw["gnss_h_m"],
            kw["gnss_v_m"],
            kw["roll_pitch_deg"],
            kw["yaw_deg"],
            kw["sync_s"],
            corner,
        )
        rows.append(
            {
                "class": name,
                **kw,
                **{k: getattr(b, k) for k in ("position_m", "tilt_m", "yaw_m", "sync_m", "horizontal_m", "vertical_m")},
            }
        )
    return rows


def options_for(plan: FlightPlan, count: int = 8, step_m: float = 5.0) -> OptionsTable:
    """The options table around the plan's height: ``count`` heights in ``step_m`` steps,
    the chosen one among them, with up to half of them below it but none below one step."""
    from .planning import layout as lay

    below = max(0, min((count - 1) // 2, round(plan.height_m / step_m - 1)))
    dx, dy = lay.extent(plan.area.utm, plan.grid_azimuth_deg)
    return flight_options(plan.setup, dx, dy, plan.height_m - below * step_m, step_m, count)


def assumptions(plan: FlightPlan) -> list[str]:
    s = plan.setup
    out = [
        f"Forward overlap {s.forward * 100:g} %, side overlap {s.side * 100:g} %; the sensor's long side lies "
        f"{s.long_side} the strip ({'as in the thesis' if s.long_side == 'along' else 'landscape, fewer strips'}).",
        f"Image measurement error {s.pixel_error:g} px (Wade 2014 eq. 12); height σ from the neighbouring pair "
        f"(eq. 13) and, as an extra, from all {s.rays_along} images of a strip that see a point.",
        f"One photo every {s.epoch_s:g} s; speed {plan.speed_ms:.2f} m/s; {plan.settings.turn_s:g} s lost a turn.",
        "GSD = sensor width / image width x height / focal length; footprints are nadir rectangles.",
    ]
    if plan.settings.dem is None:
        out.append("Flat ground at the take-off point's elevation (no DEM).")
    else:
        out.append(f"Heights above a DEM ({plan.settings.terrain} mode).")
    out.extend(render(n) for n in plan.area.notes)
    out.extend(render(w) for w in plan.warnings)
    return out


# --- HTML and PDF ----------------------------------------------------------------------------


class _Pages(Protocol):
    """The PDF being written (matplotlib's PdfPages, whose savefig its stubs leave untyped)."""

    def savefig(self, figure: Figure) -> None: ...


CSS = """
body{font-family:'DejaVu Sans',Helvetica,Arial,sans-serif;margin:2em auto;max-width:60em;color:#222;line-height:1.35}
h1{font-size:1.6em;margin-bottom:.2em}
h2{font-size:1.15em;border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.6em}
table{border-collapse:collapse;font-size:.85em;margin:.5em 0}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:right}th{background:#f2f2f2}
td.l,th.l{text-align:left}tr.chosen td{background:#fff4c2;font-weight:bold}
img{max-width:100%}.muted{color:#666;font-size:.85em}
"""


def _fmt(v: object, digits: int = 2) -> str:
    if v is None:
        return "–"
    if isinstance(v, (int, np.integer)):
        return f"{int(v)}"
    if isinstance(v, float):
        return f"{v:.{digits}f}"
    return html.escape(str(v))


def _summary_rows(plan: FlightPlan) -> list[tuple[str, str, object, str, int]]:
    s = plan.summary()
    cov = s.coverage
    rows: list[tuple[str, str, object, str, int]] = [
        ("Area", "area_m2", s.area_m2, "m²", 0),
        ("UTM zone", "utm_epsg", s.utm_epsg, "EPSG", 0),
        ("Camera", "camera", s.camera, "", 0),
        ("Focal length", "focal_mm", s.focal_mm, "mm", 2),
        ("Flying height", "height_m", s.height_m, "m above ground", 1),
        ("Ground pixel size", "gsd_cm", s.gsd_cm, "cm", 2),
        ("Strips", "strips", s.strips, "", 0),
        ("Azimuth", "azimuth_deg", s.azimuth_deg, "° from true north", 1),
        ("Images (planned)", "images", s.images, "", 0),
        ("Images (thesis eq. 8)", "images_thesis", s.images_thesis, "", 0),
        ("Images (laid out, before run ends were left to neighbours)", "images_laid_out", s.images_laid_out, "", 0),
        ("Images (each strip on its own band)", "images_own_bands", s.images_own_bands, "", 0),
        ("Images (lower bound for the promise, any strips)", "images_promise_bound", s.images_promise_bound, "", 0),
        (
            "Sensor long side",
            "long_side",
            s.long_side,
            "the strip" + (f" (auto: {auto_side(s)})" if s.long_side_auto else ""),
            0,
        ),
        ("Flights", "flights", s.flights, "", 0),
        ("Flight time", "flight_time_min", s.flight_time_min, "min", 1),
        ("Path length", "path_length_m", s.path_length_m, "m", 0),
        (
            "Path length (lower bound for the promise, these strips)",
            "path_promise_bound_m",
            s.path_promise_bound_m,
            "m",
            0,
        ),
        ("Speed", "speed_ms", s.speed_ms, "m/s", 2),
        ("Planimetric σ", "sigma_xy_mm", s.sigma_xy_mm, "mm", 1),
        ("Height σ (pair)", "sigma_z_mm", s.sigma_z_mm, "mm", 1),
        ("Height σ (all rays)", "sigma_z_all_rays_mm", s.sigma_z_all_rays_mm, "mm", 1),
        (
            "Overlap promise kept",
            "promised",
            cov.promised * 100,
            f"% of the area ({cov.forward_images} images of one strip, {cov.side_strips} strips)",
            1,
        ),
        ("Seen by ≥ 2 images", "seen_2", cov.seen_2 * 100, "% of the area", 1),
    ]
    if cov.hidden:
        rows.append(
            (
                "Hidden by the relief",
                "hidden",
                cov.hidden * 100,
                "% of the area: in the images' frames, out of their cameras' sight (roofs, walls, trees, crests)",
                1,
            )
        )
    gc = plan.ground_control
    if gc is not None:
        rows.append(
            (
                "Ground control",
                "gcps",
                len(gc.control),
                f"control points and {len(gc.checks)} checkpoints (each in ≥"
                f"{min((p.images_one_flight for p in gc.points), default=0)} photos of one flight)",
                0,
            )
        )
    if s.wind_ms is not None:
        rows += [
            ("Wind", "wind_ms", s.wind_ms, f"m/s from {s.wind_from_deg:g}° (true north), {s.airframe}", 1),
            (
                "Ground speed on the strips",
                "ground_speed_max_ms",
                s.ground_speed_max_ms,
                f"m/s at most, {s.ground_speed_min_ms:.2f} at least",
                2,
            ),
            ("Battery drawn", "battery_min", s.battery_min, "min of the calm-air survey's draw", 1),
        ]
    return rows


def _flight_rows(plan: FlightPlan) -> list[tuple[int, float, float, float]]:
    """(flight, path km, time min, battery min in calm-air minutes) of every flight."""
    return [
        (f.number, f.length_m / 1000.0, f.time_s / 60.0, (f.battery_s if f.battery_s is not None else f.time_s) / 60.0)
        for f in plan.flights
    ]


def render_html(plan: FlightPlan, options_table: OptionsTable, figures: dict[str, bytes]) -> str:
    cam = camera_settings(plan)
    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Survey plan: "
        f"{html.escape(plan.area.name)}</title><style>{CSS}</style></head><body>"
    ]
    parts.append(f"<h1>Survey plan: {html.escape(plan.area.name)}</h1>")
    parts.append(
        "<p class='muted'>Photogrammetric UAV survey planned with flightplan_gis after Wade (2014), "
        "WADE_flight2014.</p>"
    )
    parts.append("<h2>Map</h2>")
    parts.append(f"<img alt='plan map' src='data:image/png;base64,{base64.b64encode(figures['map']).decode()}'>")
    parts.append("<h2>Summary</h2><table>")
    for label, key, value, unit, d in _summary_rows(plan):
        parts.append(
            f"<tr><th class='l'>{label}</th><td data-key='{key}'>{_fmt(value, d)}</td><td class='l'>{unit}</td></tr>"
        )
    parts.append("</table>")
    parts.append(
        "<h2>Flights</h2><table><tr><th>Flight</th><th>Path (km)</th><th>Time (min)</th>"
        "<th>Battery (min in calm air)</th></tr>"
    )
    for n, km, t, b in _flight_rows(plan):
        parts.append(
            f"<tr data-flight='{n}'><td>{n}</td><td>{km:.2f}</td><td data-key='time_min'>{t:.1f}</td>"
            f"<td data-key='battery_min'>{b:.1f}</td></tr>"
        )
    parts.append("</table>")
    parts.append("<h2>Options (WADE_flight2014)</h2><table><tr>")
    cols = list(COLUMNS)
    parts.append("".join(f"<th>{h}<br><span class='muted'>{u}</span></th>" for _, h, u, _ in cols) + "</tr>")
    for row in options_table.rows:
        chosen = abs(row["height_m"] - plan.height_m) < 1e-9
        parts.append(f"<tr{' class=chosen' if chosen else ''} data-height='{row['height_m']:g}'>")
        for key, _, _, fmt in cols:
            v = row[key]
            text = fmt.format(1.0 / v) if key == "shutter_s" else fmt.format(v)
            parts.append(f"<td data-key='{key}'>{text}</td>")
        parts.append("</tr>")
    parts.append(
        "</table><p class='muted'>The chosen height is marked. Images: the thesis's estimate (eq. 8). "
        "Time: strips × Dx / max speed, no turns.</p>"
    )
    parts.append("<h2>Ground pixel size and accuracy against height</h2>")
    parts.append(f"<img alt='height plot' src='data:image/png;base64,{base64.b64encode(figures['heights']).decode()}'>")
    parts.append("<h2>Camera settings</h2><table>")
    rows = [
        ("Shutter for 0.5 px blur", "shutter_05px_s", f"1/{1 / cam['shutter_05px_s']:.0f}", "s or faster"),
        ("Shutter for 1 px blur", "shutter_1px_s", f"1/{1 / cam['shutter_1px_s']:.0f}", "s or faster"),
        (
            "Aperture (circle of confusion 1 px)",
            "f_stop_coc1px",
            f"f/{cam['f_stop_coc1px']:g}" if cam["f_stop_coc1px"] else "beyond f/32",
            aperture_text(cam, 1),
        ),
        (
            "Aperture (circle of confusion 2 px)",
            "f_stop_coc2px",
            f"f/{cam['f_stop_coc2px']:g}" if cam["f_stop_coc2px"] else "beyond f/32",
            aperture_text(cam, 2),
        ),
    ]
    for label, key, value, note in rows:
        parts.append(f"<tr><th class='l'>{label}</th><td data-key='{key}'>{value}</td><td class='l'>{note}</td></tr>")
    parts.append(f"</table><p>{html.escape(ISO_ADVICE)}</p>")
    parts.append(
        "<h2>Direct georeferencing budget</h2><table><tr><th class='l'>Positioning (assumed)</th>"
        "<th>GNSS h / v (m)</th><th>roll-pitch / yaw (°)</th><th>sync (ms)</th><th>position</th>"
        "<th>tilt</th><th>yaw</th><th>sync</th><th>horizontal</th><th>vertical</th></tr>"
    )
    for i, r in enumerate(georef_rows(plan)):
        parts.append(
            f"<tr><td class='l'>{html.escape(r['class'])}</td><td>{r['gnss_h_m']:g} / {r['gnss_v_m']:g}</td>"
            f"<td>{r['roll_pitch_deg']:g} / {r['yaw_deg']:g}</td><td>{r['sync_s'] * 1000:g}</td>"
            + "".join(
                f"<td data-key='georef{i}_{k}'>{r[k]:.3f}</td>"
                for k in ("position_m", "tilt_m", "yaw_m", "sync_m", "horizontal_m", "vertical_m")
            )
            + "</tr>"
        )
    parts.append(
        "</table><p class='muted'>Ground errors in metres (1 σ) at the plan's height and speed; yaw at "
        "the image corner.</p>"
    )
    parts.append(
        "<h2>Assumptions</h2><ul>"
        + "".join(f"<li>{html.escape(a)}</li>" for a in assumptions(plan))
        + "</ul></body></html>"
    )
    return "\n".join(parts)


def _text_page(pdf: _Pages, title: str, lines: list[str], plt: ModuleType) -> None:
    fig = plt.figure(figsize=(8.27, 11.69))
    fig.text(0.07, 0.95, title, fontsize=15, weight="bold", va="top")
    y = 0.91
    for line in lines:
        bold = line.startswith("## ")
        fig.text(
            0.07,
            y,
            line[3:] if bold else line,
            fontsize=11 if bold else 8.5,
            va="top",
            weight="bold" if bold else "normal",
            family="DejaVu Sans",
            wrap=True,
        )
        y -= 0.028 if bold else 0.02
    hooks.poll()  # the page drawn, before it is rendered
    pdf.savefig(fig)
    plt.close(fig)


def render_pdf(plan: FlightPlan, options_table: OptionsTable, path: str | Path, map_png: bytes | None = None) -> None:
    plt = mpl_pyplot()
    from matplotlib.backends.backend_pdf import PdfPages

    with PdfPages(path, metadata={"Creator": "flightplan_gis", "Producer": None, "CreationDate": None}) as pdf:
        _summary_page(pdf, plt, plan, map_png)
        hooks.checkpoint("the report", counts=False)  # a page at a time
        _options_page(pdf, plt, plan, options_table)
        hooks.checkpoint("the report", counts=False)
        _text_page(pdf, "Camera, georeferencing and assumptions", _notes_lines(plan), plt)


def _summary_page(pdf: _Pages, plt: ModuleType, plan: FlightPlan, map_png: bytes | None) -> None:
    """Page 1: the summary and the map."""
    import matplotlib.image as mpimg

    fig = plt.figure(figsize=(8.27, 11.69))
    fig.text(0.07, 0.965, f"Survey plan: {plan.area.name}", fontsize=15, weight="bold", va="top")
    y = 0.93
    rows = _summary_rows(plan)
    gap = min(0.0165, (y - 0.625) / len(rows))  # every row above the map
    for label, _, value, unit, d in rows:
        fig.text(0.07, y, label, fontsize=9, va="top")
        fig.text(0.42, y, f"{_fmt(value, d)} {unit}".replace("&amp;", "&"), fontsize=9, va="top")
        y -= gap
    ax_img = fig.add_axes([0.05, 0.02, 0.9, 0.6])
    ax_img.imshow(mpimg.imread(io.BytesIO(map_png if map_png is not None else png_bytes(plan_map(plan))), format="png"))
    ax_img.axis("off")
    hooks.poll()  # the page drawn, before it is rendered
    pdf.savefig(fig)
    plt.close(fig)


def _options_page(pdf: _Pages, plt: ModuleType, plan: FlightPlan, options_table: OptionsTable) -> None:
    """Page 2: the options table, the plan's height marked, and the height plot."""
    import matplotlib.image as mpimg

    fig = plt.figure(figsize=(11.69, 8.27))
    fig.text(0.04, 0.95, "Options (WADE_flight2014)", fontsize=14, weight="bold", va="top")
    cols = list(COLUMNS)
    cells = [
        [(fmt.format(1.0 / r[k]) if k == "shutter_s" else fmt.format(r[k])) for k, _, _, fmt in cols]
        for r in options_table.rows
    ]
    ax = fig.add_axes([0.03, 0.52, 0.94, 0.38])
    ax.axis("off")
    tab = ax.table(
        cellText=cells, colLabels=[f"{h}\n{u}" if u else h for _, h, u, _ in cols], loc="upper center", cellLoc="right"
    )
    tab.auto_set_font_size(False)
    tab.set_fontsize(7.5)
    tab.scale(1, 1.5)
    for i, r in enumerate(options_table.rows, start=1):
        if abs(r["height_m"] - plan.height_m) < 1e-9:
            for j in range(len(cols)):
                tab[i, j].set_facecolor("#fff4c2")
    ax2 = fig.add_axes([0.08, 0.05, 0.84, 0.42])
    ax2.axis("off")
    ax2.imshow(mpimg.imread(io.BytesIO(png_bytes(height_plot(plan.setup, plan.height_m))), format="png"))
    hooks.poll()  # the page drawn, before it is rendered
    pdf.savefig(fig)
    plt.close(fig)


def _notes_lines(plan: FlightPlan) -> list[str]:
    """Page 3's text: camera settings, the georeferencing budget, the assumptions."""
    import textwrap

    def para(text: str, bullet: str = "") -> list[str]:
        out = textwrap.wrap(text, 105)
        return [bullet + out[0]] + ["   " + t for t in out[1:]] if bullet else out

    cam = camera_settings(plan)
    lines = ["## Camera settings"]
    lines += para(
        f"Shutter 1/{1 / cam['shutter_05px_s']:.0f} s or faster for 0.5 px blur, "
        f"1/{1 / cam['shutter_1px_s']:.0f} s for 1 px."
    )
    lines += para("Aperture, circle of confusion 1 px: " + aperture_text(cam, 1) + ".")
    lines += para("Aperture, circle of confusion 2 px: " + aperture_text(cam, 2) + ".")
    lines += para(ISO_ADVICE) + ["", "## Direct georeferencing budget (1 σ, m)"]
    for r in georef_rows(plan):
        lines += para(
            f"{r['class']}: horizontal {r['horizontal_m']:.3f}, vertical {r['vertical_m']:.3f} "
            f"(position {r['position_m']:.3f}, tilt {r['tilt_m']:.3f}, yaw {r['yaw_m']:.3f}, "
            f"sync {r['sync_m']:.3f})",
            "• ",
        )
    lines += ["", "## Assumptions"]
    for a in assumptions(plan):
        lines += para(a, "• ")
    return lines


def write_report(plan: FlightPlan, out_dir: str | Path) -> list[Path]:
    """Write NAME_report.html and NAME_report.pdf into ``out_dir`` (atomically)."""
    out = Path(out_dir)
    hooks.checkpoint("the report", counts=False)
    table = options_for(plan)
    hooks.checkpoint("the report", counts=False)
    figures = {"map": png_bytes(plan_map(plan))}
    hooks.checkpoint("the report", counts=False)
    figures["heights"] = png_bytes(height_plot(plan.setup, plan.height_m))
    finals = [out / f"{plan.area.name}_report.html", out / f"{plan.area.name}_report.pdf"]
    with staged(finals) as (t_html, t_pdf):
        hooks.checkpoint("the report", counts=False)
        t_html.write_text(render_html(plan, table, figures), encoding="utf-8")
        hooks.checkpoint("the report", counts=False)
        render_pdf(plan, table, t_pdf, map_png=figures["map"])
        hooks.checkpoint("the report", counts=False)
    return finals


def write_height_plot(setup: ImagingSetup, chosen_m: float, path: str | Path) -> Path:
    with staged([Path(path)]) as (tmp,):
        tmp.write_bytes(png_bytes(height_plot(setup, chosen_m)))
    return Path(path)
