"""``flightplan:check_photos``: a flight's photos against the overlap promise, as
``flightplan check`` does it, with QGIS reading the area and the DEM and writing the layers.
The checking is the library's (``flightplan_gis.check``)."""

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsProcessing,
    QgsProcessingException,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterDefinition,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFile,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterPoint,
    QgsProcessingParameterRasterLayer,
    QgsProcessingParameterString,
    QgsWkbTypes,
)

from flightplan_gis.choices import Format
from flightplan_gis.fields import FIELDS

from .base import LONG_SIDES, BaseAlgorithm, camera_names, camera_parameter, field_parameter
from .qgis_io import WGS84, write_sink

FROM_PHOTOS = "(from the photos' EXIF)"


class CheckPhotosAlgorithm(BaseAlgorithm):
    needs = ("PIL", "defusedxml")  # the photos' EXIF and XMP
    #: this algorithm's own help texts (a crosshatch here is the flight's, not a plan's)
    own_help = {
        "PHOTOS_DIR": "The folder the flight's photos were copied to (JPEG, TIFF, DNG); photos without GPS are "
        "listed in the log and skipped.",
        "CHECK_CAMERA": "The camera that took the photos; the first entry reads it from their EXIF make and model.",
        "CHECK_HEIGHT_M": "The planned height above the ground (m); blank: the photos' median.",
        "HOME_ALT_M": "The take-off point's ground elevation AMSL (m): places photos over the DEM, or gives the "
        "height of photos that have only a GPS altitude.",
        "CROSSHATCH": "The flight had a second pass at 90 degrees: the promise must be kept in each pass.",
        "OUTPUT_REFLIGHT_DIR": "A folder for a plan over the gaps alone (same camera, height and overlaps); "
        "nothing is written when left empty.",
    }

    def name(self):
        return "check_photos"

    def displayName(self):  # noqa: N802
        return self.tr("Check flight photos")

    def shortHelpString(self):  # noqa: N802
        return self.tr(
            "Checks a flight's photos against the overlap promise over the survey area: each photo's footprint "
            "through its gimbal's attitude (DJI XMP) onto the DEM or level ground, the photos too high, tilted or "
            "blurred, and the gaps where the area is not seen by 5 photos of one strip and from 2 strips (at "
            "80/60 %), each with its cause. Optionally plans a reflight over the gaps.\n\n"
            "Example: the paddock flown at 80 m with a Mavic 3 Enterprise, with the middle of two strips missing, "
            "gives a 'missing photos' gap there and the share of the area that keeps the promise."
        )

    def initAlgorithm(self, config=None):  # noqa: N802
        self._cameras = [FROM_PHOTOS] + camera_names()
        self.addParameter(
            QgsProcessingParameterFile("PHOTOS_DIR", "Photos folder", behavior=QgsProcessingParameterFile.Folder)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSource("INPUT", "Survey area (polygons)", [QgsProcessing.TypeVectorPolygon])
        )
        self.addParameter(
            QgsProcessingParameterBoolean(
                "REPAIR", "Repair invalid polygons (never adds area, never drops a hole)", False
            )
        )
        self.addParameter(camera_parameter("CHECK_CAMERA", "Camera", self._cameras, default=FROM_PHOTOS))
        name = QgsProcessingParameterString(
            "CAMERA_NAME", "Camera by name (overrides the list; for saved models)", optional=True
        )
        name.setFlags(name.flags() | QgsProcessingParameterDefinition.FlagAdvanced)
        self.addParameter(name)
        self.addParameter(field_parameter("focal_mm", 0.0, label="Focal length (mm; 0 = from the photos)", low=0.0))
        self.addParameter(
            field_parameter(
                "height_m",
                optional=True,
                label="Planned height above ground (m; blank = the photos' median)",
                param="CHECK_HEIGHT_M",
            )
        )
        self.addParameter(field_parameter("forward", label="Planned forward overlap (%)"))
        self.addParameter(field_parameter("side", label="Planned side overlap (%)"))
        self.addParameter(
            QgsProcessingParameterEnum(
                "LONG_SIDE",
                "Sensor side along the strip (photos without a gimbal yaw)",
                options=LONG_SIDES,
                defaultValue=0,
            )
        )
        self.addParameter(
            QgsProcessingParameterBoolean("CROSSHATCH", "Crosshatch flight (a second pass at 90°)", False)
        )
        adv = [
            QgsProcessingParameterRasterLayer("DEM", "Terrain model (DEM)", optional=True),
            QgsProcessingParameterPoint("HOME", "Take-off point (its ground on the DEM)", optional=True),
            field_parameter("home_alt_m", optional=True, label="Take-off point's ground elevation (m AMSL)"),
        ]
        for prm in adv:
            prm.setFlags(prm.flags() | QgsProcessingParameterDefinition.FlagAdvanced)
            self.addParameter(prm)
        self.addParameter(
            QgsProcessingParameterFeatureSink(
                "OUTPUT_FOOTPRINTS", "Photo footprints as flown", QgsProcessing.TypeVectorPolygon
            )
        )
        self.addParameter(QgsProcessingParameterFeatureSink("OUTPUT_GAPS", "Gaps", QgsProcessing.TypeVectorPolygon))
        self.addParameter(
            QgsProcessingParameterFolderDestination(
                "OUTPUT_REFLIGHT_DIR", "Reflight mission folder", optional=True, createByDefault=False
            )
        )
        for key, desc in (
            ("PHOTOS", "Photos read"),
            ("USABLE", "Usable photos"),
            ("PROMISED_PCT", "Share of the area that keeps the promise (%)"),
            ("GAPS", "Gaps"),
            ("GAP_M2", "Gap area (m²)"),
        ):
            self.addOutput(QgsProcessingOutputNumber(key, desc))

    def _check_setup(self, parameters, context, photos):
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.check import camera_of, focal_of
        from flightplan_gis.setup import ImagingSetup

        db = CameraDatabase.load()
        by_name = self.parameterAsString(parameters, "CAMERA_NAME", context).strip()
        chosen = self.parameterAsEnumString(parameters, "CHECK_CAMERA", context)
        if by_name:
            cam = db.get(by_name)
        elif chosen != FROM_PHOTOS:
            cam = db.get(chosen)
        else:
            cam = camera_of(db, photos, hint="a 'Camera'")
        focal = self.parameterAsDouble(parameters, "FOCAL_MM", context)
        return ImagingSetup(
            camera=cam,
            focal_mm=cam.resolve_focal(focal) if focal > 0 else focal_of(cam, photos),
            forward=FIELDS["forward"].value(self.parameterAsDouble(parameters, "FORWARD_OVERLAP", context)),
            side=FIELDS["side"].value(self.parameterAsDouble(parameters, "SIDE_OVERLAP", context)),
            long_side=LONG_SIDES[self.parameterAsEnum(parameters, "LONG_SIDE", context)],
        )

    def _home_ground(self, parameters, context, area, dem):
        if parameters.get("HOME_ALT_M") not in (None, ""):
            return self.parameterAsDouble(parameters, "HOME_ALT_M", context)
        if parameters.get("HOME") in (None, ""):
            return None
        if dem is None:
            raise QgsProcessingException(
                "the take-off point places the photos over a DEM: give a 'Terrain model "
                "(DEM)' too, or its ground elevation"
            )
        pt = self.parameterAsPoint(parameters, "HOME", context, WGS84)
        x, y = area.xy([pt.x()], [pt.y()])
        return float(dem.sample_checked(x, y, area.utm_epsg, "take-off point")[0])

    def _process(self, parameters, context, feedback):
        from flightplan_gis.check import check_photos
        from flightplan_gis.check.layers import layers, summary
        from flightplan_gis.photos import read_photos

        folder = self.parameterAsFile(parameters, "PHOTOS_DIR", context)
        feedback.pushInfo(f"Reading the photos in {folder}")
        photos, skipped = read_photos(folder)
        for f, why in skipped:
            feedback.pushWarning(f"Skipped {f}: {why}")
        area = self._area(parameters, context, feedback)
        setup = self._check_setup(parameters, context, photos)
        dem = self._dem(parameters, context, area)
        home = self._home_ground(parameters, context, area, dem)
        given = parameters.get("CHECK_HEIGHT_M") not in (None, "")
        height = self.parameterAsDouble(parameters, "CHECK_HEIGHT_M", context) if given else None
        feedback.setProgress(30)
        result = check_photos(
            photos,
            area,
            setup,
            height,
            dem=dem,
            home_ground_m=home,
            crosshatch=self.parameterAsBool(parameters, "CROSSHATCH", context),
        )
        for f, why in result.dropped:
            feedback.pushWarning(f"Left out {f}: {why}")
        skipped = list(skipped) + list(result.dropped)
        height = result.planned_height_m
        if not given:
            feedback.pushInfo(f"Planned height taken as the photos' median: {height:.1f} m above ground")
        feedback.setProgress(70)
        feedback.pushInfo(f"Heights: {result.heights}")
        for w in result.warnings:
            feedback.pushWarning(w)
        s = summary(result, area, skipped)
        feedback.pushInfo(
            f"{s['photos']} photos, {s['usable']} usable ({s['too_high']} too high, {s['tilted']} "
            f"tilted, {s['blurred']} blurred); the promise kept on {s['promised_pct']:.2f} % of the "
            f"area; {s['gaps']} gap(s), {s['gap_m2']:,.0f} m²"
        )
        crs = QgsCoordinateReferenceSystem(f"EPSG:{area.utm_epsg}")
        lay = layers(result, area, skipped)
        out = {
            "OUTPUT_FOOTPRINTS": write_sink(
                self,
                parameters,
                context,
                "OUTPUT_FOOTPRINTS",
                lay["photo_footprints"],
                QgsWkbTypes.Polygon,
                crs,
                feedback,
            ),
            "OUTPUT_GAPS": write_sink(
                self, parameters, context, "OUTPUT_GAPS", lay["gaps"], QgsWkbTypes.Polygon, crs, feedback
            ),
        }
        from .styles import CHECK_STYLES, style_outputs

        style_outputs(context, out, area.name, CHECK_STYLES)
        if parameters.get("OUTPUT_REFLIGHT_DIR") not in (None, "") and result.gaps:
            out["OUTPUT_REFLIGHT_DIR"] = self._reflight(parameters, context, feedback, result, area, setup, height, dem)
        out.update(
            PHOTOS=s["photos"], USABLE=s["usable"], PROMISED_PCT=s["promised_pct"], GAPS=s["gaps"], GAP_M2=s["gap_m2"]
        )
        return out

    def _reflight(self, parameters, context, feedback, result, area, setup, height, dem):
        """A plan over the gaps: the same camera, height and overlaps, over the DEM (strip mode)
        when one is given, from the take-off point when one is given."""
        from flightplan_gis.check import reflight_area
        from flightplan_gis.export import mission_formats, write_outputs
        from flightplan_gis.plan import PlanSettings, plan_survey

        path = self.parameterAsString(parameters, "OUTPUT_REFLIGHT_DIR", context)
        home = None
        if parameters.get("HOME") not in (None, ""):
            pt = self.parameterAsPoint(parameters, "HOME", context, WGS84)
            home = (pt.x(), pt.y())
        settings = PlanSettings(
            height_m=height,
            long_side=setup.long_side,
            dem=dem,
            home_lonlat=home,
            crosshatch=self.parameterAsBool(parameters, "CROSSHATCH", context),
        )
        again = plan_survey(reflight_area(result, area), setup, settings, cancelled=feedback.isCanceled)
        # the command line's rule: every mission format this reflight can be written to, and why not WPML
        fmts, notes = mission_formats(
            again, [Format.QGC, Format.WPL, Format.LITCHI, Format.CSV, Format.WPML], None, every=True
        )
        for note in notes:
            feedback.pushWarning(f"Reflight: {note}")
        files = write_outputs(again, path, fmts, cancelled=feedback.isCanceled)
        feedback.pushInfo(
            f"Reflight: {again.images} images on {again.strips} strips, "
            f"{again.flight_time_s / 60:.1f} min; wrote " + ", ".join(f.name for f in files)
        )
        return path
