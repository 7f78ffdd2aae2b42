"""The reports' figures, drawn with matplotlib (Agg) and kept as PNG bytes: the plan's map,
ground pixel size and accuracy against height (Wade 2014, figures 23 and 25), the comparison
chart."""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from . import hooks

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .imaging import ImagingSetup
    from .model import FlightPlan


def mpl_pyplot() -> ModuleType:
    """matplotlib.pyplot on the Agg backend, in the reports' style."""
    import warnings

    from .errors import require

    require("matplotlib", "report", "the survey report")

    import matplotlib

    # Debian's mpl_toolkits (pulled in by QGIS's packages) may sit beside this matplotlib;
    # the 3D axes it warns about are not used here
    warnings.filterwarnings("ignore", message="Unable to import Axes3D")

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 9, "axes.grid": True, "grid.alpha": 0.3, "svg.hashsalt": "flightplan"})
    return plt


def height_plot(setup: ImagingSetup, chosen_m: float, max_m: float | None = None) -> Figure:
    """Gp, planimetric and height accuracy against the flying height (thesis figs. 23, 25)."""
    plt = mpl_pyplot()
    top = max_m or max(160.0, 1.5 * chosen_m)
    h = np.linspace(5.0, top, 200)
    g = setup.at(h)
    fig: Figure
    ax: Axes
    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=110)
    ax.plot(h, g.gsd_m * 1000, label="Ground pixel size Gp")
    ax.plot(h, g.sigma_xy_m * 1000, label=f"Planimetric σ ({setup.pixel_error:g} px)")
    ax.plot(h, g.sigma_z_m * 1000, label="Height σ (neighbouring pair, eq. 13)")
    ax.plot(h, g.sigma_z_all_rays_m * 1000, "--", label=f"Height σ (all {setup.rays_along} rays)")
    ax.axvline(chosen_m, color="k", lw=0.8)
    ax.annotate(
        f"planned: {chosen_m:.0f} m", (chosen_m, ax.get_ylim()[1] * 0.05), xytext=(4, 0), textcoords="offset points"
    )
    ax.legend(loc="upper left", fontsize=8)
    ax.set_xlabel("Flying height above ground, Dtarget (m)")
    ax.set_ylabel("millimetres")
    ax.set_title(f"{setup.camera.name}, {setup.focal_mm:g} mm lens")
    fig.tight_layout()
    return fig


#: The map's drawing area in pixels (its axes in the 7 x 5.6 in figure at 110 dpi, about).
MAP_PX = (600, 470)
#: Smallest sizes on the map, in pixels, at which a reader still tells the things apart: a
#: station from the next, a footprint's outline, one flight line from the next.
STATION_PX, FOOTPRINT_PX, LINE_PX = 4.0, 8.0, 3.0
#: Flights listed one by one in the legend up to this many; beyond, numbered on the map,
#: the numbers at least LABEL_PX apart (some left out where they would overlap).
LEGEND_FLIGHTS = 8
LABEL_PX = 14.0


def map_scale(plan: FlightPlan) -> float:
    """Metres of the plan's extent per pixel of the map."""
    x0, y0, x1, y1 = plan.area.utm.bounds
    for fl in plan.flights:
        p = np.asarray(fl.path)
        x0, y0 = min(x0, p[:, 0].min()), min(y0, p[:, 1].min())
        x1, y1 = max(x1, p[:, 0].max()), max(y1, p[:, 1].max())
    scale: float = max((x1 - x0) / MAP_PX[0], (y1 - y0) / MAP_PX[1], 1e-9)
    return scale


