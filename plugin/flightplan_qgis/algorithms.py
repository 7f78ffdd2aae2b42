"""Processing algorithms: thin adapters that convert QGIS layers to the library's geometry
(WKB) and the library's results back to layers. No planning happens here."""

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsCoordinateTransform,
    QgsFeature,
    QgsFeatureRequest,
    QgsFeatureSink,
    QgsField,
    QgsFields,
    QgsGeometry,
    QgsProcessing,
    QgsProcessingAlgorithm,
    QgsProcessingException,
    QgsProcessingFeatureSource,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterCrs,
    QgsProcessingParameterDefinition,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFile,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterNumber,
    QgsProcessingParameterPoint,
    QgsProcessingParameterRasterLayer,
    QgsProcessingParameterString,
    QgsWkbTypes,
)
from qgis.PyQt.QtCore import QVariant

from flightplan_gis.choices import SENSOR_SIDES, AltFrame, Firmware, LongSide, TerrainMode
from flightplan_gis.fields import FIELDS, Shell, render

# the library's choices, in its order (the dialog keeps them by index)
LONG_SIDES = list(SENSOR_SIDES)
PLAN_LONG_SIDES = list(LongSide.words())  # auto: the faster of the two (the CLI's default)
TERRAIN_MODES = list(TerrainMode.words())
ALT_FRAMES = list(AltFrame.words())
FIRMWARES = list(Firmware.words())
DRONES = ["m3e", "m3m", "m30", "m30t", "m300", "m350"]  # flightplan_gis.camera.DJI_AIRCRAFT
MISSION_FORMATS = ["qgc", "wpl", "litchi", "wpml", "csv", "kml", "kmz"]  # without QGIS's GeoPackage: the sinks are it
DEFAULT_FORMATS = [MISSION_FORMATS.index(f) for f in ("qgc", "wpl", "litchi", "wpml")]
WGS84 = QgsCoordinateReferenceSystem("EPSG:4326")
DEFAULT_HEIGHT_M = 60.0  # the dialog's flying height: a common mapping height, below the 120 m limits


def camera_names():
    from flightplan_gis.camera import CameraDatabase

    return CameraDatabase.load().names()


#: The dialogs' default camera: a fixed-lens survey drone, so that a dialog runs on its defaults.
DEFAULT_CAMERA = "DJI Mavic 3 Enterprise"


def camera_parameter(name, description, cameras, default=None):
    """A camera list whose value is the camera's name (static strings), so a saved model or
    script keeps its camera when cameras are added to the database."""
    default = default or (DEFAULT_CAMERA if DEFAULT_CAMERA in cameras else cameras[0])
    return QgsProcessingParameterEnum(name, description, options=cameras, defaultValue=default, usesStaticStrings=True)


def focal_parameter():
    """The lens's focal length; 0 takes a fixed-lens camera's own lens."""
    return field_parameter("focal_mm", 0.0, label="Focal length (mm; 0 = the camera's fixed lens)", low=0.0)


def field_parameter(name, default=None, optional=False, label=None, low=None, param=None):
    """The dialog's number parameter of the library's field ``name``
    (:mod:`flightplan_gis.fields`): its parameter name, label with the unit, range and
    default, as the command line's option has them. ``low`` lowers the range's floor for a
    value the dialog reads as "the default" (0); ``param`` names a parameter of another
    meaning of the same field (the check's planned height)."""
    f = FIELDS[name]
    kw = {}
    if f.high is not None:
        kw["maxValue"] = f.high
    value = f.default if default is None else default
    return QgsProcessingParameterNumber(
        param or f.param,
        label or f.dialog_label,
        QgsProcessingParameterNumber.Double,
        value,
        optional=optional,
        minValue=f.low if low is None else low,
        **kw,
    )


def in_dialog_words(text: str) -> str:
    """A library message with each option named as this dialog names it."""
    return render(text, Shell.DIALOG)


def source_to_wgs84(source, context, feedback=None, kind="polygon"):
    """A feature source's geometries (``kind`` for the message) as one shapely geometry in
    EPSG:4326 (via WKB)."""
    import shapely

    xform = QgsCoordinateTransform(source.sourceCrs(), WGS84, context.transformContext())
    geoms = []
    # the library says what is wrong with an invalid polygon; QGIS 3.22's own validity check
    # of a processing source can crash QGIS on the next run, so it is skipped here
    if isinstance(source, QgsProcessingFeatureSource):
        features = source.getFeatures(QgsFeatureRequest(), QgsProcessingFeatureSource.FlagSkipGeometryValidityChecks)
    else:
        features = source.getFeatures()
    for feat in features:
        if feedback is not None and feedback.isCanceled():
            from flightplan_gis.errors import Cancelled

            raise Cancelled("cancelled while reading the layer")
        g = QgsGeometry(feat.geometry())
        if g.isNull() or g.isEmpty():
            continue
        g.transform(xform)
        geoms.append(shapely.from_wkb(bytes(g.asWkb())))
    if not geoms:
        raise QgsProcessingException(f"the input layer has no {kind} features (or none are selected)")
    return shapely.union_all(geoms) if len(geoms) > 1 else geoms[0]


