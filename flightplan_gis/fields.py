"""Every option a user sets, defined once: its name, range, unit, default, help, and the
words each shell calls it by.

The command line builds its arguments from these fields and the QGIS plugin its dialog's
parameters, and the library checks its settings against the same ranges. The library's
messages name an option by its field, written ``⟦name⟧``: the command line renders it as its
flag (``--height``), the dialog as its label (``'Flying height'``), so neither shell
rewrites the other's words.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import Enum


class Shell(str, Enum):  # noqa: UP042 - not StrEnum: the plugin may run on older Pythons
    """Who shows a message: the command line (flags) or a dialog (labels)."""

    CLI = "cli"
    DIALOG = "dialog"


@dataclass(frozen=True)
class Field:
    """One option. ``low``/``high`` and ``default`` are in the unit a user types (% for an
    overlap, cm for a ground pixel size); ``scale`` turns that into the library's value."""

    name: str
    flag: str  # the command line's option
    label: str  # what a dialog calls it
    param: str | None = None  # the QGIS parameter's name
    unit: str = ""
    low: float | None = None
    high: float | None = None
    default: float | None = None
    scale: float = 1.0
    help: str = ""

    @property
    def kind(self) -> str:
        """How a one-line error names the value: ``top survey speed (m/s)``."""
        return f"{self.label[0].lower()}{self.label[1:]}" + (f" ({self.unit})" if self.unit else "")

    @property
    def decimals(self) -> int:
        """The decimals a dialog shows the value with: whole percents and counts, tenths of a
        metre, a second or a degree, hundredths of a m/s, a cm or a mm."""
        return _DECIMALS.get(self.unit, 2)

    @property
    def dialog_label(self) -> str:
        return f"{self.label} ({self.unit})" if self.unit else self.label

    def value(self, typed: float | None) -> float | None:
        """The library's value of what a user typed (None stays None)."""
        return None if typed is None else typed * self.scale


