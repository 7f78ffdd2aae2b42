"""Why a photo cannot serve the plan, and what a gap is put down to.

A photo's faults are a :class:`Fault` set (none: usable). A :class:`Gap` carries the faults
of the flagged photos that were to cover at least half of it; a gap with none is put down to
missing photos. The words (``too_high``, ``tilted``, ``blurred``, ``missing photos``) are
the ones the outputs have always written.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import shapely

#: the cause of a gap no flagged photo was to cover
MISSING = "missing photos"


class Fault(enum.Flag):
    """A photo's faults, any of them together."""

    TOO_HIGH = enum.auto()  # more than 10 % above the planned height over the ground
    TILTED = enum.auto()  # the optical axis more than 10 degrees off nadir
    BLURRED = enum.auto()  # the motion blur above 1.2 times the plan's

    @property
    def words(self) -> tuple[str, ...]:
        """Each fault's word (``too_high``), in this order."""
        return tuple((f.name or "").lower() for f in ONE_BY_ONE if f in self)

    def __str__(self) -> str:
        return ", ".join(self.words)


#: the faults one by one (a Flag's own iteration lists a set's members only from Python 3.11)
ONE_BY_ONE = (Fault.TOO_HIGH, Fault.TILTED, Fault.BLURRED)


def in_words(causes: Fault) -> str:
    """A gap's causes as the outputs write them (``Fault(0)``: missing photos)."""
    return str(causes) or MISSING


@dataclass(frozen=True)
class Gap:
    """Part of the area that does not keep the promise (UTM), and why."""

    polygon: shapely.Geometry
    causes: Fault  # none: missing photos
    #: each cause's share of the gap, the largest first (``Fault(0)``: no photo was to cover it)
    shares: tuple[tuple[Fault, float], ...] = ()

    @property
    def cause(self) -> str:
        """The causes in words: the faults, else missing photos."""
        return in_words(self.causes)

    @property
    def main_cause(self) -> str:
        """The cause of the largest share of the gap, in words."""
        return in_words(self.shares[0][0]) if self.shares else self.cause

    @property
    def area_m2(self) -> float:
        return float(self.polygon.area)

    def put_down_to(self, cause: Fault) -> bool:
        """Whether ``cause`` is among this gap's causes (``Fault(0)``: missing photos)."""
        return cause in self.causes if cause else not self.causes