def write_sink(alg, parameters, context, name, layer, wkb_type, crs, feedback=None, xform=None):
    """One of the library's layers (flightplan_gis.export.layers: numpy columns and shapely
    geometries, no geopandas) into a Processing feature sink, in one addFeatures call."""
    import shapely

    geo = layer.geometry is not None and wkb_type != QgsWkbTypes.NoGeometry
    fields = QgsFields()
    for col, values in layer.columns.items():
        kind = values.dtype.kind
        qtype = QVariant.Int if kind in "iu" else QVariant.Double if kind == "f" else QVariant.String
        fields.append(QgsField(col, qtype))
    sink, dest = alg.parameterAsSink(parameters, name, context, fields, wkb_type, crs)
    if sink is None:
        raise QgsProcessingException(alg.invalidSinkError(parameters, name))
    wkbs = shapely.to_wkb(layer.geometry, output_dimension=3) if geo else None
    multi = geo and QgsWkbTypes.isMultiType(wkb_type)
    rows = zip(*(v.tolist() for v in layer.columns.values()))
    features = []
    for i, attrs in enumerate(rows):
        if feedback is not None and i % 10000 == 0 and feedback.isCanceled():
            from flightplan_gis.errors import Cancelled

            raise Cancelled("cancelled while writing the outputs")
        f = QgsFeature(fields)
        if geo:
            g = QgsGeometry()
            g.fromWkb(wkbs[i])
            if xform is not None:
                g.transform(xform)
            if multi:
                g.convertToMultiType()
            f.setGeometry(g)
        f.setAttributes(list(attrs))
        features.append(f)
    sink.addFeatures(features, QgsFeatureSink.FastInsert)
    return dest


#: What each parameter means, shown as its help in the dialog (the others show their label).
HELP = {
    "INPUT": "The survey area: polygons in any CRS, holes kept; several features are planned as their union.",
    "REPAIR": "Repair an invalid polygon (a self-intersection, a bow-tie) instead of refusing it; the repair "
    "never adds area and never drops a hole.",
    "CAMERA": "The camera body, from the plugin's camera database (sensor size, image size, lenses); saved "
    "models and scripts keep it by its name.",
    "FOCAL_MM": "The lens's focal length in millimetres; 0 takes a fixed-lens camera's own lens.",
    "EPOCH_S": "The time between two photos (s); it sets the top speed. 0: 2 s, or the camera's own shortest "
    "interval where that is longer.",
    "LONG_SIDE": "Which sensor side lies along the strip: auto plans both and keeps the faster.",
    "HEIGHT_M": "Flying height above the ground (m); a ground pixel size, when given, sets the height instead.",
    "GSD_CM": "The ground pixel size to reach (cm); when given, the height follows from it and 'Flying height' "
    "is not used.",
    "AZIMUTH": "The strips' direction from true north (degrees); blank: the fastest direction.",
    "NO_FLY": "Polygons the flight path never enters; photos inside them are dropped and reported.",
    "CROSSHATCH": "Fly a second pass at 90 degrees (for 3D models of buildings and cliffs).",
    "HOME": "The take-off and landing point; blank: the start of the first strip.",
    "ENDURANCE_MIN": "Battery endurance (min): the plan is split into flights that each fit one battery. "
    "Blank: the rated flight time of the aircraft a built-in camera flies on (a Mavic 3 Enterprise's 45 min); "
    "a camera without one is flown as one flight, with a warning when it is long.",
    "DEM": "A terrain model (any CRS): heights above the real ground, and the overlap kept on it.",
    "TERRAIN": "With a DEM: one altitude a strip (strip) or follow the terrain along each strip (follow).",
    "ALT_FRAME": "Altitudes of the .plan and WPL missions: above home, AMSL (needs a DEM) or above the terrain.",
    "DRONE": "The DJI aircraft of the WPML mission, for a camera that flies on several.",
    "OUTPUT_MISSION_DIR": "A folder for the mission files; nothing is written there when left empty.",
    "MISSION_FORMATS": "The files to write into the mission folder: QGroundControl .plan, Mission Planner WPL, "
    "Litchi CSV, DJI WPML, the station list, KML/KMZ (KML needs simplekml).",
    "CAMERA_NAME": "A camera's name as `flightplan cameras` lists it, for one not in the list (from your own "
    "camera file); it overrides the list.",
    "CAMERAS_FILE": "A TOML file of your own cameras (the layout of the shipped database); use their names in "
    "'Camera by name'.",
    "OUTPUT_REPORT_DIR": "The folder for NAME_report.html and NAME_report.pdf.",
    "OUTPUT_AREA": "The survey area as planned (holes kept, after any repair), loaded above the footprints so "
    "its outline stays visible.",
    "OUTPUT_CRS": "The CRS of the output layers; blank: the plan's UTM zone (lengths and areas measure right).",
}

