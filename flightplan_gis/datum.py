"""From a file's CRS to WGS 84: the transformation PROJ would choose for the file's place,
the grids it needs, and what is said when only a lesser one is at hand.

PROJ knows several transformations between most datums and WGS 84, ranked by accuracy
over an area of use; the best ones often need a grid (``us_noaa_conus.tif`` for NAD27,
OSTN15 for OSGB36). pyproj looks for grids in its data directory, in the system's PROJ
data folders (``SYSTEM_PROJ_DIRS``, added here) and in PROJ's user directory
(:func:`pyproj.datadir.get_user_data_dir`, where ``pyproj sync --file NAME`` puts them);
it downloads them from cdn.proj.org only when the network is enabled (``PROJ_NETWORK=ON``;
off by default). A transformation without its grid is skipped for the next best, and said
so with both accuracies; where only PROJ's *ballpark* offset is left (no datum shift at
all: tens to hundreds of metres for an old local datum), the file is refused.
"""

from __future__ import annotations

import functools
import os
import warnings

from pyproj import CRS, Transformer
from pyproj.datadir import get_user_data_dir  # type: ignore[attr-defined, unused-ignore]  # re-exported, no __all__
from pyproj.transformer import AreaOfInterest, TransformerGroup

from .errors import AreaError

_WGS84 = CRS.from_epsg(4326)

#: A transformation at least this accurate (metres, PROJ's figure) goes without a note.
QUIET_ACCURACY_M = 1.0

#: Datums whose ballpark offset to WGS 84 is not a datum shift left out: WGS 84's own
#: realisations and the ITRF they follow (decimetres apart).
_WGS84_LIKE = ("World Geodetic System 1984", "International Terrestrial Reference Frame")


def _label(crs: CRS) -> str:
    code = crs.to_epsg(min_confidence=90)
    return f"{crs.name} (EPSG:{code})" if code else crs.name


def _datum_name(crs: CRS) -> str:
    g = crs.geodetic_crs
    datum = g.datum if g is not None else None
    return datum.name if datum is not None else ""


def _steps(description: str) -> str:
    """The datum steps of a PROJ operation's description (no axis swaps, no projection)."""
    parts = [p.strip() for p in description.split(" + ")]
    keep = [p for p in parts if " to " in p and not p.startswith("axis order") and not p.startswith("Inverse of ")]
    return " + ".join(keep) or description


def _get(grids: list[str]) -> str:
    """How to install ``grids`` where pyproj looks for them."""
    how = f"it with `pyproj sync --file {grids[0]}`" if len(grids) == 1 else "each with `pyproj sync --file NAME`"
    return f"get {how} (into {get_user_data_dir()}) or let PROJ fetch grids with PROJ_NETWORK=ON"


def _accuracy(m: float) -> str:
    return f"about {m:g} m" if m is not None and m >= 0 else "an unknown accuracy"


#: The operating system's PROJ data folders, whose grids pyproj also searches (Debian's
#: proj-data ships a few: BETA2007.gsb for DHDN, ntf_r93.gsb for NTF, nzgd2kgrid0005.gsb).
SYSTEM_PROJ_DIRS = ("/usr/share/proj", "/usr/local/share/proj")


@functools.lru_cache(maxsize=1)
def _with_system_grids() -> None:
    """Add the system's PROJ data folders to pyproj's search path, once (after its own, so
    pyproj's proj.db still rules)."""
    from pyproj.datadir import append_data_dir, get_data_dir

    have = get_data_dir().split(os.pathsep)
    for d in SYSTEM_PROJ_DIRS:
        if os.path.isdir(d) and d not in have:
            append_data_dir(d)


def to_wgs84(
    crs: CRS, bounds: tuple[float, float, float, float] | None, where: str
) -> tuple[Transformer | None, tuple[str, ...]]:
    """The transformer (``always_xy``) that takes ``crs`` to WGS 84 lon/lat over ``bounds``
    (lon/lat, roughly), and the notes it calls for; ``(None, ())`` when ``crs`` is WGS 84.

    Refused (:class:`AreaError`) when PROJ has only its ballpark offset for a datum that is
    not WGS 84's, naming the grid that would do better where there is one."""
    if crs.equals(_WGS84, ignore_axis_order=True):
        return None, ()
    _with_system_grids()
    geodetic = crs.geodetic_crs
    if geodetic is not None and geodetic.equals(_WGS84, ignore_axis_order=True):
        return Transformer.from_crs(crs, _WGS84, always_xy=True), ()  # a projection of WGS 84 itself
    aoi = None
    if bounds is not None and all(map(_finite, bounds)):
        w, s, e, n = bounds
        w, e = max(-180.0, min(w, e)), min(180.0, max(w, e))
        s, n = max(-90.0, min(s, n)), min(90.0, max(s, n))
        if w < e and s < n:
            aoi = AreaOfInterest(w, s, e, n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "Best transformation is not available": said below, in our words
        group = TransformerGroup(crs, _WGS84, always_xy=True, area_of_interest=aoi)
    label = _label(crs)
    missing = group.unavailable_operations[0] if not group.best_available and group.unavailable_operations else None
    grids = [g.short_name for g in (missing.grids if missing is not None else []) if not g.available]
    if not group.transformers:
        need = f": it needs the grid {', '.join(grids)}: {_get(grids)}" if grids else ""
        raise AreaError(f"{where}: PROJ has no transformation from {label} to WGS 84{need}")
    chosen = group.transformers[0]
    datum = _datum_name(crs)
    if "ballpark" in chosen.description.lower():
        if any(datum.startswith(w) for w in _WGS84_LIKE):
            return chosen, ()
        if datum.startswith("Unknown based on") and any(e in datum for e in ("WGS 84", "GRS 1980")):
            return chosen, (
                f"{where}: its CRS names no datum, only the {datum.removeprefix('Unknown based on ')}; "
                "taken as WGS 84 (a metre or two off if it was ETRS89, NAD83 or GDA)",
            )
        if grids:
            fix = f"the grid {', '.join(grids)} gives one: {_get(grids)}"
        else:
            fix = "reproject the file to WGS 84 (EPSG:4326) with a datum transformation you trust"
        raise AreaError(
            f"{where}: PROJ knows no datum shift from {label} to WGS 84 here, only a ballpark offset "
            f"(tens of metres or more off); {fix}"
        )
    if missing is not None and grids:
        return chosen, (
            f"{where}: {label} taken to WGS 84 to {_accuracy(chosen.accuracy)} ({_steps(chosen.description)}); "
            f"the grid {', '.join(grids)} would give {_accuracy(missing.accuracy)}: {_get(grids)}",
        )
    if not 0 <= chosen.accuracy <= QUIET_ACCURACY_M:
        return chosen, (
            f"{where}: {label} taken to WGS 84 to {_accuracy(chosen.accuracy)} ({_steps(chosen.description)})",
        )
    return chosen, ()


def _finite(v: float) -> bool:
    return v == v and abs(v) != float("inf")
