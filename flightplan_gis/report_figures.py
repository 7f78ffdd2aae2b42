"""The reports' figures, drawn with matplotlib (Agg) and kept as PNG bytes: the plan's map,
ground pixel size and accuracy against height (Wade 2014, figures 23 and 25), the comparison
chart."""

from __future__ import annotations

import io

import numpy as np


def mpl_pyplot():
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


def height_plot(setup, chosen_m: float, max_m: float | None = None):
    """Gp, planimetric and height accuracy against the flying height (thesis figs. 23, 25)."""
    plt = mpl_pyplot()
    top = max_m or max(160.0, 1.5 * chosen_m)
    h = np.linspace(5.0, top, 200)
    g = setup.at(h)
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


def plan_map(plan, max_footprints: int = 1500):
    """The plan on a map in UTM metres: area, holes, no-fly zones, flight path, stations,
    footprints (thinned), home."""
    plt = mpl_pyplot()
    import shapely

    fig, ax = plt.subplots(figsize=(7.0, 5.6), dpi=110)
    step = max(1, -(-plan.images // max_footprints))
    from matplotlib.collections import PolyCollection

    # every footprint in one collection: one artist, drawn once
    ax.add_collection(
        PolyCollection(
            plan.footprint_corners()[::step], facecolors="#2ca02c", alpha=0.04, edgecolors="#2ca02c", linewidths=0.2
        )
    )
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
    for fl in plan.flights:
        p = np.asarray(fl.path)
        ax.plot(p[:, 0], p[:, 1], lw=0.8, label=f"flight {fl.number}" if len(plan.flights) > 1 else "flight path")
    st = plan.stations
    ax.scatter(st.x, st.y, s=2 if plan.images > 2000 else 5, color="k", zorder=3, label="camera stations")
    ax.scatter([plan.home_xy[0]], [plan.home_xy[1]], marker="^", s=70, color="#d62728", zorder=4, label="home")
    ax.set_aspect("equal")
    ax.set_xlabel(f"Easting (m), EPSG:{plan.area.utm_epsg}")
    ax.set_ylabel("Northing (m)")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.tick_params(axis="x", labelrotation=30)
    note = f" (every {step}th footprint)" if step > 1 else ""
    ax.set_title(f"{plan.area.name}: {plan.images} images on {plan.strips} strips{note}")
    ax.autoscale_view()
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)  # "best" searches every artist
    fig.tight_layout()
    return fig


def compare_chart(rows):
    """Bar chart of flight time, height accuracy and pixel size for several setups
    (as the thesis's figures 26, 27 and 33)."""
    plt = mpl_pyplot()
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


def png_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    mpl_pyplot().close(fig)
    return buf.getvalue()
