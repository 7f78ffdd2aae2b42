"""The line ends slid in off the lattice (:func:`.dense_ends.slides`), checked exactly: where a
slide loses the promise at a point that kept it, counted as the run ends are counted."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from shapely.geometry.base import BaseGeometry

from . import layout as lay
from .dense_ends import End
from .run_ends import lost_cells
from .sequence import station_places


def sliding_losses(
    drawn: list[lay.Pass],
    slid: list[lay.Pass],
    slide: Mapping[End, float],
    pr: lay.Promise,
    area: BaseGeometry,
    margin: bool = True,
) -> set[End] | None:
    """The ends of ``slide`` by which some point of ``area`` that keeps the promise with the
    ends ``drawn`` loses it with them ``slid`` in, counted exactly
    (:func:`.run_ends.lost_cells`, a pass at a time; with ``margin`` also the room to spare):
    a stretch moved off the lattice puts its footprints' edges anywhere, and a sliver between
    two edges may lie between the raster's cells. The same stations in the same order, some
    moved: an end is by a lost point where the point lies within a footprint of its line's
    moved stations. Every end where a loss lies by none; None where it cannot be counted."""
    out: set[End] = set()
    for pi, (before, after) in enumerate(zip(drawn, slid)):
        mine = [k for k in slide if k[0] == pi]
        if not mine:
            continue
        st_b, st_a = station_places(before), station_places(after)
        lost = lost_cells(before, st_b, st_a, pr, area, margin)
        if lost is None:
            return None
        if not len(lost):
            continue
        moved = np.abs(st_a[0] - st_b[0]) > 1e-9  # the same stations in the same order, some moved
        found = False
        for key in mine:
            sg = after.segments[key[1]]
            here = moved & (np.abs(st_a[1] - sg.v) < 1e-9)
            if not here.any():
                continue
            u0, u1 = float(st_a[0][here].min()) - pr.along, float(st_a[0][here].max()) + pr.along
            near = (lost[:, 0] >= u0) & (lost[:, 0] <= u1) & (np.abs(lost[:, 1] - sg.v) <= pr.across)
            if near.any():
                out.add(key)
                found = True
        if not found:
            out.update(mine)
    return out
