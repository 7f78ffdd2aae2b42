"""Writing a FlightPlan out: one module a format, each a function ``write(plan, path)``.

``write_outputs`` writes the chosen formats into a folder, every file staged under a
temporary name and renamed into place only when all of them were written (a failed run
leaves the folder as it was). File names come from the area's name; a plan split into
flights writes one mission file a flight (``_f1``, ``_f2``...), each resuming where the
last stopped.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Collection, Iterable, Sequence
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from ..atomic import staged
from ..choices import Airframe, AltFrame, Format
from ..errors import ExportError, InputError

if TYPE_CHECKING:
    from ..hooks import Progress
    from ..plan import FlightPlan
    from .common import LayerOptions, MissionOptions

#: format -> (suffix, per flight?)
SUFFIX = {
    Format.KML: (".kml", False),
    Format.KMZ: (".kmz", False),
    Format.GPKG: (".gpkg", False),
    Format.CSV: ("_stations.csv", False),
    Format.QGC: (".plan", True),
    Format.WPL: (".waypoints", True),
    Format.LITCHI: ("_litchi.csv", True),
    Format.WPML: ("_wpml.kmz", True),
    Format.DJIFLY: ("_djifly.kmz", True),
}

FORMATS = Format.words()
#: ArduPilot's fence file, written beside the WPL missions where the plan has no-fly zones
FENCE_SUFFIX = "_fence.waypoints"
#: the ground control points' list, for a GNSS rover: written when the plan has them
GCPS_SUFFIX = "_gcps.csv"


def every_format(text: str) -> bool:
    """Whether a --format list asks for every format ("all" among its names)."""
    return "all" in (t.strip().lower() for t in text.split(","))


def parse_formats(text: str) -> list[Format]:
    """``kml,gpkg`` or ``all`` -> the list of formats; an unknown name is a user error."""
    from ..errors import InputError

    items = [t.strip().lower() for t in text.split(",") if t.strip()]
    if "all" in items:  # "all,kml" is all of them too
        bad = [t for t in items if t != "all" and t not in FORMATS]
        if bad:
            raise InputError(f"unknown format {', '.join(bad)}: choose from {','.join(FORMATS)} or all")
        return list(Format)
    bad = [t for t in items if t not in FORMATS]
    if bad or not items:
        raise InputError(f"unknown format {', '.join(bad) or '(none)'}: choose from {','.join(FORMATS)} or all")
    return [Format(t) for t in dict.fromkeys(items)]


#: Above this many stations the KML footprints are thinned by default.
KML_FOOTPRINTS_AUTO = 5000


def check_footprint_step(plan: FlightPlan | None, footprints: str) -> int:
    """0 = no footprints, else every Nth."""
    if footprints in ("none", "0"):
        return 0
    if footprints == "all":
        return 1
    if footprints == "auto":
        if plan is None:
            return 1
        return 1 if plan.images <= KML_FOOTPRINTS_AUTO else -(-plan.images // KML_FOOTPRINTS_AUTO)
    try:
        n = int(footprints)
    except ValueError:
        n = -1
    if n < 1:
        from ..errors import InputError

        raise InputError(f"⟦footprints⟧ must be all, none or a whole number N >= 1, got {footprints!r}")
    return n


def _kml() -> ModuleType:
    from . import kml

    return kml


def _gpkg() -> ModuleType:
    from . import gpkg

    return gpkg


def _mission_files(out: Path, name: str, formats: Iterable[Format | str]) -> list[Path]:
    """The per-flight mission files of area ``name`` in ``out`` in these formats, in any split
    (``_f2``, ``_p3`` or the unsplit name)."""
    import re

    if not out.is_dir():
        return []
    found = []
    for fmt in formats:
        suffix, per_flight = SUFFIX[Format(fmt)]
        if per_flight:
            pattern = re.compile(re.escape(name) + r"(_f\d+)?(_p\d+)?" + re.escape(suffix) + "$")
            found += [p for p in out.iterdir() if p.is_file() and pattern.fullmatch(p.name)]
    return sorted(found)


def _stale_mission_files(out: Path, name: str, formats: Iterable[Format | str], finals: Iterable[Path]) -> list[Path]:
    """Mission files of an earlier run of the same area in another split that this run does
    not write: left beside the new ones they would be flown by mistake."""
    keep = set(finals)
    return [p for p in _mission_files(out, name, formats) if p not in keep]


def other_plans_files(out_dir: str | os.PathLike[str], name: str, formats: Collection[Format | str]) -> list[Path]:
    """Mission files of this area's name in ``out_dir`` in formats this run did not write: an
    earlier plan's, which no longer match this one (a ``--format gpkg`` rerun beside an older
    five-flight ``.plan``). Not removed (they were not asked for), but named."""
    return _mission_files(Path(out_dir), name, [f for f in Format if f not in formats])


#: The formats only DJI's multirotors fly (a fixed wing's plan is written to the others).
MULTIROTOR_ONLY = (Format.LITCHI, Format.WPML, Format.DJIFLY)


def mission_formats(
    plan: FlightPlan, formats: Iterable[Format | str], drone: str | None = None, every: bool = False
) -> tuple[list[Format], list[str]]:
    """The formats this plan is written to, and a note for each one left out: the one rule of
    the command line and the QGIS plugin. ``every``: the formats were not chosen one by one
    (``--format all``, the plugin's defaults), so a format that cannot carry this plan (WPML
    for a camera DJI Pilot 2 does not fly, or one that fits several aircraft with no drone
    given) is left out with a note; chosen by name, it is an error when written."""
    from . import djifly, wpml

    written = [Format(f) for f in formats]
    notes = []
    if plan.settings.airframe == Airframe.FIXED_WING:
        dji = [f for f in written if f in MULTIROTOR_ONLY]
        if dji and not every:
            raise InputError(
                f"{', '.join(dji)} missions are flown by DJI's multirotors, not a fixed wing: write the qgc or wpl "
                "format (⟦airframe⟧ fixed-wing)"
            )
        for f in dji:
            written.remove(f)
            notes.append(f"no {f} mission written: DJI's apps fly multirotors, and this plan is a fixed wing's")
    if every and Format.WPML in written:
        why = wpml.unavailable(plan, drone)
        if why:
            written.remove(Format.WPML)
            notes.append(f"no DJI WPML mission written: {why}")
    if every and Format.DJIFLY in written:
        why = djifly.unavailable(plan)
        if why:
            written.remove(Format.DJIFLY)
            notes.append(f"no DJI Fly mission written: {why}")
    return written, notes


def write_outputs(
    plan: FlightPlan,
    out_dir: str | os.PathLike[str],
    formats: Sequence[Format | str],
    layers: LayerOptions | None = None,
    mission: MissionOptions | None = None,
    progress: Progress | None = None,
    cancelled: Callable[[], bool] | None = None,
) -> list[Path]:
    """``layers``: the GIS files' CRS, KML footprints and GeoPackage Z
    (:class:`LayerOptions`); ``mission``: the aircraft, altitude frame and take-off settings
    of the mission files (:class:`MissionOptions`); ``progress``/``cancelled``: the hooks of
    :mod:`flightplan_gis.hooks` (a cancelled run leaves no file)."""
    from .. import hooks
    from .common import LayerOptions, MissionOptions

    chosen = [Format(f) for f in formats]
    with hooks.running(progress, cancelled, total=len(chosen)):
        return _write_outputs(plan, Path(out_dir), chosen, layers or LayerOptions(), mission or MissionOptions())


def mission_warnings(plan: FlightPlan, formats: Collection[Format], mission: MissionOptions) -> list[str]:
    """What the written missions will fly otherwise than planned, said with the figures: a
    terrain frame ArduPilot holds above its own terrain grid (:func:`.common.terrain_frame_warning`)."""
    from .common import terrain_frame_warning

    ardupilot_terrain = mission.alt_frame == AltFrame.TERRAIN and (
        Format.WPL in formats or (Format.QGC in formats and mission.firmware == "ardupilot")
    )
    said = terrain_frame_warning(plan) if ardupilot_terrain else None
    return [said] if said else []


def check_inputs(plan: FlightPlan, formats: list[Format], layers: LayerOptions, mission: MissionOptions) -> None:
    """Every input error of these formats, and every target limit the plan breaks, before the
    first file is written."""
    from . import djifly, litchi, qgc, wpml
    from .common import ARDUPILOT_STYLE, check_frame, check_items, terrain_frame_flies_the_plan

    alt_frame = mission.alt_frame
    if Format.QGC in formats or Format.WPL in formats:
        check_frame(plan, alt_frame)
    if Format.WPL in formats:
        if alt_frame == AltFrame.TERRAIN:
            terrain_frame_flies_the_plan(plan, "WPL's frame 10")
        check_items(plan, "ardupilot", ARDUPILOT_STYLE)
    if Format.QGC in formats:
        qgc.frame_and_mode(plan, alt_frame, mission.firmware)
        if mission.qgc_survey:
            qgc.survey_fits(plan)
        check_items(plan, mission.firmware, qgc.style_of(mission.firmware))
    if Format.WPML in formats:
        wpml.aircraft(plan, mission.drone)
        wpml.check_limits(plan)
    if Format.LITCHI in formats:
        litchi.check_limits(plan)
    if Format.DJIFLY in formats:
        djifly.check(plan)
    if Format.GPKG in formats and layers.gpkg_frame is not None:
        check_frame(plan, layers.gpkg_frame, "gpkg_frame")


def _write_outputs(
    plan: FlightPlan, out: Path, formats: list[Format], layers: LayerOptions, mission: MissionOptions
) -> list[Path]:
    from . import djifly, fence, litchi, qgc, stations_csv, wpl, wpml  # simplekml, GDAL only when asked for

    if out.exists() and not out.is_dir():
        raise ExportError(f"⟦out⟧ {out} is a file, not a folder")
    check_inputs(plan, formats, layers, mission)
    name = plan.area.name
    step = check_footprint_step(plan, layers.footprints)
    jobs: list[
        tuple[Path, Format | str, tuple[int | None, int]]
    ] = []  # (final path, format or "fence", (flight, part))
    flights = [f.number for f in plan.flights]
    for chosen in formats:
        suffix, per_flight = SUFFIX[chosen]
        if per_flight:
            for n in flights:
                tag = f"_f{n}" if len(flights) > 1 else ""
                parts = {Format.LITCHI: litchi.parts, Format.DJIFLY: djifly.parts}.get(chosen, lambda p, f: 1)(plan, n)
                for k in range(parts):
                    ptag = f"_p{k + 1}" if parts > 1 else ""
                    jobs.append((out / f"{name}{tag}{ptag}{suffix}", chosen, (n, k)))
        else:
            jobs.append((out / f"{name}{suffix}", chosen, (None, 0)))
    if plan.ground_control is not None:  # the field crew's list, whatever the formats
        jobs.append((out / f"{name}{GCPS_SUFFIX}", "gcps", (None, 0)))
    fence_file = out / f"{name}{FENCE_SUFFIX}"
    fenced = Format.WPL in formats and fence.fenced(plan)
    if fenced:  # ArduPilot's own fence beside its mission
        jobs.append((fence_file, "fence", (None, 0)))
    writers: dict[Format | str, Callable[[Path, tuple[int | None, int]], None]] = {
        Format.KML: lambda p, f: _kml().write(plan, p, footprint_step=step),
        Format.KMZ: lambda p, f: _kml().write(plan, p, footprint_step=step, kmz=True),
        Format.GPKG: lambda p, f: _gpkg().write(plan, p, crs=layers.crs, alt_frame=layers.gpkg_frame),
        Format.CSV: lambda p, f: stations_csv.write(plan, p),
        Format.QGC: lambda p, f: qgc.write(plan, p, flight=f[0], mission=mission),
        Format.WPL: lambda p, f: wpl.write(plan, p, flight=f[0], mission=mission),
        Format.LITCHI: lambda p, f: litchi.write(plan, p, flight=f[0], part=f[1]),
        Format.WPML: lambda p, f: wpml.write(plan, p, flight=f[0], mission=mission),
        Format.DJIFLY: lambda p, f: djifly.write(plan, p, flight=f[0], part=f[1]),
        "fence": lambda p, f: fence.write_wpl(plan, p),
        "gcps": lambda p, f: stations_csv.write_gcps(plan, p),
    }
    finals = [j[0] for j in jobs]
    stale = _stale_mission_files(out, name, formats, finals)
    if Format.WPL in formats and not fenced and fence_file.is_file():  # an earlier plan's fence
        stale.append(fence_file)
    from .. import hooks

    with staged(finals, remove=stale) as temps:
        for tmp, (final, fmt, flight) in zip(temps, jobs):
            hooks.checkpoint(f"writing {final.name}")
            writers[fmt](tmp, flight)
    return finals
