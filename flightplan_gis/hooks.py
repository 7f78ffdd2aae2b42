"""Progress and cancelling from inside the planner, for any shell.

A caller passes ``progress(stage, done, total)`` and ``cancelled() -> bool`` to
:func:`flightplan_gis.plan.plan_survey` or :func:`flightplan_gis.export.write_outputs`; the
stages call :func:`checkpoint`, which reports the stage and raises
:class:`~flightplan_gis.errors.Cancelled` (the one exception of a cancelled run) as soon as
``cancelled()`` says so. Outputs being written are staged, so a cancelled run leaves none.
``total`` is the work foreseen; it grows when a stage has to be repeated (another azimuth,
another fit to the ground), so ``done / total`` only approaches 1.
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
    """A stage begins: stop here if the run was cancelled, else report it."""
    run = _current.get()
    if run is None:
        return
    if run.cancelled is not None and run.cancelled():
        raise Cancelled(f"cancelled during {stage}; nothing was written")
    if counts:
        run.done += 1
        run.total = max(run.total, run.done + 1)
        if run.progress is not None:
            run.progress(stage, run.done, run.total)
