"""Errors a user can cause.

Every error the user can fix raises a :class:`FlightPlanError` subclass whose message
says what was wrong and how to fix it, in one line. The command line prints that line
and exits with code 2; the QGIS plugin reports it through the algorithm's feedback.
"""


class FlightPlanError(Exception):
    """Base class of every error caused by the user's input."""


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
