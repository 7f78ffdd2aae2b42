"""The overlap promise counted: the one counter every count of it goes through.

The promise holds at a cell where, in every pass, the images of one strip that see it are at
least floor(1/(1-forward)) and the strips that see it at least floor(1/(1-side)). Each
front-end finds which images see which cell its own way and hands the counter one strip's
images at a time: the flat plan (:mod:`.planning.coverage`, footprints as rectangles on a
raster in the strips' frame), a corridor (:func:`.planning.bends.corridor_coverage`, each
footprint turned with its leg), the ground under a DEM
(:mod:`.planning.ground_promise`, (image, cell) pairs of the ground each camera frames or
sees) and the photos as taken (:mod:`.check.verdict`, their footprints cast through their
attitudes). The counter keeps the rule, the worst cell's figures, the gaps and the figures
a :class:`~.results.Coverage` holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry.base import BaseGeometry

from .raster import cells_to_polygons

Counts = npt.NDArray[np.integer]


def keeps(best: np.ndarray, distinct: np.ndarray, views: tuple[int, int]) -> npt.NDArray[np.bool_]:
    """Where the promise holds in one pass: ``best``, each cell's images of its best strip,
    at least ``views[0]``, and ``distinct``, the strips that see it, at least ``views[1]``."""
    return (best >= views[0]) & (distinct >= views[1])


class Measured(TypedDict):
    """The figures of a count, as :class:`~.results.Coverage` names them."""

    promised: float
    images_min: int
    strips_min: int
    seen_1: float
    seen_2: float
    cell_m: float
    cells: int
    gap_m2: float | None


@dataclass
class PromiseCount:
    """The promise counted on the cells ``inside`` (the area's; any shape of array: each
    front-end's raster), pass by pass: :meth:`strip` adds one strip's images, :meth:`end_pass`
    applies the rule to the pass just counted. ``views``: (images of one strip, strips)."""

    inside: npt.NDArray[np.bool_]
    views: tuple[int, int]
    holds: npt.NDArray[np.bool_] = field(init=False)
    total: npt.NDArray[np.int32] = field(init=False)  # every image that sees a cell, in any pass
    best: npt.NDArray[np.int32] = field(init=False)  # this pass's: the images of the best strip
    distinct: npt.NDArray[np.int32] = field(init=False)  # this pass's: the strips that see it
    worst_images: float = math.inf
    worst_strips: float = math.inf

    def __post_init__(self) -> None:
        self.holds = np.ones(self.inside.shape, dtype=bool)
        self.total = np.zeros(self.inside.shape, dtype=np.int32)
        self._new_pass()

    def _new_pass(self) -> None:
        self.best = np.zeros(self.inside.shape, dtype=np.int32)
        self.distinct = np.zeros(self.inside.shape, dtype=np.int32)

    @property
    def cells(self) -> int:
        return int(self.inside.sum())

    def strip(self, count: Counts, block: tuple[slice, ...] | slice | None = None) -> None:
        """One strip's images of this pass: ``count``, how many of them see each cell of
        ``block`` (a part of the raster; the whole raster by default)."""
        at = (slice(None),) * self.inside.ndim if block is None else block
        np.maximum(self.best[at], count, out=self.best[at])
        self.distinct[at] += count > 0
        self.total[at] += count

    def pairs(
        self, strip: np.ndarray, cell: np.ndarray
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64], npt.NDArray[np.int64]]:
        """This pass's images as (strip, flat cell index) pairs, one a pair of an image and a
        cell it sees, for a raster counted as one flat array: every strip at once. Returns
        the (strip, cell) keys counted (``strip * n + cell``, ``n`` the raster's cells), the images of each and
        its cell."""
        n = self.inside.size
        key = strip.astype(np.int64) * n + cell
        uniq, count = np.unique(key, return_counts=True)
        where = uniq % n
        np.maximum.at(self.best, where, count)
        self.distinct += np.bincount(where, minlength=n)
        self.total += np.bincount(cell, minlength=n)
        return uniq, count.astype(np.int64), where

    def end_pass(self) -> None:
        """The rule applied to the pass just counted, and the worst cell's figures kept."""
        self.holds &= keeps(self.best, self.distinct, self.views)
        if self.cells:
            self.worst_images = min(self.worst_images, int(self.best[self.inside].min()))
            self.worst_strips = min(self.worst_strips, int(self.distinct[self.inside].min()))
        else:
            self.worst_images = self.worst_strips = 0
        self._new_pass()

    @property
    def fails(self) -> npt.NDArray[np.bool_]:
        """The area's cells where the promise fails in some pass."""
        return self.inside & ~self.holds

    @property
    def promised(self) -> float:
        """The share of the area's cells that keep the promise in every pass."""
        return 1.0 - float(self.fails.sum()) / max(1, self.cells)

    def gaps(
        self, minx: float, miny: float, cell_m: float, area: BaseGeometry, shape: tuple[int, int] | None = None
    ) -> BaseGeometry | None:
        """Where the promise fails, as polygons clipped to ``area`` (None where it holds), on
        a raster of rows and columns (``shape``, where the cells are counted as one flat
        array) whose first cell's lower left corner is (``minx``, ``miny``), ``cell_m`` wide."""
        fails = self.fails if shape is None else self.fails.reshape(shape)
        if not fails.any():
            return None
        return shapely.intersection(cells_to_polygons(fails, minx, miny, cell_m), area)

    def measured(self, cell_m: float, gaps: BaseGeometry | None) -> Measured:
        """The figures of the count: the share that keeps the promise, the worst cell's images
        of one strip and strips, the shares in one image and in two, the cell size, the cells
        and the gaps' area."""
        cells = self.cells
        on = self.total[self.inside]
        return {
            "promised": round(self.promised, 6),
            "images_min": int(self.worst_images) if math.isfinite(self.worst_images) else 0,
            "strips_min": int(self.worst_strips) if math.isfinite(self.worst_strips) else 0,
            "seen_1": round(float((on >= 1).mean()), 6) if cells else 0.0,
            "seen_2": round(float((on >= 2).mean()), 6) if cells else 0.0,
            "cell_m": round(cell_m, 3),
            "cells": cells,
            "gap_m2": round(float(gaps.area), 1) if gaps is not None else None,
        }
