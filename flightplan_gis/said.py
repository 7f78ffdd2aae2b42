"""Warnings that carry what they are about.

A plan's warnings are sentences for the user, and stay ``str`` for every writer (the
summary, its JSON, the plugin's log); those the planner itself must tell apart (one stage
replaces another's) are :class:`Said`: the sentence with a :class:`Kind`, so the planner
filters them by kind, never by their words.
"""

from __future__ import annotations

from collections.abc import Iterable
from enum import StrEnum


class Kind(StrEnum):
    """What a warning is about."""

    #: the overlap promise not kept everywhere (on level footprints, or on the real ground)
    PROMISE_SHORT = "promise_short"
    #: the aircraft higher above some ground than the height warning allows
    HIGH_ABOVE = "high_above"
    #: follow mode slower than the survey speed where the ground is steep
    SLOW_STRETCHES = "slow_stretches"


class Said(str):
    """A warning's words (a ``str``), and its :class:`Kind`."""

    kind: Kind

    def __new__(cls, text: str, kind: Kind) -> Said:
        obj = super().__new__(cls, text)
        obj.kind = kind
        return obj

    def __reduce__(
        self,
    ) -> tuple[type[Said], tuple[str, Kind]]:  # pickled with its kind (the plugin's worker threads copy plans)
        return (Said, (str(self), self.kind))


def without(warnings: Iterable[str], *kinds: Kind) -> tuple[str, ...]:
    """The warnings but those of ``kinds``."""
    return tuple(w for w in warnings if getattr(w, "kind", None) not in kinds)