#: The plugin's documentation, shipped in the ZIP.
README = __import__("os").path.join(__import__("os").path.dirname(__file__), "README.md")


class BaseAlgorithm(QgsProcessingAlgorithm):
    def tr(self, text):
        from qgis.PyQt.QtCore import QCoreApplication

        return QCoreApplication.translate("FlightPlanGIS", text)

    #: help texts of this algorithm's own, over HELP's
    own_help: dict[str, str] = {}

    def addParameter(self, param, createOutput=True):  # noqa: N802 - every parameter gets its help
        name = param.name()
        field = next((f for f in FIELDS.values() if f.param == name), None)
        text = (
            self.own_help.get(name)
            or HELP.get(name)
            or (field.help[0].upper() + field.help[1:] + "." if field and field.help else param.description())
        )
        param.setHelp(self.tr(text))
        return super().addParameter(param, createOutput)

    def helpUrl(self):  # noqa: N802
        from qgis.PyQt.QtCore import QUrl

        return QUrl.fromLocalFile(README).toString() + "#the-qgis-plugin"

    def group(self):
        return self.tr("Flight planning")

    def groupId(self):  # noqa: N802
        return "flightplanning"

    def createInstance(self):  # noqa: N802
        return type(self)()

    def _imaging_params(self, with_epoch=True, auto_side=False):
        self._long_sides = PLAN_LONG_SIDES if auto_side else LONG_SIDES
        self.addParameter(camera_parameter("CAMERA", "Camera", self._cameras))
        for prm in (
            QgsProcessingParameterString(
                "CAMERA_NAME", "Camera by name (overrides the list; for saved models)", optional=True
            ),
            QgsProcessingParameterFile(
                "CAMERAS_FILE", "Your own camera file (TOML, as flightplan --cameras)", extension="toml", optional=True
            ),
        ):
            prm.setFlags(prm.flags() | QgsProcessingParameterDefinition.FlagAdvanced)
            self.addParameter(prm)
        self.addParameter(focal_parameter())
        self.addParameter(field_parameter("forward"))
        self.addParameter(field_parameter("side"))
        if with_epoch:
            self.addParameter(
                field_parameter(
                    "epoch_s", 0.0, label="Trigger interval (s; 0 = 2 s, or the camera's shortest interval)", low=0.0
                )
            )
        self.addParameter(
            QgsProcessingParameterEnum(
                "LONG_SIDE", "Sensor side along the strip", options=self._long_sides, defaultValue=0
            )
        )

    def _long_side(self, parameters, context) -> str:
        return self._long_sides[self.parameterAsEnum(parameters, "LONG_SIDE", context)]

    def _setup(self, parameters, context):
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.setup import ImagingSetup

        extra = (
            self.parameterAsFile(parameters, "CAMERAS_FILE", context)
            if self.parameterDefinition("CAMERAS_FILE")
            else ""
        )
        db = CameraDatabase.load(extra_files=[extra] if extra else None)
        by_name = (
            self.parameterAsString(parameters, "CAMERA_NAME", context)
            if self.parameterDefinition("CAMERA_NAME")
            else ""
        )
        cam = db.get(by_name.strip() if by_name.strip() else self.parameterAsEnumString(parameters, "CAMERA", context))
        focal = self.parameterAsDouble(parameters, "FOCAL_MM", context)
        epoch = self.parameterAsDouble(parameters, "EPOCH_S", context) if self.parameterDefinition("EPOCH_S") else 0.0
        return ImagingSetup(
            camera=cam,
            focal_mm=cam.resolve_focal(focal if focal > 0 else None),
            forward=FIELDS["forward"].value(self.parameterAsDouble(parameters, "FORWARD_OVERLAP", context)),
            side=FIELDS["side"].value(self.parameterAsDouble(parameters, "SIDE_OVERLAP", context)),
            epoch_s=epoch if epoch > 0 else cam.default_interval_s,
            long_side="along"
            if self._long_side(parameters, context) == "auto"
            else self._long_side(parameters, context),
        )

    def _area(self, parameters, context, feedback):
        from flightplan_gis.area import SurveyArea

        source = self.parameterAsSource(parameters, "INPUT", context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, "INPUT"))
        name = getattr(source, "sourceName", lambda: "area")() or "area"
        repair = self.parameterAsBool(parameters, "REPAIR", context) if self.parameterDefinition("REPAIR") else False
        return SurveyArea.from_geometry(source_to_wgs84(source, context, feedback), name=_safe(name), repair=repair)

    def _dem(self, parameters, context, area, margin_m=None):
        """The DEM under the area (and ``margin_m`` around it, the library's default without
        one), read with GDAL (QGIS's own) into the library's Dem."""
        layer = self.parameterAsRasterLayer(parameters, "DEM", context)
        if layer is None:
            return None
        from osgeo import gdal

        from flightplan_gis.errors import TerrainError
        from flightplan_gis.terrain import Dem

        path = layer.source()
        ds = gdal.Open(path)
        if ds is None:
            raise TerrainError(f"cannot read the DEM {path}")
        wkt = ds.GetProjection()
        if not wkt:
            raise TerrainError(f"the DEM {path} has no CRS: assign one in its layer properties or with gdal_edit.py")
        g = ds.GetGeoTransform()
        full = (g[1], g[2], g[0], g[4], g[5], g[3])
        extra = {} if margin_m is None else {"margin_m": margin_m}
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


