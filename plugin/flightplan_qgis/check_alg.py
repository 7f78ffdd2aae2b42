"""``flightplan:check_photos``: a flight's photos against the overlap promise, as
``flightplan check`` does it, with QGIS reading the area and the DEM and writing the layers.
The checking is the library's (``flightplan_gis.check``)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import (  # type: ignore[attr-defined]  # QGIS's stubs have no QgsProcessingException
    QgsCoordinateReferenceSystem,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFile,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterPoint,
    QgsProcessingParameterRasterLayer,
    QgsProcessingParameterString,
)
from qgis.PyQt.QtCore import QT_TRANSLATE_NOOP

from flightplan_gis.choices import Format

from .base import (
    LONG_SIDES,
    BaseAlgorithm,
    camera_names,
    camera_parameter,
    cancellable,
    field_parameter,
    field_value,
    param_name,
)
from .compat import ADVANCED, FOLDER, TYPE_VECTOR_POLYGON, WKB_POLYGON
from .i18n import tr_options
from .qgis_io import WGS84, Sinks

if TYPE_CHECKING:
    from collections.abc import Sequence

    from qgis.core import QgsProcessingContext, QgsProcessingFeedback

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.check import CheckResult
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.photos import Photo
    from flightplan_gis.terrain import Dem

#: the camera list's first entry (the list's values are its strings: this one is never translated)
FROM_PHOTOS = "(from the photos' EXIF)"


class CheckPhotosAlgorithm(BaseAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    CHECK_CAMERA = "CHECK_CAMERA"
    CHECK_HEIGHT_M = "CHECK_HEIGHT_M"
    GAPS = "GAPS"
    GAP_M2 = "GAP_M2"
    HOME_ALT_M = param_name("home_alt_m")
    OUTPUT_GAPS = "OUTPUT_GAPS"
    OUTPUT_REFLIGHT_DIR = "OUTPUT_REFLIGHT_DIR"
    PHOTOS = "PHOTOS"
    PHOTOS_DIR = "PHOTOS_DIR"
    PROMISED_PCT = "PROMISED_PCT"
    USABLE = "USABLE"

    needs = ("PIL", "defusedxml")  # the photos' EXIF and XMP
    #: the library's notes on the frame as the photos recorded it (set by _check_setup)
    _taken: tuple[str, ...]
    #: this algorithm's own help texts (a crosshatch here is the flight's, not a plan's)
    own_help = {
        PHOTOS_DIR: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The folder the flight's photos were copied to (JPEG, TIFF, DNG); photos without GPS are "
            "listed in the log and skipped.",
        ),
        CHECK_CAMERA: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The camera that took the photos; the first entry reads it from their EXIF make and model."
        ),
        CHECK_HEIGHT_M: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The planned height above the ground (m); blank: the photos' median."
        ),
        param_name("mount_pitch_deg"): QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The camera's pitch as mounted (deg; -90 straight down), for photos that "
            "record no attitude (DJI's Mini 2 and Mini 3 write every gimbal angle as zero).",
        ),
        HOME_ALT_M: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The take-off point's ground elevation AMSL (m): places photos over the DEM, or gives the "
            "height of photos that have only a GPS altitude.",
        ),
        BaseAlgorithm.CROSSHATCH: QT_TRANSLATE_NOOP(
            "FlightPlanGIS", "The flight had a second pass at 90 degrees: the promise must be kept in each pass."
        ),
        BaseAlgorithm.GCPS_FILE: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "The surveyed ground control points, to find in the photos: a plan's _gcps.csv, a CSV with lon and "
            "lat columns, or a points file (GeoJSON, KML, GeoPackage...).",
        ),
        OUTPUT_REFLIGHT_DIR: QT_TRANSLATE_NOOP(
            "FlightPlanGIS",
            "A folder for a plan over the gaps alone (same camera, height and overlaps); "
            "nothing is written when left empty.",
        ),
    }

    def name(self) -> str:
        return "check_photos"

    def displayName(self) -> str:
        return self.tr("Check flight photos")

    def shortHelpString(self) -> str:
        return self.tr(
            "Checks a flight's photos against the overlap promise over the survey area: each photo's footprint "
            "through its gimbal's attitude (DJI XMP) onto the DEM or level ground, the photos too high, tilted or "
            "blurred, and the gaps where the area is not seen by 5 photos of one strip and from 2 strips (at "
            "80/60 %), each with its cause. Optionally plans a reflight over the gaps.\n\n"
            "Example: the paddock flown at 80 m with a Mavic 3 Enterprise, with the middle of two strips missing, "
            "gives a 'missing photos' gap there and the share of the area that keeps the promise."
        )

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        self._cameras = [FROM_PHOTOS] + camera_names()
        self.addParameter(QgsProcessingParameterFile(self.PHOTOS_DIR, self.tr("Photos folder"), behavior=FOLDER))
        self.addParameter(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("Survey area (polygons)"), [TYPE_VECTOR_POLYGON])
        )
        self.addParameter(QgsProcessingParameterBoolean(self.REPAIR, self.tr("Repair invalid polygons"), False))
        self.addParameter(camera_parameter(self.CHECK_CAMERA, self.tr("Camera"), self._cameras, default=FROM_PHOTOS))
        name = QgsProcessingParameterString(
            self.CAMERA_NAME, self.tr("Camera by name (overrides the list)"), optional=True
        )
        name.setFlags(name.flags() | ADVANCED)
        self.addParameter(name)
        self.addParameter(
            field_parameter("focal_mm", 0.0, label=self.tr("Focal length (mm; 0 = from the photos)"), low=0.0)
        )
        mount = field_parameter("mount_pitch_deg")
        mount.setFlags(mount.flags() | ADVANCED)
        self.addParameter(mount)
        self.addParameter(
            field_parameter(
                "height_m",
                optional=True,
                label=self.tr("Planned height (m; blank = the photos' median)"),
                param=self.CHECK_HEIGHT_M,
            )
        )
        self.addParameter(field_parameter("forward", label=self.tr("Planned forward overlap (%)")))
        self.addParameter(field_parameter("side", label=self.tr("Planned side overlap (%)")))
        self.addParameter(
            QgsProcessingParameterEnum(
                self.LONG_SIDE,
                self.tr("Sensor side along the strip (without a yaw)"),
                options=tr_options(LONG_SIDES),
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterBoolean(self.CROSSHATCH, self.tr("Crosshatch flight (a second pass at 90°)"), False)
        )
        adv = [
            QgsProcessingParameterRasterLayer(self.DEM, self.tr("Terrain model (DEM)"), optional=True),
            QgsProcessingParameterPoint(self.HOME, self.tr("Take-off point (its ground on the DEM)"), optional=True),
            field_parameter("home_alt_m", optional=True, label=self.tr("Take-off point's ground elevation (m AMSL)")),
            QgsProcessingParameterFile(self.GCPS_FILE, self.tr("Surveyed ground control points (file)"), optional=True),
        ]
        for prm in adv:
            prm.setFlags(prm.flags() | ADVANCED)
            self.addParameter(prm)
        self.addParameter(
            QgsProcessingParameterFeatureSink(
                self.OUTPUT_FOOTPRINTS, self.tr("Photo footprints as flown"), TYPE_VECTOR_POLYGON
            )
        )
        self.addParameter(QgsProcessingParameterFeatureSink(self.OUTPUT_GAPS, self.tr("Gaps"), TYPE_VECTOR_POLYGON))
        self.addParameter(
            QgsProcessingParameterFolderDestination(
                self.OUTPUT_REFLIGHT_DIR, self.tr("Reflight mission folder"), optional=True, createByDefault=False
            )
        )
        for key, desc in (
            (self.PHOTOS, self.tr("Photos read")),
            (self.USABLE, self.tr("Usable photos")),
            (self.PROMISED_PCT, self.tr("Share of the area that keeps the promise (%)")),
            (self.GAPS, self.tr("Gaps")),
            (self.GAP_M2, self.tr("Gap area (m²)")),
        ):
            self.addOutput(QgsProcessingOutputNumber(key, desc))

    def _check_setup(
        self, parameters: dict[str, Any], context: QgsProcessingContext, photos: Sequence[Photo]
    ) -> ImagingSetup:
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.check import as_taken, camera_of, focal_of
        from flightplan_gis.imaging import ImagingSetup

        db = CameraDatabase.load()
        by_name = self.parameterAsString(parameters, self.CAMERA_NAME, context).strip()
        chosen = self.parameterAsEnumString(parameters, self.CHECK_CAMERA, context)
        if by_name:
            cam = db.get(by_name)
        elif chosen != FROM_PHOTOS:
            cam = db.get(chosen)
        else:
            cam = camera_of(db, photos, hint="a 'Camera'")
        focal = self.parameterAsDouble(parameters, self.FOCAL_MM, context)
        focal = cam.resolve_focal(focal) if focal > 0 else focal_of(cam, photos)
        self._taken = ()
        if not by_name and chosen == FROM_PHOTOS:  # the frame as recorded (a 16:9 crop, say)
            cam, focal, self._taken = as_taken(db, photos, cam, focal, "the database")
        return ImagingSetup(
            camera=cam,
            focal_mm=focal,
            forward=field_value("forward", self.parameterAsDouble(parameters, self.FORWARD_OVERLAP, context)),
            side=field_value("side", self.parameterAsDouble(parameters, self.SIDE_OVERLAP, context)),
            long_side=LONG_SIDES[self.parameterAsEnum(parameters, self.LONG_SIDE, context)],
        )

    def _home_ground(
        self, parameters: dict[str, Any], context: QgsProcessingContext, area: SurveyArea, dem: Dem | None
    ) -> float | None:
        if parameters.get(self.HOME_ALT_M) not in (None, ""):
            return self.parameterAsDouble(parameters, self.HOME_ALT_M, context)
        if parameters.get(self.HOME) in (None, ""):
            return None
        if dem is None:
            raise QgsProcessingException(
                self.tr(
                    "the take-off point places the photos over a DEM: give a 'Terrain model (DEM)' too, or its "
                    "ground elevation"
                )
            )
        pt = self.parameterAsPoint(parameters, self.HOME, context, WGS84)
        x, y = area.xy([pt.x()], [pt.y()])
        return float(dem.sample_checked(x, y, area.utm_epsg, "take-off point")[0])

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        from flightplan_gis.check import check_photos
        from flightplan_gis.check.layers import layers, summary
        from flightplan_gis.photos import as_mounted, read_photos

        folder = self.parameterAsFile(parameters, self.PHOTOS_DIR, context)
        feedback.pushInfo(self.tr("Reading the photos in {folder}").format(folder=folder))
        with cancellable(feedback):
            photos, skipped = read_photos(folder)
        pitch = self.parameterAsDouble(parameters, param_name("mount_pitch_deg"), context)
        photos = as_mounted(photos, pitch)
        for f, why in skipped:
            feedback.pushWarning(self.tr("Skipped {file}: {why}").format(file=f, why=why))
        area = self._area(parameters, context, feedback)
        setup = self._check_setup(parameters, context, photos)
        for note in self._taken:  # the library's words
            feedback.pushWarning(note)
        dem = self._dem(parameters, context, area)
        home = self._home_ground(parameters, context, area, dem)
        given = parameters.get(self.CHECK_HEIGHT_M) not in (None, "")
        height = self.parameterAsDouble(parameters, self.CHECK_HEIGHT_M, context) if given else None
        feedback.setProgress(30)
        with cancellable(feedback):
            result = check_photos(
                photos,
                area,
                setup,
                height,
                dem=dem,
                home_ground_m=home,
                crosshatch=self.parameterAsBool(parameters, self.CROSSHATCH, context),
            )
        for f, why in result.dropped:
            feedback.pushWarning(self.tr("Left out {file}: {why}").format(file=f, why=why))
        skipped = list(skipped) + list(result.dropped)
        height = result.planned_height_m
        if not given:
            feedback.pushInfo(
                self.tr("Planned height taken as the photos' median: {height:.1f} m above ground").format(height=height)
            )
        feedback.setProgress(70)
        feedback.pushInfo(self.tr("Heights: {heights}").format(heights=result.heights))
        for w in result.warnings:
            feedback.pushWarning(w)
        s = summary(result, area, skipped)
        feedback.pushInfo(
            self.tr(
                "{photos} photos, {usable} usable ({too_high} too high, {tilted} tilted, {blurred} blurred); the "
                "promise kept on {promised_pct:.2f} % of the area; {gaps} gap(s), {gap_m2:,.0f} m²"
            ).format(**s)
        )
        self._points(parameters, context, feedback, result, area)
        crs = QgsCoordinateReferenceSystem(f"EPSG:{area.utm_epsg}")
        lay = layers(result, area, skipped)
        sinks = Sinks(self, parameters, context, crs, feedback)
        out: dict[str, Any] = {
            self.OUTPUT_FOOTPRINTS: sinks.write(self.OUTPUT_FOOTPRINTS, lay["photo_footprints"], WKB_POLYGON),
            self.OUTPUT_GAPS: sinks.write(self.OUTPUT_GAPS, lay["gaps"], WKB_POLYGON),
        }
        from .styles import CHECK_STYLES, style_outputs

        style_outputs(context, out, area.name, CHECK_STYLES)
        if parameters.get(self.OUTPUT_REFLIGHT_DIR) not in (None, "") and result.gaps:
            out[self.OUTPUT_REFLIGHT_DIR] = self._reflight(
                parameters, context, feedback, result, area, setup, height, dem
            )
        out.update(
            {
                self.PHOTOS: s["photos"],
                self.USABLE: s["usable"],
                self.PROMISED_PCT: s["promised_pct"],
                self.GAPS: s["gaps"],
                self.GAP_M2: s["gap_m2"],
            }
        )
        return out

    def _points(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        feedback: QgsProcessingFeedback,
        result: CheckResult,
        area: SurveyArea,
    ) -> None:
        """The surveyed points in the photos (``flightplan check --gcps``), logged; the ones
        seen by too few photos as warnings."""
        path = self.parameterAsFile(parameters, self.GCPS_FILE, context) if parameters.get(self.GCPS_FILE) else ""
        if not path:
            return
        from flightplan_gis.area_files import read_points
        from flightplan_gis.ground_control import MIN_IMAGES, MIN_STRIPS, found_in_photos, found_lines

        lon, lat, names = read_points(path)
        x, y = area.xy(lon, lat)
        with cancellable(feedback):
            found = found_in_photos(result, x, y, names, MIN_IMAGES, MIN_STRIPS)
        for line, f in zip(found_lines(found, MIN_IMAGES, MIN_STRIPS), found):
            (feedback.pushWarning if f.too_few else feedback.pushInfo)(line)

    def _reflight(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        feedback: QgsProcessingFeedback,
        result: CheckResult,
        area: SurveyArea,
        setup: ImagingSetup,
        height: float,
        dem: Dem | None,
    ) -> str:
        """A plan over the gaps: the same camera, height and overlaps, over the DEM (strip mode)
        when one is given, from the take-off point when one is given."""
        from flightplan_gis.check import reflight_area
        from flightplan_gis.export import mission_formats, write_outputs
        from flightplan_gis.plan import PlanSettings, plan_survey

        path = self.parameterAsString(parameters, self.OUTPUT_REFLIGHT_DIR, context)
        home = None
        if parameters.get(self.HOME) not in (None, ""):
            pt = self.parameterAsPoint(parameters, self.HOME, context, WGS84)
            home = (pt.x(), pt.y())
        settings = PlanSettings(
            height_m=height,
            long_side=setup.long_side,
            dem=dem,
            home_lonlat=home,
            crosshatch=self.parameterAsBool(parameters, self.CROSSHATCH, context),
        )
        gaps = reflight_area(result, area)
        if gaps is None:  # gaps with no area of their own to fly over (slivers the count left as lines)
            feedback.pushWarning(
                self.tr("Reflight: the gaps have no area of their own to plan a flight over; no reflight written")
            )
            return path
        again = plan_survey(gaps, setup, settings, cancelled=feedback.isCanceled)
        # the command line's rule: every mission format this reflight can be written to, and why not WPML
        fmts, notes = mission_formats(
            again, [Format.QGC, Format.WPL, Format.LITCHI, Format.CSV, Format.WPML], None, every=True
        )
        for note in notes:
            feedback.pushWarning(self.tr("Reflight: {note}").format(note=note))
        files = write_outputs(again, path, fmts, cancelled=feedback.isCanceled)
        feedback.pushInfo(
            self.tr("Reflight: {images} images on {strips} strips, {minutes:.1f} min; wrote {files}").format(
                images=again.images,
                strips=again.strips,
                minutes=again.flight_time_s / 60,
                files=", ".join(f.name for f in files),
            )
        )
        return path