#: The options, by the library's name for each.
FIELDS: dict[str, Field] = {
    f.name: f
    for f in (
        # the camera and the overlaps
        Field("camera", "--camera", "Camera", "CAMERA"),
        Field(
            "focal_mm",
            "--focal",
            "Focal length",
            "FOCAL_MM",
            "mm",
            1.0,
            2000.0,
            help="the lens's focal length (optional for a fixed-lens camera)",
        ),
        Field(
            "forward",
            "--forward",
            "Forward overlap",
            "FORWARD_OVERLAP",
            "%",
            0.0,
            95.0,
            80.0,
            0.01,
            help="overlap of consecutive photos along a strip; 80 % puts every point in 5 photos of a strip",
        ),
        Field(
            "side",
            "--side",
            "Side overlap",
            "SIDE_OVERLAP",
            "%",
            0.0,
            95.0,
            60.0,
            0.01,
            help="overlap of neighbouring strips; 60 % puts every point in 2 strips",
        ),
        Field(
            "epoch_s",
            "--epoch",
            "Trigger interval",
            "EPOCH_S",
            "s",
            0.1,
            3600.0,
            help="the time between two photos; it sets the top speed (default 2 s, or the camera's shortest "
            "interval where it is longer)",
        ),
        Field("long_side", "--long-side", "Sensor side along the strip", "LONG_SIDE"),
        Field(
            "pixel_error", "--pixel-error", "Pixel error", None, "px", 0.01, 10.0, 0.5, help="image measurement sigma"
        ),
        Field("cameras", "--cameras", "Your own camera file", "CAMERAS_FILE"),
        # how high
        Field(
            "height_m", "--height", "Flying height", "HEIGHT_M", "m", 1.0, 1500.0, help="flying height above the ground"
        ),
        Field(
            "gsd_m",
            "--gsd",
            "Ground pixel size",
            "GSD_CM",
            "cm",
            0.01,
            100.0,
            None,
            0.01,
            help="the ground pixel size to reach; the height follows from it",
        ),
        # the flight
        Field(
            "azimuth_deg",
            "--azimuth",
            "Strip azimuth",
            "AZIMUTH",
            "deg",
            -360.0,
            360.0,
            help="the strips' direction from true north (default: the fastest)",
        ),
        Field("crosshatch", "--crosshatch", "Crosshatch", "CROSSHATCH"),
        Field(
            "max_speed_ms",
            "--max-speed",
            "Top survey speed",
            "MAX_SPEED_MS",
            "m/s",
            0.5,
            40.0,
            15.0,
            help="the aircraft's top survey speed",
        ),
        Field(
            "min_speed_ms",
            "--min-speed",
            "Slowest survey speed",
            "MIN_SPEED_MS",
            "m/s",
            0.5,
            40.0,
            0.5,
            help="the slowest the aircraft holds on a survey line (a fixed wing's, above its stall); a plan "
            "that needs a slower one is refused",
        ),
        Field(
            "turn_s",
            "--turn-time",
            "Time lost in each turn",
            "TURN_TIME_S",
            "s",
            0.0,
            600.0,
            6.0,
            help="time lost in each turn (decelerate, turn, accelerate)",
        ),
        Field(
            "turnaround_m",
            "--turnaround",
            "Turnaround run",
            "TURNAROUND_M",
            "m",
            0.0,
            1000.0,
            0.0,
            help="straight run before and after every strip, e.g. for a fixed wing",
        ),
        Field(
            "position_error_m",
            "--position-error",
            "Position error",
            "POSITION_ERROR_M",
            "m",
            0.0,
            50.0,
            help="how far from its station the aircraft may take each photo; the promise is kept with it "
            "(default: the aircraft's, 0.1 m for an RTK aircraft, else 1.5 m for a standalone GNSS)",
        ),
        Field(
            "wind",
            "--wind",
            "Wind",
            "WIND",
            help="the day's wind: SPEED@FROM, m/s and the direction it blows from (8@270, 8@W)",
        ),
        Field(
            "airframe",
            "--airframe",
            "Airframe",
            "AIRFRAME",
            help="a multirotor holds its ground speed and its camera on the track; a fixed wing holds its airspeed "
            "and crabs",
        ),
        Field(
            "max_wind_ms",
            "--max-wind",
            "Aircraft's wind limit",
            "MAX_WIND_MS",
            "m/s",
            0.5,
            40.0,
            help="the strongest wind the aircraft is rated to fly in; a plan in a stronger wind is refused "
            "(default: the aircraft's rated wind resistance)",
        ),
        Field(
            "max_airspeed_ms",
            "--max-airspeed",
            "Top airspeed",
            "MAX_AIRSPEED_MS",
            "m/s",
            0.5,
            60.0,
            help="the fastest the aircraft flies through the air, into a head wind (default: the top survey speed)",
        ),
        Field("home_lonlat", "--home", "Take-off point", "HOME"),
        Field(
            "endurance_min",
            "--endurance-min",
            "Battery endurance",
            "ENDURANCE_MIN",
            "min",
            1.0,
            600.0,
            help="battery endurance: the plan is split into flights that each fit one battery (default: the "
            "rated flight time of the aircraft a built-in camera flies on)",
        ),
        Field(
            "reserve",
            "--reserve",
            "Battery reserve",
            "RESERVE_PCT",
            "%",
            0.0,
            90.0,
            20.0,
            0.01,
            help="the share of the battery kept in reserve",
        ),
        Field(
            "outside_weight",
            "--outside-weight",
            "Weight of the path outside",
            "OUTSIDE_WEIGHT",
            "",
            0.0,
            100.0,
            1.0,
            help="how much more a metre flown outside the area's outline costs than one inside, when the strips' "
            "direction and the sensor's side are chosen (0: by flight time alone)",
        ),
        Field("no_fly", "--no-fly", "No-fly zones", "NO_FLY"),
        Field(
            "stay_inside",
            "--stay-inside",
            "Stay inside the area",
            "STAY_INSIDE",
            help="keep the flight path inside the area's outline (its holes may be flown over; give them as --no-fly "
            "if not): no station outside, the promise kept only where stations inside reach, and said where not",
        ),
        Field(
            "dense_ends",
            "--dense-ends",
            "Dense line ends",
            "DENSE_ENDS",
            help="draw each flight line's last stations in towards the area's edge, spaced closer (flown slower "
            "there), where the promise still holds: the same images, less flown outside the area (on by default "
            "over flat ground, and off with --qgc-survey, whose survey item holds one trigger distance; "
            "--no-dense-ends: every line's ends on its base)",
        ),
        Field(
            "height_warning_m",
            "--height-warning",
            "Height warning",
            None,
            "m",
            1.0,
            10_000.0,
            120.0,
            help="warn above this height",
        ),
        # ground control
        Field(
            "gcps",
            "--gcps",
            "Ground control points",
            "GCPS",
            help="place ground control points and checkpoints: auto (by the area and the spacing rule), a count, "
            "or a file of your own candidate points",
        ),
        Field(
            "checkpoints",
            "--checkpoints",
            "Checkpoints",
            "CHECKPOINTS",
            "",
            0.0,
            500.0,
            help="checkpoints placed apart from the control (default: a third of the control points, at least 3)",
        ),
        Field(
            "gcp_images",
            "--gcp-images",
            "Photos a point",
            "GCP_IMAGES",
            "",
            1.0,
            200.0,
            9.0,
            help="the photos of one flight each point must be seen in (the usual advice: 9 to 16)",
        ),
        Field(
            "gcp_strips",
            "--gcp-strips",
            "Strips a point",
            "GCP_STRIPS",
            "",
            1.0,
            50.0,
            2.0,
            help="the strips each point must be seen from",
        ),
        # corridors
        Field(
            "corridor_width_m",
            "--corridor-width",
            "Corridor width",
            "CORRIDOR_WIDTH_M",
            "m",
            1.0,
            5000.0,
            help="the corridor's whole width, half of it on each side of the centreline",
        ),
        Field("centreline", "--centreline", "Centreline", "INPUT"),
        # terrain
        Field("dem", "--dem", "Terrain model (DEM)", "DEM"),
        Field("terrain", "--terrain", "Terrain mode", "TERRAIN"),
        Field(
            "terrain_tolerance_m",
            "--terrain-tolerance",
            "Follow mode: height tolerance",
            "TERRAIN_TOLERANCE_M",
            "m",
            0.1,
            500.0,
            5.0,
            help="follow mode: the height above the ground stays within this",
        ),
        Field(
            "max_climb_ms",
            "--max-climb",
            "Follow mode: climb rate",
            "MAX_CLIMB_MS",
            "m/s",
            0.1,
            30.0,
            3.0,
            help="follow mode: the aircraft's climb rate",
        ),
        # the missions
        Field("alt_frame", "--alt-frame", "Mission altitudes", "ALT_FRAME"),
        Field("gpkg_frame", "--gpkg-frame", "GeoPackage altitudes"),
        Field("firmware", "--firmware", "Autopilot", "FIRMWARE"),
        Field("drone", "--drone", "DJI aircraft", "DRONE"),
        Field("qgc_survey", "--qgc-survey", "QGroundControl survey item", "QGC_SURVEY"),
        Field(
            "home_alt_m",
            "--home-alt",
            "Take-off elevation",
            "HOME_ALT_M",
            "m",
            -500.0,
            9000.0,
            help="the take-off point's ground elevation AMSL for the missions, when no DEM gives it",
        ),
        Field("footprints", "--footprints", "KML footprints"),
        # the area and the outputs
        Field("repair", "--repair", "Repair invalid polygons", "REPAIR"),
        Field("corners", "--corners", "Corners"),
        Field("feature", "--feature", "Feature"),
        Field("layer", "--layer", "Layer"),
        Field(
            "mount_pitch_deg",
            "--mount-pitch",
            "Camera pitch where the photos record none",
            "MOUNT_PITCH_DEG",
            "deg",
            -90.0,
            0.0,
            -90.0,
            help="the camera's pitch as mounted, for photos that record no attitude (-90: straight down)",
        ),
        Field("utm_epsg", "--utm-epsg", "UTM zone"),
        Field("max_area_km2", "--max-area-km2", "Area limit", None, "km²"),
        Field("out", "--out", "Output folder", "OUTPUT_MISSION_DIR"),
        Field("format", "--format", "Mission files", "MISSION_FORMATS"),
        Field("json", "--json", "JSON summary"),
        Field("plan", "--plan", "Plan"),
    )
}

#: a unit's decimals in a dialog (Field.decimals)
_DECIMALS = {"%": 0, "": 0, "m": 1, "s": 1, "deg": 1, "min": 1, "m/s": 2, "cm": 2, "mm": 2, "px": 2}

_REF = re.compile(r"⟦([a-z0-9_]+)⟧")


def ref(name: str) -> str:
    """The field ``name`` in a message, for each shell to render in its own words."""
    if name not in FIELDS:
        raise KeyError(f"no field {name!r}")
    return f"⟦{name}⟧"


def render(text: str, shell: Shell = Shell.CLI) -> str:
    """``text`` with each field named as ``shell`` names it: a flag, or a quoted label."""

    def word(m: re.Match[str]) -> str:
        f = FIELDS.get(m.group(1))
        if f is None:
            return m.group(0)
        return f.flag if shell is Shell.CLI else f"'{f.label}'"

    return _REF.sub(word, text)