def _safe(name):
    keep = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in str(name))
    return keep.strip("_") or "area"


def run_translated(fn):
    """Turn the library's user errors into Processing errors (one line, no traceback), in the
    dialog's words."""
    from flightplan_gis.errors import FlightPlanError

    try:
        return fn()
    except FlightPlanError as exc:
        raise QgsProcessingException(exc.in_words(Shell.DIALOG)) from None


class PlanSurveyAlgorithm(BaseAlgorithm):
    def name(self):
        return "plan_survey"

    def displayName(self):  # noqa: N802
        return self.tr("Plan survey")

    def shortHelpString(self):  # noqa: N802
        return self.tr(
            "Plans a photogrammetric UAV survey over the input polygons: strips at the best azimuth, camera "
            "stations, footprints and flight lines (Wade 2014 method), keeping every point in 5 photos of a strip "
            "and 2 strips at 80/60 % overlap. Give a flying height or a ground pixel size; a DEM keeps the "
            "overlap on the real ground. Optionally writes missions for flight software into a folder.\n\n"
            "Example: the paddock sample with a Canon EOS 6D, 24 mm, at 30 m gives camera stations on 12 strips, "
            "their footprints and the flight line; with a mission folder, a .plan for QGroundControl too."
        )

    #: a corridor's plan: strips follow each leg of the centreline (no azimuth, no crosshatch)
    corridor = False

    def _area_inputs(self):
        self.addParameter(
            QgsProcessingParameterFeatureSource("INPUT", "Survey area (polygons)", [QgsProcessing.TypeVectorPolygon])
        )
        self.addParameter(
            QgsProcessingParameterBoolean(
                "REPAIR", "Repair invalid polygons (never adds area, never drops a hole)", False
            )
        )

    def _plan_inputs(self):
        """The plan's inputs, shared with the report."""
        self._area_inputs()
        self._imaging_params(auto_side=True)
        self.addParameter(field_parameter("height_m", DEFAULT_HEIGHT_M, optional=True))
        self.addParameter(
            field_parameter("gsd_m", optional=True, label="Ground pixel size (cm; when given, it sets the height)")
        )
        if not self.corridor:
            self.addParameter(
                field_parameter("azimuth_deg", optional=True, label="Strip azimuth from true north (deg; blank = best)")
            )
        self.addParameter(
            QgsProcessingParameterFeatureSource(
                "NO_FLY", "No-fly zones", [QgsProcessing.TypeVectorPolygon], optional=True
            )
        )
        if not self.corridor:
            self.addParameter(QgsProcessingParameterBoolean("CROSSHATCH", "Crosshatch (second pass at 90°)", False))
        self._flight_params()

    def initAlgorithm(self, config=None):  # noqa: N802
        self._cameras = camera_names()
        self._plan_inputs()
        self.addParameter(
            QgsProcessingParameterFeatureSink("OUTPUT_STATIONS", "Camera stations", QgsProcessing.TypeVectorPoint)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink("OUTPUT_FOOTPRINTS", "Footprints", QgsProcessing.TypeVectorPolygon)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink("OUTPUT_LINES", "Flight lines", QgsProcessing.TypeVectorLine)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink(
                "OUTPUT_AREA",
                "Survey area (as planned, in the output CRS)",
                QgsProcessing.TypeVectorPolygon,
                optional=True,
            )
        )
        self.addParameter(
            QgsProcessingParameterFolderDestination(
                "OUTPUT_MISSION_DIR", "Mission files folder", optional=True, createByDefault=False
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                "MISSION_FORMATS",
                "Mission files",
                options=MISSION_FORMATS,
                allowMultiple=True,
                defaultValue=DEFAULT_FORMATS,
                optional=True,
            )
        )
        self.addParameter(
            QgsProcessingParameterCrs("OUTPUT_CRS", "Output CRS (blank: the plan's UTM zone)", optional=True)
        )
        for key, desc in (
            ("IMAGES", "Images"),
            ("STRIPS", "Strips"),
            ("FLIGHT_TIME_MIN", "Flight time (min)"),
            ("GSD_CM_OUT", "Ground pixel size (cm)"),
            ("AZIMUTH_DEG", "Azimuth (deg)"),
        ):
            self.addOutput(QgsProcessingOutputNumber(key, desc))

    def _flight_params(self):
        """The flight, terrain and mission settings of ``flightplan plan`` (advanced)."""
        adv = []
        adv.append(
            QgsProcessingParameterPoint("HOME", "Take-off point (blank: the first strip's start)", optional=True)
        )
        adv.append(
            field_parameter(
                "endurance_min", optional=True, label="Battery endurance (min; blank: the aircraft's rated flight time)"
            )
        )
        for name in ("reserve", "max_speed_ms", "min_speed_ms", "turn_s", "turnaround_m"):
            adv.append(field_parameter(name))
        adv.append(QgsProcessingParameterRasterLayer("DEM", "Terrain model (DEM)", optional=True))
        adv.append(
            QgsProcessingParameterEnum("TERRAIN", "With a DEM: terrain mode", options=TERRAIN_MODES, defaultValue=0)
        )
        adv.append(field_parameter("terrain_tolerance_m"))
        adv.append(field_parameter("max_climb_ms"))
        adv.append(
            QgsProcessingParameterEnum(
                "ALT_FRAME", "Mission altitudes (.plan, WPL)", options=ALT_FRAMES, defaultValue=0
            )
        )
        adv.append(QgsProcessingParameterEnum("FIRMWARE", "Autopilot (.plan)", options=FIRMWARES, defaultValue=0))
        adv.append(QgsProcessingParameterBoolean("QGC_SURVEY", "QGroundControl survey item (.plan)", False))
        adv.append(
            QgsProcessingParameterEnum(
                "DRONE",
                "DJI aircraft (WPML; blank: the camera's only one)",
                options=DRONES,
                optional=True,
                allowMultiple=False,
            )
        )
        for prm in adv:
            prm.setFlags(prm.flags() | QgsProcessingParameterDefinition.FlagAdvanced)
            self.addParameter(prm)

    def _settings(self, parameters, context, feedback, area, setup):
        """PlanSettings from the dialog, as ``flightplan plan`` builds them from its options."""
        from flightplan_gis.plan import PlanSettings

        def number(name, optional=False):
            """An optional number left blank is None; the others take their defaults (also when
            a script leaves them out)."""
            value = parameters.get(name, self.parameterDefinition(name).defaultValue())
            if optional and value in (None, ""):
                return None
            return self.parameterAsDouble(parameters, name, context)

        height, gsd = number("HEIGHT_M", True), number("GSD_CM", True)
        az = None if self.corridor else number("AZIMUTH", True)
        if gsd is not None:  # the ground pixel size, when given, sets the height (the dialog's rule)
            height = None
            if feedback is not None:
                feedback.pushInfo(f"Ground pixel size {gsd:g} cm given: the height follows from it")
        no_fly = None
        nf_source = self.parameterAsSource(parameters, "NO_FLY", context)
        if nf_source is not None:
            no_fly = area.project(source_to_wgs84(nf_source, context, feedback))
        home = None
        if parameters.get("HOME") not in (None, ""):
            pt = self.parameterAsPoint(parameters, "HOME", context, WGS84)
            home = (pt.x(), pt.y())
        return PlanSettings(
            height_m=height,
            gsd_m=FIELDS["gsd_m"].value(gsd),
            azimuth_deg=az,
            no_fly=no_fly,
            long_side=self._long_side(parameters, context),
            crosshatch=False if self.corridor else self.parameterAsBool(parameters, "CROSSHATCH", context),
            corridor=getattr(self, "_corridor", None),
            home_lonlat=home,
            endurance_min=number("ENDURANCE_MIN", True),
            reserve=FIELDS["reserve"].value(number("RESERVE_PCT")),
            max_speed_ms=number("MAX_SPEED_MS"),
            min_speed_ms=number("MIN_SPEED_MS"),
            turn_s=number("TURN_TIME_S"),
            turnaround_m=number("TURNAROUND_M"),
            dem=self._dem(parameters, context, area, self._dem_margin(parameters, context, setup, height, gsd)),
            terrain=TERRAIN_MODES[self.parameterAsEnum(parameters, "TERRAIN", context)],
            terrain_tolerance_m=number("TERRAIN_TOLERANCE_M"),
            max_climb_ms=number("MAX_CLIMB_MS"),
        )

    def _dem_margin(self, parameters, context, setup, height, gsd):
        """The library's DEM margin for this plan (terrain.margin_for), as the command line reads it."""
        if self.parameterAsRasterLayer(parameters, "DEM", context) is None:
            return None
        from flightplan_gis.terrain import margin_for

        turnaround = self.parameterAsDouble(parameters, "TURNAROUND_M", context)
        gsd_m = gsd / 100.0 if gsd is not None else None
        return margin_for(setup, height, gsd_m, turnaround)

    def _mission(self, parameters, context):
        from flightplan_gis.export.common import MissionOptions

        drone = parameters.get("DRONE")
        return MissionOptions(
            drone=DRONES[self.parameterAsEnum(parameters, "DRONE", context)] if drone not in (None, "") else None,
            firmware=FIRMWARES[self.parameterAsEnum(parameters, "FIRMWARE", context)],
            qgc_survey=self.parameterAsBool(parameters, "QGC_SURVEY", context),
        )

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        return run_translated(lambda: self._process(parameters, context, feedback))

    def _process(self, parameters, context, feedback):
        from flightplan_gis.export import write_outputs
        from flightplan_gis.export.layers import layers as plan_layers
        from flightplan_gis.plan import plan_survey

        feedback.pushInfo("Reading the survey area")
        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        settings = self._settings(parameters, context, feedback, area, setup)
        feedback.setProgress(10)
        feedback.pushInfo("Laying out strips and camera stations")
        plan = plan_survey(
            area,
            setup,
            settings,
            progress=lambda stage, done, total: feedback.setProgress(10 + 30 * done / total),
            cancelled=feedback.isCanceled,
        )
        for w in plan.warnings:
            feedback.pushWarning(in_dialog_words(w))
        feedback.setProgress(40)
        from flightplan_gis.summary_text import summary_lines

        for line in summary_lines(
            plan, warnings=False, shell=Shell.DIALOG
        ):  # the command line's summary, its warnings above
            feedback.pushInfo(line)
        crs = QgsCoordinateReferenceSystem(f"EPSG:{plan.area.utm_epsg}")
        wanted = self.parameterAsCrs(parameters, "OUTPUT_CRS", context)
        xform = None
        if wanted.isValid() and wanted != crs:  # the library's UTM layers, turned by QGIS
            xform = QgsCoordinateTransform(crs, wanted, context.transformContext())
            crs = wanted
        layers = plan_layers(plan, "utm")
        out = {}
        out["OUTPUT_STATIONS"] = write_sink(
            self,
            parameters,
            context,
            "OUTPUT_STATIONS",
            layers["camera_stations"],
            QgsWkbTypes.PointZ,
            crs,
            feedback,
            xform,
        )
        feedback.setProgress(60)
        out["OUTPUT_FOOTPRINTS"] = write_sink(
            self,
            parameters,
            context,
            "OUTPUT_FOOTPRINTS",
            layers["footprints"],
            QgsWkbTypes.Polygon,
            crs,
            feedback,
            xform,
        )
        feedback.setProgress(80)
        out["OUTPUT_LINES"] = write_sink(
            self,
            parameters,
            context,
            "OUTPUT_LINES",
            layers["flight_lines"],
            QgsWkbTypes.LineStringZ,
            crs,
            feedback,
            xform,
        )
        if parameters.get("OUTPUT_AREA") not in (None, ""):
            out["OUTPUT_AREA"] = write_sink(
                self,
                parameters,
                context,
                "OUTPUT_AREA",
                layers["survey_area"],
                QgsWkbTypes.MultiPolygon,
                crs,
                feedback,
                xform,
            )
        from .styles import style_outputs

        style_outputs(context, out, plan.area.name)
        folder = parameters.get("OUTPUT_MISSION_DIR")
        if folder not in (None, ""):
            from flightplan_gis.export import mission_formats, parse_formats

            path = self.parameterAsString(parameters, "OUTPUT_MISSION_DIR", context)
            chosen = self.parameterAsEnums(parameters, "MISSION_FORMATS", context)
            fmts = parse_formats(",".join(MISSION_FORMATS[i] for i in chosen) or "qgc,wpl,litchi,wpml")
            mission = self._mission(parameters, context)
            # the command line's rule: the default formats leave out what this plan cannot be
            # written to, with a note; a format chosen by hand that cannot carry it is an error
            defaults = parameters.get("MISSION_FORMATS") in (None, "", []) or sorted(chosen) == DEFAULT_FORMATS
            fmts, notes = mission_formats(plan, fmts, mission.drone, every=defaults)
            for note in notes:
                feedback.pushWarning(in_dialog_words(note[0].upper() + note[1:]))
            files = write_outputs(
                plan,
                path,
                fmts,
                cancelled=feedback.isCanceled,
                alt_frame=ALT_FRAMES[self.parameterAsEnum(parameters, "ALT_FRAME", context)],
                mission=mission,
            )
            feedback.pushInfo("Wrote " + ", ".join(f.name for f in files))
            out["OUTPUT_MISSION_DIR"] = path
        feedback.setProgress(100)
        s = plan.summary()  # the library's typed summary, as the CLI's --json prints it
        out.update(
            IMAGES=s.images,
            STRIPS=s.strips,
            FLIGHT_TIME_MIN=s.flight_time_min,
            GSD_CM_OUT=s.gsd_cm,
            AZIMUTH_DEG=s.azimuth_deg,
        )
        return out


