"""What the plugin's algorithms share: the base class (its help, its one processAlgorithm and
the translation of the library's errors into the dialog's words), the choice lists and the
parameters built from the library's fields."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar, cast

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsProcessingParameterString,
)
from qgis.PyQt.QtCore import QT_TRANSLATE_NOOP

from flightplan_gis.choices import SENSOR_SIDES, Airframe, AltFrame, Firmware, Format, LongSide, TerrainMode
from flightplan_gis.fields import FIELDS, Shell, render

from . import resources
from .compat import ADVANCED, NUMBER_DOUBLE
from .i18n import tr, tr_options
from .qgis_io import source_to_wgs84

if TYPE_CHECKING:
    from collections.abc import Callable
    from contextlib import AbstractContextManager

    from qgis.core import (
        QgsFeedback,
        QgsProcessingContext,
        QgsProcessingFeatureSource,
        QgsProcessingFeedback,
        QgsProcessingParameterDefinition,
    )
    from qgis.PyQt.QtGui import QIcon
    from shapely.geometry.base import BaseGeometry

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.terrain import Dem

_T = TypeVar("_T")

# the library's choices, in its order (the dialog keeps them by index)
LONG_SIDES = list(SENSOR_SIDES)


PLAN_LONG_SIDES = list(LongSide.words())  # auto: the faster of the two (the CLI's default)


TERRAIN_MODES = list(TerrainMode.words())
AIRFRAMES = list(Airframe.words())


ALT_FRAMES = list(AltFrame.words())


FIRMWARES = list(Firmware.words())


DRONES = ["m3e", "m3m", "m30", "m30t", "m300", "m350"]  # flightplan_gis.camera.DJI_AIRCRAFT


# without QGIS's GeoPackage: the sinks are it
# (appended to, never reordered: a saved model keeps its choices by their place)
MISSION_FORMATS = [
    Format.QGC,
    Format.WPL,
    Format.LITCHI,
    Format.WPML,
    Format.CSV,
    Format.KML,
    Format.KMZ,
    Format.DJIFLY,
]


DEFAULT_FORMATS = [
    MISSION_FORMATS.index(f) for f in (Format.QGC, Format.WPL, Format.LITCHI, Format.WPML, Format.DJIFLY)
]


DEFAULT_HEIGHT_M = 60.0  # the dialog's flying height: a common mapping height, below the 120 m limits


def camera_names() -> list[str]:
    from flightplan_gis.camera import CameraDatabase

    return CameraDatabase.load().names()


#: The dialogs' default camera: a fixed-lens survey drone, so that a dialog runs on its defaults.
DEFAULT_CAMERA = "DJI Mavic 3 Enterprise"


def camera_parameter(
    name: str, description: str, cameras: list[str], default: str | None = None
) -> QgsProcessingParameterEnum:
    """A camera list whose value is the camera's name (static strings), so a saved model or
    script keeps its camera when cameras are added to the database."""
    default = default or (DEFAULT_CAMERA if DEFAULT_CAMERA in cameras else cameras[0])
    # the options are the values here (static strings): camera names, never translated
    return QgsProcessingParameterEnum(name, description, options=cameras, defaultValue=default, usesStaticStrings=True)


def focal_parameter() -> QgsProcessingParameterNumber:
    """The lens's focal length; 0 takes a fixed-lens camera's own lens."""
    return field_parameter("focal_mm", 0.0, label=tr("Focal length (mm; 0 = the camera's fixed lens)"), low=0.0)


def field_parameter(
    name: str,
    default: float | None = None,
    optional: bool = False,
    label: str | None = None,
    low: float | None = None,
    param: str | None = None,
) -> QgsProcessingParameterNumber:
    """The dialog's number parameter of the library's field ``name``
    (:mod:`flightplan_gis.fields`): its parameter name, label with the unit, range and
    default, as the command line's option has them. ``label`` (translated already) replaces
    the field's, which is translated here; ``low`` lowers the range's floor for a
    value the dialog reads as "the default" (0); ``param`` names a parameter of another
    meaning of the same field (the check's planned height)."""
    f = FIELDS[name]
    prm_name = param or f.param
    if not prm_name:
        raise ValueError(f"the field {name} has no dialog parameter")
    kw: dict[str, float] = {}
    floor = f.low if low is None else low
    if floor is not None:  # every number field has its floor
        kw["minValue"] = floor
    if f.high is not None:
        kw["maxValue"] = f.high
    value = f.default if default is None else default
    prm = QgsProcessingParameterNumber(
        prm_name,
        label or tr(f.dialog_label),
        NUMBER_DOUBLE,
        value,
        optional=optional,
        **kw,
    )
    # the dialog's spin box shows the value as the unit needs it, not as "0.000000"
    prm.setMetadata({"widget_wrapper": {"decimals": f.decimals}})
    return prm


def param_name(field: str) -> str:
    """The name of the dialog parameter of the library's field ``field``
    (:mod:`flightplan_gis.fields`)."""
    name = FIELDS[field].param
    if not name:
        raise ValueError(f"the field {field} has no dialog parameter")
    return name


def field_value(field: str, typed: float) -> float:
    """The library's value of the number ``typed`` in the dialog for the field ``field``
    (``Field.value``, which keeps a number a number)."""
    return cast(float, FIELDS[field].value(typed))


def in_dialog_words(text: str) -> str:
    """A library message with each option named as this dialog names it."""
    return render(text, Shell.DIALOG)


class BaseAlgorithm(QgsProcessingAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    ALT_FRAME = "ALT_FRAME"
    AZIMUTH = param_name("azimuth_deg")
    CAMERA = "CAMERA"
    CAMERAS_FILE = "CAMERAS_FILE"
    CAMERA_NAME = "CAMERA_NAME"
    CROSSHATCH = "CROSSHATCH"
    DEM = "DEM"
    DRONE = "DRONE"
    ENDURANCE_MIN = param_name("endurance_min")
    EPOCH_S = param_name("epoch_s")
    FOCAL_MM = param_name("focal_mm")
    FORWARD_OVERLAP = param_name("forward")
    GCPS_FILE = "GCPS_FILE"
    GSD_CM = param_name("gsd_m")
    HEIGHT_M = param_name("height_m")
    HOME = "HOME"
    INPUT = "INPUT"
    LONG_SIDE = "LONG_SIDE"
    MISSION_FORMATS = "MISSION_FORMATS"
    NO_FLY = "NO_FLY"
    OUTPUT_AREA = "OUTPUT_AREA"
    OUTPUT_CRS = "OUTPUT_CRS"
    OUTPUT_FOOTPRINTS = "OUTPUT_FOOTPRINTS"
    OUTPUT_HTML = "OUTPUT_HTML"
    OUTPUT_MISSION_DIR = "OUTPUT_MISSION_DIR"
    OUTPUT_REPORT_DIR = "OUTPUT_REPORT_DIR"
    REPAIR = "REPAIR"
    SIDE_OVERLAP = param_name("side")
    STAY_INSIDE = param_name("stay_inside")
    DENSE_ENDS = param_name("dense_ends")
    TERRAIN = "TERRAIN"

    #: What each parameter means, shown as its help in the dialog (the others show their label).
    HELP = {
        INPUT: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The survey area: polygons in any CRS, holes kept; several features are planned as their union.",
        ),
        REPAIR: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Repair an invalid polygon (a self-intersection, a bow-tie) instead of refusing it; the repair "
            "never adds area and never drops a hole.",
        ),
        CAMERA: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The camera body, from the plugin's camera database (sensor size, image size, lenses); saved "
            "models and scripts keep it by its name.",
        ),
        FOCAL_MM: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The lens's focal length in millimetres; 0 takes a fixed-lens camera's own lens."
        ),
        EPOCH_S: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The time between two photos (s); it sets the top speed. 0: 2 s, or the camera's own shortest "
            "interval where that is longer.",
        ),
        LONG_SIDE: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "Which sensor side lies along the strip: auto plans both and keeps the faster."
        ),
        HEIGHT_M: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Flying height above the ground (m); a ground pixel size, when given, sets the height instead.",
        ),
        GSD_CM: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The ground pixel size to reach (cm); when given, the height follows from it and 'Flying height' "
            "is not used.",
        ),
        AZIMUTH: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The strips' direction from true north (degrees); blank: the fastest direction."
        ),
        NO_FLY: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "Polygons the flight path never enters; photos inside them are dropped and reported."
        ),
        CROSSHATCH: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "Fly a second pass at 90 degrees (for 3D models of buildings and cliffs)."
        ),
        STAY_INSIDE: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Keep the flight path inside the area's outline (its holes may be flown over; give them as no-fly zones "
            "if not): no photo is taken outside, so the promise is kept only where photos inside reach, and the "
            "log says how much of the area that is.",
        ),
        HOME: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The take-off and landing point; blank: the start of the first strip."
        ),
        ENDURANCE_MIN: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Battery endurance (min): the plan is split into flights that each fit one battery. "
            "Blank: the rated flight time of the aircraft a built-in camera flies on (a Mavic 3 Enterprise's 45 min); "
            "a camera without one is flown as one flight, with a warning when it is long.",
        ),
        DEM: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "A terrain model (any CRS): heights above the real ground, and the overlap kept on it."
        ),
        TERRAIN: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "With a DEM: one altitude a strip (strip) or follow the terrain along each strip (follow)."
        ),
        ALT_FRAME: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Altitudes of the .plan and WPL missions: above home, AMSL (needs a DEM) or above the terrain.",
        ),
        DRONE: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The DJI aircraft of the WPML mission, for a camera that flies on several; blank: the camera's only one.",
        ),
        param_name("wind"): QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The day's wind as SPEED@FROM: the speed in m/s and the direction it blows from, in degrees or a "
            "compass point (8@270, 8@W); blank: calm.",
        ),
        param_name("gcps"): QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "Place ground control points and checkpoints with the plan: auto (by the area and the spacing rule) "
            "or a count of control points; blank: none.",
        ),
        OUTPUT_MISSION_DIR: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "A folder for the mission files; nothing is written there when left empty."
        ),
        MISSION_FORMATS: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The files to write into the mission folder: QGroundControl .plan, Mission Planner WPL, "
            "Litchi CSV, DJI WPML (DJI Pilot 2), the station list, KML/KMZ (KML needs simplekml), DJI Fly (the "
            "Mini 4 Pro, Mini 5 Pro, Air 3 and Air 3S).",
        ),
        CAMERA_NAME: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "A camera's name as `flightplan cameras` lists it, for one not in the list (from your own "
            "camera file); it overrides the list, and saved models and scripts keep it.",
        ),
        CAMERAS_FILE: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "A TOML file of your own cameras (the layout of the shipped database, as `flightplan --cameras` "
            "reads it); use their names in 'Camera by name'.",
        ),
        OUTPUT_REPORT_DIR: QT_TRANSLATE_NOOP("FlightPlanGIS", "The folder for NAME_report.html and NAME_report.pdf."),
        OUTPUT_AREA: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The survey area as planned (holes kept, after any repair), loaded above the footprints so "
            "its outline stays visible.",
        ),
        "OUTPUT_GCPS": QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The ground control points and checkpoints placed with the plan (with 'Ground control "
            "points' auto or a count): the photos of one flight and the strips that see each.",
        ),
        OUTPUT_CRS: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The CRS of the output layers; blank: the plan's UTM zone (lengths and areas measure right).",
        ),
    }

    def tr(self, text: str) -> str:
        return tr(text)

    #: help texts of this algorithm's own, over HELP's
    own_help: dict[str, str] = {}

    #: the camera list's entries (set by each algorithm's initAlgorithm)
    _cameras: list[str]
    #: the sensor sides the dialog offers (set by _imaging_params)
    _long_sides: list[str]

    def addParameter(self, param: QgsProcessingParameterDefinition, createOutput: bool = True) -> bool:
        name = param.name()
        field = next((f for f in FIELDS.values() if f.param == name), None)
        text = (
            self.own_help.get(name)
            or self.HELP.get(name)
            or (field.help[0].upper() + field.help[1:] + "." if field and field.help else param.description())
        )
        param.setHelp(self.tr(text))
        return super().addParameter(param, createOutput)

    #: packages beyond the planner's this algorithm needs (said before it runs)
    needs: tuple[str, ...] = ()

    def processAlgorithm(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        """:meth:`_process`, with the library's errors one line in the dialog's words."""
        if self.needs:
            from . import deps

            lacking = deps.missing(list(self.needs))
            if lacking:
                raise QgsProcessingException(deps.install_hint(lacking))
        return run_translated(lambda: self._process(parameters, context, feedback))

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        raise NotImplementedError

    def helpUrl(self) -> str:
        return resources.help_url(self.name())

    def icon(self) -> QIcon:
        return resources.icon(self.name())

    def group(self) -> str:
        return self.tr("Flight planning")

    def groupId(self) -> str:
        return "flightplanning"

    def createInstance(self) -> BaseAlgorithm:
        return type(self)()

    def _imaging_params(self, with_epoch: bool = True, auto_side: bool = False) -> None:
        self._long_sides = PLAN_LONG_SIDES if auto_side else LONG_SIDES
        self.addParameter(camera_parameter(self.CAMERA, self.tr("Camera"), self._cameras))
        for prm in (
            QgsProcessingParameterString(
                self.CAMERA_NAME, self.tr("Camera by name (overrides the list)"), optional=True
            ),
            QgsProcessingParameterFile(
                self.CAMERAS_FILE, self.tr("Your own camera file (TOML)"), extension="toml", optional=True
            ),
        ):
            prm.setFlags(prm.flags() | ADVANCED)
            self.addParameter(prm)
        self.addParameter(focal_parameter())
        self.addParameter(field_parameter("forward"))
        self.addParameter(field_parameter("side"))
        if with_epoch:
            self.addParameter(
                field_parameter("epoch_s", 0.0, label=self.tr("Trigger interval (s; 0 = the camera's)"), low=0.0)
            )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.LONG_SIDE,
                self.tr("Sensor side along the strip"),
                options=tr_options(self._long_sides),
                defaultValue=0,
            )
        )

    def _long_side(self, parameters: dict[str, Any], context: QgsProcessingContext) -> str:
        return self._long_sides[self.parameterAsEnum(parameters, self.LONG_SIDE, context)]

    def _setup(self, parameters: dict[str, Any], context: QgsProcessingContext) -> ImagingSetup:
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.imaging import ImagingSetup

        extra = (
            self.parameterAsFile(parameters, self.CAMERAS_FILE, context)
            if self.parameterDefinition(self.CAMERAS_FILE)
            else ""
        )
        db = CameraDatabase.load(extra_files=[extra] if extra else None)
        by_name = (
            self.parameterAsString(parameters, self.CAMERA_NAME, context)
            if self.parameterDefinition(self.CAMERA_NAME)
            else ""
        )
        cam = db.get(
            by_name.strip() if by_name.strip() else self.parameterAsEnumString(parameters, self.CAMERA, context)
        )
        focal = self.parameterAsDouble(parameters, self.FOCAL_MM, context)
        epoch = (
            self.parameterAsDouble(parameters, self.EPOCH_S, context) if self.parameterDefinition(self.EPOCH_S) else 0.0
        )
        return ImagingSetup(
            camera=cam,
            focal_mm=cam.resolve_focal(focal if focal > 0 else None),
            forward=field_value("forward", self.parameterAsDouble(parameters, self.FORWARD_OVERLAP, context)),
            side=field_value("side", self.parameterAsDouble(parameters, self.SIDE_OVERLAP, context)),
            epoch_s=epoch if epoch > 0 else cam.default_interval_s,
            long_side="along"
            if self._long_side(parameters, context) == "auto"
            else self._long_side(parameters, context),
        )

    def _area(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsFeedback | None
    ) -> SurveyArea:
        from flightplan_gis.area import SurveyArea

        source = self.parameterAsSource(parameters, self.INPUT, context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, self.INPUT))
        geom = source_to_wgs84(source, context, feedback)
        name = source_name(source, "area", geom)
        repair = (
            self.parameterAsBool(parameters, self.REPAIR, context) if self.parameterDefinition(self.REPAIR) else False
        )
        return SurveyArea.from_geometry(geom, name=safe_name(name), repair=repair)

    def _dem(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        area: SurveyArea,
        margin_m: float | None = None,
    ) -> Dem | None:
        """The DEM under the area (and ``margin_m`` around it, the library's default without
        one), read with GDAL (QGIS's own) into the library's Dem."""
        layer = self.parameterAsRasterLayer(parameters, self.DEM, context)
        if layer is None:
            return None
        from osgeo import gdal

        from flightplan_gis.errors import TerrainError
        from flightplan_gis.terrain import Dem

        path = layer.source()
        ds = gdal.Open(path)
        if ds is None:
            raise TerrainError(tr("cannot read the DEM {path}").format(path=path))
        wkt = ds.GetProjection()
        if not wkt:
            raise TerrainError(
                tr("the DEM {path} has no CRS: assign one in its layer properties or with gdal_edit.py").format(
                    path=path
                )
            )
        g = ds.GetGeoTransform()
        full = (g[1], g[2], g[0], g[4], g[5], g[3])
        extra: dict[str, float] = {} if margin_m is None else {"margin_m": margin_m}
        c0, r0, w, h = Dem.window(area.utm, area.utm_epsg, wkt, full, ds.RasterXSize, ds.RasterYSize, path, **extra)
        band = ds.GetRasterBand(1)
        return Dem.from_array(
            band.ReadAsArray(c0, r0, w, h),
            Dem.shifted(full, c0, r0),
            wkt,
            path,
            nodata=band.GetNoDataValue(),
            unit=band.GetUnitType(),  # the library honours or refuses it, with the CRS's vertical unit
        )


