"""Progress and cancelling from inside the planner, for any shell.

A caller passes ``progress(stage, done, total)`` and ``cancelled() -> bool`` to
:func:`flightplan_gis.plan.plan_survey` or :func:`flightplan_gis.export.write_outputs`; the
stages call :func:`checkpoint`, which reports the stage and raises
:class:`~flightplan_gis.errors.Cancelled` (the one exception of a cancelled run) as soon as
``cancelled()`` says so. Outputs being written are staged, so a cancelled run leaves none.
``total`` is the work foreseen; it grows when a stage has to be repeated (another azimuth,
another fit to the ground), so ``done / total`` only approaches 1.

A long stage also polls inside its loops (``checkpoint(stage, counts=False)``, or
:func:`poll` in the stage the last checkpoint named), so that a cancel stops it within a
fraction of a second, not when it ends; a poll reports nothing.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass

from .errors import Cancelled

Progress = Callable[[str, int, int], None]


@dataclass
class _Run:
    progress: Progress | None
    cancelled: Callable[[], bool] | None
    done: int = 0
    total: int = 1
    stage: str = "the run"
    #: the stage that runs the ones polling now (the missions as flown run the photo check)
    outer: str | None = None

    def stopped(self, stage: str) -> Cancelled:
        within = f" ({self.outer})" if self.outer is not None and self.outer != stage else ""
        return Cancelled(f"cancelled during {stage}{within}; nothing was written")


_current: ContextVar[_Run | None] = ContextVar("flightplan_run", default=None)


@contextmanager
def running(
    progress: Progress | None = None, cancelled: Callable[[], bool] | None = None, total: int = 1
) -> Iterator[None]:
    """The hooks for the calls inside; an enclosing run's hooks are kept (its count goes on)."""
    outer = _current.get()
    if outer is not None or (progress is None and cancelled is None):
        if outer is not None:
            outer.total += total
        yield
        return
    token = _current.set(_Run(progress, cancelled, 0, max(1, total)))
    try:
        yield
    finally:
        _current.reset(token)


def checkpoint(stage: str, counts: bool = True) -> None:
    """A stage begins (``counts``), or goes on: stop here if the run was cancelled, else
    report it (a stage that begins)."""
    run = _current.get()
    if run is None:
        return
    run.stage = stage
    if run.cancelled is not None and run.cancelled():
        raise run.stopped(stage)
    if counts:
        run.done += 1
        run.total = max(run.total, run.done + 1)
        if run.progress is not None:
            run.progress(stage, run.done, run.total)


def poll() -> None:
    """Stop here if the run was cancelled, in the stage the last checkpoint named (a loop of a
    writer or a reader that does not know which file or stage it serves)."""
    run = _current.get()
    if run is not None and run.cancelled is not None and run.cancelled():
        raise run.stopped(run.stage)


@contextmanager
def part_of(stage: str) -> Iterator[None]:
    """The calls inside are part of ``stage``: a cancel in them names both (the photo check's
    own polls, run by the missions as flown, say so); an enclosing one is kept."""
    run = _current.get()
    if run is None or run.outer is not None:
        yield
        return
    run.outer = stage
    try:
        yield
    finally:
        run.outer = None


def stage() -> str | None:
    """The stage the running run's last checkpoint named (None outside a run): what a
    ``cancelled`` or ``progress`` hook is called from."""
    run = _current.get()
    return None if run is None else run.stage