class SurveyReportAlgorithm(PlanSurveyAlgorithm):
    """The survey report (HTML and PDF) of the plan the dialog describes."""

    def name(self):
        return "survey_report"

    def displayName(self):  # noqa: N802
        return self.tr("Survey report")

    def shortHelpString(self):  # noqa: N802
        return self.tr(
            "Plans the survey as 'Plan survey' does and writes its report: map, summary, options table, "
            "camera settings, georeferencing budget and assumptions, as HTML and PDF (needs matplotlib)."
        )

    def initAlgorithm(self, config=None):  # noqa: N802
        self._cameras = camera_names()
        self._plan_inputs()
        self.addParameter(QgsProcessingParameterFolderDestination("OUTPUT_REPORT_DIR", "Report folder"))

    def _process(self, parameters, context, feedback):
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            raise QgsProcessingException("the survey report needs matplotlib in QGIS's Python") from None
        from flightplan_gis.plan import plan_survey
        from flightplan_gis.report import write_report

        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        plan = plan_survey(
            area,
            setup,
            self._settings(parameters, context, feedback, area, setup),
            cancelled=feedback.isCanceled,
        )
        for w in plan.warnings:
            feedback.pushWarning(in_dialog_words(w))
        folder = self.parameterAsString(parameters, "OUTPUT_REPORT_DIR", context)
        files = write_report(plan, folder)
        feedback.pushInfo("Wrote " + ", ".join(f.name for f in files))
        return {"OUTPUT_REPORT_DIR": folder}


