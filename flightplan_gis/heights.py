"""Each photo's height as the photo check takes it, the datum of every height it combines
known and said: DJI's RelativeAltitude (above the take-off point), its AbsoluteAltitude (above
the WGS84 ellipsoid), the EXIF GPS altitude (on the datum :attr:`.Photo.gps_alt_datum` names),
the take-off point's ground (``--home-alt``, or ``--home`` on the DEM) and the DEM's own
heights (:attr:`.Dem.datum`), brought together with EGM96 (:mod:`.geoid`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError

if TYPE_CHECKING:
    from .photos import Photo
    from .terrain import Dem

#: over a DEM, a take-off point the photos' AbsoluteAltitude puts more than this far below the
#: lowest ground under them, or above the highest, is no take-off on this DEM's datum
TAKEOFF_SLACK_M = 50.0


@dataclass(frozen=True)
class Heights:
    """Each camera's height as the check takes it: above the take-off point (level ground, no
    DEM) or its altitude in the DEM's heights; ``how`` says which heights and datums were
    combined, in a sentence for the summary."""

    above_home: np.ndarray | None
    altitude: np.ndarray | None
    how: str


def _to_datum(h: ArrayLike, datum: ArrayLike, target: str, lon: ArrayLike, lat: ArrayLike) -> np.ndarray:
    """Heights from their datum ("ellipsoid", "geoid"; one, or one each) to ``target``, with
    EGM96's undulation."""
    h, datum = np.asarray(h, dtype=float), np.asarray(datum)
    if not (datum != target).any():
        return h
    from .geoid import undulation

    n = undulation(lon, lat)
    return np.where(datum == target, h, h - n if target == "geoid" else h + n)


def _gps_heights(photos: Sequence[Photo], idx: np.ndarray, target: str) -> np.ndarray:
    """The EXIF GPS altitudes of ``photos[idx]`` on ``target``'s datum."""
    sel = [photos[i] for i in idx.tolist()]
    return _to_datum(
        [p.gps_alt_m for p in sel], [p.gps_alt_datum for p in sel], target, [p.lon for p in sel], [p.lat for p in sel]
    )


def _need_home(photo: Photo) -> InputError:
    return InputError(
        f"{Path(photo.path).name}: no height above the take-off point (no DJI RelativeAltitude) and no GPS "
        "altitude to place it by; give the take-off point's ground elevation (⟦home_alt_m⟧, or ⟦home_lonlat⟧ "
        "with ⟦dem⟧)"
    )


def photo_heights(
    photos: Sequence[Photo],
    dem: Dem | None = None,
    home_ground_m: float | None = None,
    x: np.ndarray | None = None,
    y: np.ndarray | None = None,
    epsg: int | None = None,
) -> Heights:
    """Each photo's height, the datum of every height combined known and said.

    DJI's RelativeAltitude (above the take-off point) comes first wherever the take-off
    point's ground is known (``home_ground_m``: on the DEM's datum; above sea level without
    a DEM). Over a DEM without it, the take-off lies at DJI's AbsoluteAltitude less the
    RelativeAltitude (their median over the photos), above the WGS84 ellipsoid, brought to
    the DEM's datum with EGM96; a take-off more than :data:`TAKEOFF_SLACK_M` from the
    ground under the photos (``x``, ``y`` in UTM ``epsg``) is refused, for DJI's aircraft
    without RTK write barometric altitudes of their own there. Photos with neither take the
    EXIF GPS altitude on its datum (:attr:`.Photo.gps_alt_datum`)."""
    n = len(photos)
    rel = np.array([np.nan if p.rel_alt_m is None else p.rel_alt_m for p in photos])
    gps = np.array([p.gps_alt_m is not None for p in photos])
    has_rel = ~np.isnan(rel)
    if dem is None:
        out = rel.copy()
        by_gps = np.flatnonzero(~has_rel)
        if by_gps.size:
            if home_ground_m is None or not gps[by_gps].all():
                raise _need_home(photos[int(by_gps[0] if home_ground_m is None else by_gps[~gps[by_gps]][0])])
            out[by_gps] = _gps_heights(photos, by_gps, "geoid") - home_ground_m
        parts = []
        if has_rel.any():
            parts.append(f"DJI's RelativeAltitude ({int(has_rel.sum())} of {n})")
        if by_gps.size:
            parts.append(
                f"the EXIF GPS altitude on EGM96's geoid less the take-off point's ground {home_ground_m:.1f} m "
                f"({by_gps.size} of {n})"
            )
        return Heights(out, None, f"above the take-off point by {' and '.join(parts)}; the ground taken as level there")
    target, name = dem.datum
    out = np.full(n, np.nan)
    parts = []
    if home_ground_m is not None and has_rel.any():
        out[has_rel] = home_ground_m + rel[has_rel]
        parts.append(
            f"RelativeAltitude above the take-off point's ground, {home_ground_m:.1f} m ({int(has_rel.sum())} of {n})"
        )
    else:
        both = has_rel & np.array([p.abs_alt_m is not None for p in photos])
        if both.any():
            placed = [photos[i] for i in np.flatnonzero(both).tolist()]
            off = np.array([p.abs_alt_m for p in placed], dtype=float) - rel[both]
            lon, lat = float(np.median([p.lon for p in placed])), float(np.median([p.lat for p in placed]))
            above_ellipsoid = float(np.median(off))
            takeoff = float(_to_datum(above_ellipsoid, "ellipsoid", target, lon, lat))
            _check_takeoff(takeoff, dem, x, y, epsg, name)
            out[both] = takeoff + rel[both]
            undulation = above_ellipsoid - takeoff
            shift = "" if target == "ellipsoid" else f", less EGM96's geoid undulation {undulation:+.1f} m"
            parts.append(
                f"RelativeAltitude above a take-off at {takeoff:.1f} m: DJI's AbsoluteAltitude less RelativeAltitude "
                f"(the median of {int(both.sum())}), above the WGS84 ellipsoid{shift} ({int(both.sum())} of {n})"
            )
    rest = np.flatnonzero(np.isnan(out))
    if rest.size:
        if not gps[rest].all():
            raise _need_home(photos[int(rest[~gps[rest]][0])])
        out[rest] = _gps_heights(photos, rest, target)
        datums = sorted({photos[i].gps_alt_datum for i in rest.tolist()})
        parts.append(f"the EXIF GPS altitude above the {' or '.join(datums)} ({rest.size} of {n})")
    return Heights(None, out, f"altitudes in the DEM's heights (above {name}) by {'; '.join(parts)}")


def _check_takeoff(
    takeoff: float, dem: Dem, x: np.ndarray | None, y: np.ndarray | None, epsg: int | None, name: str
) -> None:
    if x is None or epsg is None:
        return
    assert y is not None  # given with x
    ground = dem.sample(x, y, epsg)
    ground = ground[np.isfinite(ground)]
    if not ground.size:
        return
    lo, hi = float(ground.min()), float(ground.max())
    if lo - TAKEOFF_SLACK_M <= takeoff <= hi + TAKEOFF_SLACK_M:
        return
    raise InputError(
        f"the photos' AbsoluteAltitude puts the take-off at {takeoff:.1f} m above {name}, where the DEM's ground "
        f"under them lies from {lo:.1f} to {hi:.1f} m: those altitudes are not on a datum the check knows (DJI's "
        "aircraft without RTK write barometric ones); give the take-off point (⟦home_lonlat⟧) or its ground "
        "elevation (⟦home_alt_m⟧)"
    )