def plan_map(plan: FlightPlan, max_footprints: int = 1500) -> Figure:
    """The plan on a map in UTM metres: area, holes, no-fly zones, flight path, stations,
    footprints (thinned), home; each drawn only where a reader can tell its parts apart at
    the map's scale (a 100 km² plan shows its flights, not 40,000 dots), and the title says
    what was left out."""
    plt = mpl_pyplot()
    import shapely

    hooks.poll()
    fig: Figure
    ax: Axes
    fig, ax = plt.subplots(figsize=(7.0, 5.6), dpi=110)
    g = plan.figures
    px = map_scale(plan)
    left_out = []
    step = max(1, -(-plan.images // max_footprints))
    if min(g.footprint_along_m, g.footprint_across_m) / px >= FOOTPRINT_PX:
        from matplotlib.collections import PolyCollection

        # every footprint in one collection: one artist, drawn once
        corners = plan.footprint_corners()[::step]
        ax.add_collection(
            PolyCollection(
                # matplotlib's stub asks for a Sequence; its set_verts takes an (n, 4, 2) array whole
                corners,  # type: ignore[arg-type]
                facecolors="#2ca02c",
                alpha=0.04,
                edgecolors="#2ca02c",
                linewidths=0.2,
            )
        )
    else:
        left_out.append("footprints")
        step = 1
    for k, poly in enumerate(shapely.get_parts(plan.area.utm)):
        x, y = poly.exterior.xy
        ax.plot(x, y, color="#d4a000", lw=2, label="survey area" if k == 0 else None)
        for ring in poly.interiors:
            hx, hy = ring.xy
            ax.fill(hx, hy, facecolor="white", edgecolor="#d4a000", lw=1.2, hatch="//")
    nf = plan.settings.no_fly
    if nf is not None and not nf.is_empty:
        for poly in shapely.get_parts(nf):
            x, y = poly.exterior.xy
            ax.fill(x, y, facecolor="#d62728", alpha=0.25, edgecolor="#d62728", lw=1.5)
    hooks.poll()
    _flights(ax, plan, px, bool(g.line_spacing_m / px >= LINE_PX), left_out)
    hooks.poll()
    if g.base_m / px >= STATION_PX:
        st = plan.stations
        ax.scatter(st.x, st.y, s=2 if plan.images > 2000 else 5, color="k", zorder=3, label="camera stations")
    else:
        left_out.append("stations")
    ax.scatter([plan.home_xy[0]], [plan.home_xy[1]], marker="^", s=70, color="#d62728", zorder=4, label="home")
    _ground_control(ax, plan)
    _wind_arrow(ax, plan)
    ax.set_aspect("equal")
    ax.set_xlabel(f"Easting (m), EPSG:{plan.area.utm_epsg}")
    ax.set_ylabel("Northing (m)")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.tick_params(axis="x", labelrotation=30)
    note = f" (every {step}th footprint)" if step > 1 else ""
    ax.set_title(f"{plan.area.name}: {plan.images:,} images on {plan.strips} strips{note}", fontsize=10)
    if left_out:
        ax.text(
            0.01, 0.01, f"1 px ≈ {px:.0f} m: {' and '.join(left_out)} too dense to draw (see the GeoPackage)",
            transform=ax.transAxes, fontsize=7, color="#444444", va="bottom",
        )  # fmt: skip
    ax.autoscale_view()
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)  # "best" searches every artist
    hooks.poll()
    fig.tight_layout()
    return fig


def _ground_control(ax: Axes, plan: FlightPlan) -> None:
    """The ground control points (red) and checkpoints (blue), each labelled with its id."""
    gc = plan.ground_control
    if gc is None:
        return
    for pts, colour, marker, label in (
        (gc.control, "#d62728", "X", "control points"),
        (gc.checks, "#1f4e9c", "P", "checkpoints"),
    ):
        if not pts:
            continue
        ax.scatter([p.x for p in pts], [p.y for p in pts], marker=marker, s=60, color=colour, zorder=6, label=label)
        for p in pts:
            ax.annotate(p.id, (p.x, p.y), xytext=(4, 4), textcoords="offset points", fontsize=6, color=colour, zorder=6)


def _wind_arrow(ax: Axes, plan: FlightPlan) -> None:
    """In the wind, an arrow in the map's lower left corner pointing where the air goes (on
    the grid: true direction less the meridian convergence), labelled as a report gives it."""
    kin = plan.kinematics
    if kin is None:
        return
    a = np.radians(kin.wind.to_deg - plan.area.convergence_deg)
    dx, dy = 0.07 * np.sin(a), 0.07 * np.cos(a)
    cx, cy = 0.15, 0.2
    ax.annotate(
        "",
        xy=(cx + dx, cy + dy),
        xytext=(cx - dx, cy - dy),
        xycoords="axes fraction",
        arrowprops={"arrowstyle": "-|>", "color": "#1f4e9c", "lw": 2},
    )
    ax.text(
        cx, cy - 0.1, f"wind {kin.wind}", transform=ax.transAxes, fontsize=7, color="#1f4e9c", ha="center", va="top"
    )


def _flights(ax: Axes, plan: FlightPlan, px: float, lines_apart: bool, left_out: list[str]) -> None:
    """Each flight's path; where its lines merge at this scale, the ground it covers as one
    shape (its path's outline) instead; beyond LEGEND_FLIGHTS flights, numbered on the map."""
    import shapely

    many = len(plan.flights) > LEGEND_FLIGHTS
    st = plan.stations
    labelled: list[np.ndarray] = []
    for k, fl in enumerate(plan.flights):
        p = np.asarray(fl.path)
        label: str | None
        if len(plan.flights) == 1:
            label = "flight path"
        elif many:
            label = f"flights 1-{len(plan.flights)} (numbered)" if k == 0 else None
        else:
            label = f"flight {fl.number}"
        color = f"C{k % 10}"
        mine = st.flight == fl.number
        xy = np.column_stack([st.x[mine], st.y[mine]]) if mine.any() else p[:, :2]
        hull = shapely.MultiPoint(xy).convex_hull if len(xy) > 2 else None
        if lines_apart or hull is None or hull.geom_type != "Polygon":
            ax.plot(p[:, 0], p[:, 1], lw=0.8, color=color, label=label)
        else:  # the ground its photos cover, not its transits from home
            hx, hy = hull.exterior.xy
            ax.fill(hx, hy, facecolor=color, alpha=0.45, edgecolor="white", lw=0.6, label=label)
        c = xy.mean(axis=0)
        if many and all(np.hypot(*(c - q)) > LABEL_PX * px for q in labelled):  # labels that do not collide
            labelled.append(c)
            ax.text(c[0], c[1], str(fl.number), fontsize=6, ha="center", va="center", zorder=5)
    if not lines_apart:
        left_out.append("flight lines")


def compare_chart(rows: Sequence[Mapping[str, object]]) -> Figure:
    """Bar chart of flight time, height accuracy and pixel size for several setups
    (as the thesis's figures 26, 27 and 33)."""
    plt = mpl_pyplot()
    fig: Figure
    fig, axes = plt.subplots(1, 3, figsize=(9.0, 3.4), dpi=110)
    labels = [r["setup"] for r in rows]
    for ax, key, title in zip(
        axes,
        ("flight_time_min", "sigma_z_mm", "gsd_mm"),
        ("Flight time (min)", "Height σ (mm)", "Ground pixel size (mm)"),
    ):
        ax.bar(
            range(len(rows)),
            [r[key] for r in rows],
            color=["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2"][: len(rows)],
        )
        ax.set_xticks(range(len(rows)), labels, rotation=20, ha="right", fontsize=7)
        ax.set_title(title)
    fig.tight_layout()
    return fig


def png_bytes(fig: Figure) -> bytes:
    buf = io.BytesIO()
    hooks.poll()  # the figure drawn, before it is rendered
    fig.savefig(buf, format="png", metadata={"Software": None})
    mpl_pyplot().close(fig)
    return buf.getvalue()