class PlanCorridorAlgorithm(PlanSurveyAlgorithm):
    """'Plan survey' along a centreline: a line layer and a width (flightplan_gis.corridor)."""

    corridor = True
    own_help = {
        "INPUT": "The corridor's centreline: one line in any CRS (pieces that meet end to end are joined); "
        "selected features only, when any are selected."
    }

    def name(self):
        return "plan_corridor"

    def displayName(self):  # noqa: N802
        return self.tr("Plan corridor survey")

    def shortHelpString(self):  # noqa: N802
        return self.tr(
            "Plans a corridor survey (a road, river, pipeline or power line) from its centreline and a width: "
            "the corridor is shared between the centreline's straight legs, each flown with strips parallel to "
            "it, the offset lines in order, and the overlap promise kept on each leg's share through every bend. "
            "The outputs are those of 'Plan survey'.\n\n"
            "Example: a 2.3 km road centreline and a width of 80 m with a Mavic 3 Enterprise at 80 m gives "
            "2 offset lines of about 300 camera stations."
        )

    def _area_inputs(self):
        self.addParameter(
            QgsProcessingParameterFeatureSource(
                "INPUT", "Corridor centreline (one line)", [QgsProcessing.TypeVectorLine]
            )
        )
        self.addParameter(field_parameter("corridor_width_m", 60.0))

    def _area(self, parameters, context, feedback):
        import shapely

        from flightplan_gis.corridor import corridor_area

        source = self.parameterAsSource(parameters, "INPUT", context)
        if source is None:
            raise QgsProcessingException(self.invalidSourceError(parameters, "INPUT"))
        name = getattr(source, "sourceName", lambda: "corridor")() or "corridor"
        line = shapely.line_merge(source_to_wgs84(source, context, feedback, kind="line"))
        if line.geom_type != "LineString":
            raise QgsProcessingException(
                f"the centreline is {len(shapely.get_parts(line))} separate lines; a corridor follows one: "
                "join them, or select one"
            )
        width = self.parameterAsDouble(parameters, "CORRIDOR_WIDTH_M", context)
        area, self._corridor = corridor_area(line, width, _safe(name))
        return area


