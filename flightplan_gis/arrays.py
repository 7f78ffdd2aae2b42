"""Small array helpers the planner uses on its hot paths."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def unique_sorted(a: ArrayLike) -> np.ndarray:
    """The sorted distinct values of ``a`` (flattened), as ``np.unique(a)`` gives them for
    numbers without NaN.

    numpy's plain ``unique`` imports ``numpy.ma`` on its first call (to ask whether the array
    is masked), a sixth of a small plan's own CPU time; a sort does without it.
    """
    s = np.sort(np.ravel(a))
    if len(s) < 2:
        return s
    distinct: np.ndarray = s[np.concatenate([[True], s[1:] != s[:-1]])]
    return distinct