#: Field names a feature's own name is read from, in this order (case ignored): KML's Name,
#: the usual GIS ones.
NAME_FIELDS = ("name", "title", "label", "id", "fid")

#: The layer name QGIS gives the one-feature memory layers of a run "iterated over this layer"
#: (per-feature mode): every feature's outputs would be named "… – output", and each run's
#: mission files would overwrite the last's.
ITERATION_LAYER = "output"


def cancellable(feedback: QgsFeedback | None) -> AbstractContextManager[None]:
    """The library's calls inside stop within their stages when the dialog's Cancel is
    pressed (:mod:`flightplan_gis.hooks`), as a plan's own stages do."""
    from flightplan_gis import hooks

    return hooks.running(cancelled=feedback.isCanceled if feedback is not None else None)


def source_name(source: QgsProcessingFeatureSource, fallback: str, wgs84: BaseGeometry) -> str:
    """The name a plan takes from its input (its outputs' names, its files' stem): the layer's
    name; in a per-feature run, the feature's own name (a name-like field), else the place it
    lies (``wgs84``, the feature as read: its centroid's latitude and longitude), so that each
    feature's outputs and files are its own."""
    name = getattr(source, "sourceName", lambda: fallback)() or fallback
    if name != ITERATION_LAYER or source.featureCount() != 1:
        return name
    from qgis.core import QgsFeatureRequest

    from .compat import SKIP_GEOMETRY_CHECKS

    # as the layer is read: an invalid polygon is the repair's to mend, not a reason to stop
    feature = next(source.getFeatures(QgsFeatureRequest(), SKIP_GEOMETRY_CHECKS))
    by_lower = {f.name().lower(): f.name() for f in source.fields()}  # type: ignore[attr-defined]  # stubs: no QgsFields.__iter__
    for key in NAME_FIELDS:
        if key in by_lower:
            value = feature[by_lower[key]]
            text = "" if value is None else str(value).strip()
            if text and text != "NULL":
                return text
    pt = wgs84.centroid
    return f"{fallback}_{abs(pt.y):.5f}{'N' if pt.y >= 0 else 'S'}_{abs(pt.x):.5f}{'E' if pt.x >= 0 else 'W'}"


def safe_name(name: object) -> str:
    keep = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in str(name))
    return keep.strip("_") or "area"


def run_translated(fn: Callable[[], _T]) -> _T:
    """Turn the library's user errors into Processing errors (one line, no traceback), in the
    dialog's words."""
    from flightplan_gis.errors import FlightPlanError

    try:
        return fn()
    except FlightPlanError as exc:
        raise QgsProcessingException(exc.in_words(Shell.DIALOG)) from None
