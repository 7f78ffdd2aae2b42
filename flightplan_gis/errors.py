"""Errors a user can cause.

Every error the user can fix raises a :class:`FlightPlanError` subclass whose message
says what was wrong and how to fix it, in one line. The command line prints that line
and exits with code 2; the QGIS plugin reports it through the algorithm's feedback. A
message names the options by their fields (:mod:`.fields`): ``str()`` gives the command
line's words, :meth:`FlightPlanError.in_words` a dialog's.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .fields import Shell


class FlightPlanError(Exception):
    """Base class of every error caused by the user's input."""

    @property
    def message(self) -> str:
        """The message with its options as fields, for a caller that passes it on to be
        said in its shell's words."""
        return super().__str__()

    def in_words(self, shell: Shell) -> str:
        """The message with each option named as ``shell`` (:class:`.fields.Shell`) names it."""
        from .fields import render

        return render(self.message, shell)

    def __str__(self) -> str:
        from .fields import Shell

        return self.in_words(Shell.CLI)


class InputError(FlightPlanError, ValueError):
    """A setting or argument is out of range, malformed or contradictory."""


class CameraError(FlightPlanError):
    """Unknown camera, or a bad entry in a camera file."""


class AreaError(FlightPlanError):
    """The survey area cannot be read or is not a valid survey polygon."""


class TerrainError(FlightPlanError):
    """The DEM cannot be used for this plan."""


class ExportError(FlightPlanError):
    """An output cannot be written."""


class Cancelled(FlightPlanError):
    """The run was cancelled by its caller (the plugin's Cancel button, a progress hook)."""


class MissingExtra(FlightPlanError):
    """A part of flightplan_gis whose packages (one of its extras) are not installed."""


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module`` for ``what``, or say which extra of the package brings it."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(
            f"{what} needs {module}, which is not installed: pip install 'flightplan_gis[{extra}]'"
        ) from None
