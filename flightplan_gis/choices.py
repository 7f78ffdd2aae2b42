"""The plan's choices, each an enum of the words the shells show: the command line's
``choices`` and the plugin's lists are built from these, in this order (the plugin's lists
are kept by index in saved models, so a new word goes at the end)."""

from __future__ import annotations

from enum import Enum


class Choice(str, Enum):  # noqa: UP042 - not StrEnum: QGIS builds on Python 3.9 and 3.10 run this too
    """A choice whose value is the word a user types (and a str, so it compares as one)."""

    def __str__(self) -> str:
        return str(self.value)

    @classmethod
    def words(cls) -> tuple[str, ...]:
        return tuple(m.value for m in cls)


class LongSide(Choice):
    """Which way the sensor's long side lies to the strip; ``auto``: the faster of the two."""

    AUTO = "auto"
    ALONG = "along"
    ACROSS = "across"


class TerrainMode(Choice):
    """Over a DEM: one altitude a strip, or following the terrain along it."""

    STRIP = "strip"
    FOLLOW = "follow"


class Airframe(Choice):
    """How the aircraft flies in the wind (:mod:`flightplan_gis.wind`): a multirotor holds
    its ground speed and its camera on the track, a fixed wing its airspeed, crabbing."""

    MULTIROTOR = "multirotor"
    FIXED_WING = "fixed-wing"


class AltFrame(Choice):
    """The missions' altitude frame."""

    HOME = "home"
    AMSL = "amsl"
    TERRAIN = "terrain"


class Firmware(Choice):
    """The autopilot a QGroundControl plan is written for."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"


class Format(Choice):
    """The files a plan is written to."""

    KML = "kml"
    KMZ = "kmz"
    GPKG = "gpkg"
    CSV = "csv"
    QGC = "qgc"
    WPL = "wpl"
    LITCHI = "litchi"
    WPML = "wpml"
    DJIFLY = "djifly"


#: The sensor's two real orientations (without ``auto``).
SENSOR_SIDES = (LongSide.ALONG.value, LongSide.ACROSS.value)