class FlightOptionsAlgorithm(BaseAlgorithm):
    def name(self):
        return "flight_options"

    def displayName(self):  # noqa: N802
        return "Flight options table (WADE_flight2014)"

    def shortHelpString(self):  # noqa: N802
        return (
            "The WADE_flight2014 options table for the layer's area: eight flying heights side by side with "
            "GSD, footprint, base, strips, images, accuracies, speed, shutter and flight time."
        )

    def initAlgorithm(self, config=None):  # noqa: N802
        self._cameras = camera_names()
        self.addParameter(
            QgsProcessingParameterFeatureSource("INPUT", "Survey area (polygons)", [QgsProcessing.TypeVectorPolygon])
        )
        self._imaging_params()
        self.addParameter(
            QgsProcessingParameterNumber(
                "MIN_HEIGHT_M", "Lowest flying height (m)", QgsProcessingParameterNumber.Double, 20.0, minValue=0.1
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                "STEP_M", "Height step (m)", QgsProcessingParameterNumber.Double, 5.0, minValue=0.1
            )
        )
        self.addParameter(
            QgsProcessingParameterNumber(
                "COUNT", "Number of heights", QgsProcessingParameterNumber.Integer, 8, minValue=1, maxValue=100
            )
        )
        self.addParameter(QgsProcessingParameterFeatureSink("OUTPUT", "Options table", QgsProcessing.TypeVector))
        self.addParameter(
            QgsProcessingParameterFileDestination(
                "OUTPUT_HTML", "Options table (HTML)", "HTML files (*.html)", optional=True, createByDefault=False
            )
        )

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        return run_translated(lambda: self._process(parameters, context, feedback))

    def _process(self, parameters, context, feedback):
        import numpy as np

        from flightplan_gis.atomic import atomic_write_text
        from flightplan_gis.export.layers import Layer
        from flightplan_gis.options import to_html
        from flightplan_gis.plan import area_options

        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        table = area_options(
            area,
            setup,
            self.parameterAsDouble(parameters, "MIN_HEIGHT_M", context),
            self.parameterAsDouble(parameters, "STEP_M", context),
            self.parameterAsInt(parameters, "COUNT", context),
        )
        rows = list(table.rows)
        columns = {k: np.array([r[k] for r in rows]) for k in rows[0]}
        out = {
            "OUTPUT": write_sink(
                self,
                parameters,
                context,
                "OUTPUT",
                Layer("options", columns, None, None, None, "the options table"),
                QgsWkbTypes.NoGeometry,
                QgsCoordinateReferenceSystem(),
                feedback,
            )
        }
        if parameters.get("OUTPUT_HTML") not in (None, ""):
            path = self.parameterAsFileOutput(parameters, "OUTPUT_HTML", context)
            atomic_write_text(path, to_html(table, f"Flight options: {area.name}"))
            out["OUTPUT_HTML"] = path
        return out


class GeorefBudgetAlgorithm(BaseAlgorithm):
    def name(self):
        return "georef_budget"

    def displayName(self):  # noqa: N802
        return "Direct georeferencing budget"

    def shortHelpString(self):  # noqa: N802
        return (
            "Ground error of each direct georeferencing term (GNSS position, roll/pitch, yaw at the image "
            "corner, time synchronisation) and combined, horizontal and vertical, in metres (1 sigma)."
        )

    def initAlgorithm(self, config=None):  # noqa: N802
        self._cameras = camera_names()
        for key, desc, default in (
            ("HEIGHT_M", "Flying height above ground (m)", 50.0),
            ("SPEED_MS", "Ground speed (m/s)", 5.0),
            ("GNSS_H_M", "GNSS horizontal sigma (m)", 0.02),
            ("GNSS_V_M", "GNSS vertical sigma (m)", 0.03),
            ("ROLL_PITCH_DEG", "Roll/pitch sigma (deg)", 0.05),
            ("YAW_DEG", "Yaw sigma (deg)", 0.1),
            ("SYNC_MS", "Time synchronisation error (ms)", 1.0),
        ):
            self.addParameter(
                QgsProcessingParameterNumber(key, desc, QgsProcessingParameterNumber.Double, default, minValue=0.0)
            )
        self.addParameter(camera_parameter("CAMERA", "Camera (for the footprint)", self._cameras))
        self.addParameter(focal_parameter())
        self.addParameter(
            QgsProcessingParameterFileDestination(
                "OUTPUT_HTML", "Budget (HTML)", "HTML files (*.html)", optional=True, createByDefault=False
            )
        )
        for key in ("POSITION_M", "TILT_M", "YAW_M", "SYNC_M", "HORIZONTAL_M", "VERTICAL_M"):
            self.addOutput(QgsProcessingOutputNumber(key, key.lower()))

    def processAlgorithm(self, parameters, context, feedback):  # noqa: N802
        return run_translated(lambda: self._process(parameters, context, feedback))

    def _process(self, parameters, context, feedback):
        from flightplan_gis import georef
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.setup import ImagingSetup

        v = {
            k: self.parameterAsDouble(parameters, k, context)
            for k in ("HEIGHT_M", "SPEED_MS", "GNSS_H_M", "GNSS_V_M", "ROLL_PITCH_DEG", "YAW_DEG", "SYNC_MS")
        }
        cam = CameraDatabase.load().get(self.parameterAsEnumString(parameters, "CAMERA", context))
        focal = self.parameterAsDouble(parameters, "FOCAL_MM", context)
        setup = ImagingSetup(cam, cam.resolve_focal(focal if focal > 0 else None))
        corner = float(setup.at(v["HEIGHT_M"]).footprint_diagonal_half_m)
        b = georef.budget(
            v["HEIGHT_M"],
            v["SPEED_MS"],
            v["GNSS_H_M"],
            v["GNSS_V_M"],
            v["ROLL_PITCH_DEG"],
            v["YAW_DEG"],
            v["SYNC_MS"] / 1000.0,
            corner,
        )
        out = {
            "POSITION_M": b.position_m,
            "TILT_M": b.tilt_m,
            "YAW_M": b.yaw_m,
            "SYNC_M": b.sync_m,
            "HORIZONTAL_M": b.horizontal_m,
            "VERTICAL_M": b.vertical_m,
        }
        for k, val in out.items():
            feedback.pushInfo(f"{k.lower()}: {val:.4f} m")
        path = parameters.get("OUTPUT_HTML")
        if path not in (None, ""):
            from flightplan_gis.atomic import atomic_write_text

            path = self.parameterAsFileOutput(parameters, "OUTPUT_HTML", context)
            rows = "".join(f"<tr><td>{k.lower()}</td><td>{val:.4f}</td></tr>" for k, val in out.items())
            atomic_write_text(
                path,
                "<html><body><h1>Direct georeferencing budget (1 sigma, m)</h1>"
                f"<table border=1>{rows}</table></body></html>",
            )
            out["OUTPUT_HTML"] = path
        return out
