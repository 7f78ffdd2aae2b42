"""*Plan survey* (``flightplan:plan_survey``): the library's plan as layers and mission files."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal, overload

from qgis.core import (
    QgsCoordinateReferenceSystem,
    QgsCoordinateTransform,
    QgsProcessingOutputNumber,
    QgsProcessingParameterBoolean,
    QgsProcessingParameterCrs,
    QgsProcessingParameterEnum,
    QgsProcessingParameterFeatureSink,
    QgsProcessingParameterFeatureSource,
    QgsProcessingParameterFolderDestination,
    QgsProcessingParameterPoint,
    QgsProcessingParameterRasterLayer,
    QgsProcessingParameterString,
)

from flightplan_gis.fields import FIELDS, Shell

from .base import (
    AIRFRAMES,
    ALT_FRAMES,
    DEFAULT_FORMATS,
    DEFAULT_HEIGHT_M,
    DRONES,
    FIRMWARES,
    MISSION_FORMATS,
    TERRAIN_MODES,
    BaseAlgorithm,
    camera_names,
    cancellable,
    field_parameter,
    field_value,
    in_dialog_words,
    param_name,
)
from .compat import (
    ADVANCED,
    TYPE_VECTOR_LINE,
    TYPE_VECTOR_POINT,
    TYPE_VECTOR_POLYGON,
    WKB_LINESTRING_Z,
    WKB_MULTIPOLYGON,
    WKB_POINT,
    WKB_POINT_Z,
    WKB_POLYGON,
)
from .i18n import tr_options
from .qgis_io import WGS84, Sinks, source_to_wgs84

if TYPE_CHECKING:
    from pathlib import Path

    from qgis.core import QgsProcessingContext, QgsProcessingFeedback, QgsProcessingParameterDefinition

    from flightplan_gis.area import SurveyArea
    from flightplan_gis.export.common import MissionOptions
    from flightplan_gis.imaging import ImagingSetup
    from flightplan_gis.model import FlightPlan, PlanSettings
    from flightplan_gis.wind import Wind


class PlanSurveyAlgorithm(BaseAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    AZIMUTH_DEG = "AZIMUTH_DEG"
    FIRMWARE = "FIRMWARE"
    FLIGHT_TIME_MIN = "FLIGHT_TIME_MIN"
    GSD_CM_OUT = "GSD_CM_OUT"
    IMAGES = "IMAGES"
    MAX_CLIMB_MS = param_name("max_climb_ms")
    MAX_SPEED_MS = param_name("max_speed_ms")
    MIN_SPEED_MS = param_name("min_speed_ms")
    OUTPUT_LINES = "OUTPUT_LINES"
    OUTPUT_STATIONS = "OUTPUT_STATIONS"
    POSITION_ERROR_M = param_name("position_error_m")
    QGC_SURVEY = "QGC_SURVEY"
    RESERVE_PCT = param_name("reserve")
    STRIPS = "STRIPS"
    TERRAIN_TOLERANCE_M = param_name("terrain_tolerance_m")
    TURNAROUND_M = param_name("turnaround_m")
    OUTSIDE_WEIGHT = param_name("outside_weight")
    TURN_TIME_S = param_name("turn_s")
    WIND = param_name("wind")
    GCPS = param_name("gcps")
    OUTPUT_GCPS = "OUTPUT_GCPS"
    AIRFRAME = param_name("airframe")
    MAX_WIND_MS = param_name("max_wind_ms")
    MAX_AIRSPEED_MS = param_name("max_airspeed_ms")

    def name(self) -> str:
        return "plan_survey"

    def displayName(self) -> str:
        return self.tr("Plan survey")

    def shortHelpString(self) -> str:
        return self.tr(
            "Plans a photogrammetric UAV survey over the input polygons: strips at the best azimuth, camera "
            "stations, footprints and flight lines (Wade 2014 method), keeping every point in 5 photos of a strip "
            "and 2 strips at 80/60 % overlap. Give a flying height or a ground pixel size; a DEM keeps the "
            "overlap on the real ground. Optionally writes missions for flight software into a folder.\n\n"
            "Example: the paddock sample with a Canon EOS 6D, 24 mm, at 30 m gives 1,265 camera stations on 27 "
            "strips, their footprints and the flight line; with a mission folder, a .plan for QGroundControl too."
        )

    #: a corridor's plan: strips follow each leg of the centreline (no azimuth, no crosshatch)
    corridor = False

    def _area_inputs(self) -> None:
        self.addParameter(
            QgsProcessingParameterFeatureSource(self.INPUT, self.tr("Survey area (polygons)"), [TYPE_VECTOR_POLYGON])
        )
        self.addParameter(QgsProcessingParameterBoolean(self.REPAIR, self.tr("Repair invalid polygons"), False))

    def _plan_inputs(self) -> None:
        """The plan's inputs, shared with the report."""
        self._area_inputs()
        self._imaging_params(auto_side=True)
        self.addParameter(field_parameter("height_m", DEFAULT_HEIGHT_M, optional=True))
        self.addParameter(
            field_parameter("gsd_m", optional=True, label=self.tr("Ground pixel size (cm; overrides the height)"))
        )
        if not self.corridor:
            self.addParameter(
                field_parameter("azimuth_deg", optional=True, label=self.tr("Strip azimuth (deg; blank = the fastest)"))
            )
        self.addParameter(
            QgsProcessingParameterFeatureSource(
                self.NO_FLY, self.tr("No-fly zones"), [TYPE_VECTOR_POLYGON], optional=True
            )
        )
        self.addParameter(
            QgsProcessingParameterBoolean(self.STAY_INSIDE, self.tr("Stay inside the area (no photo outside)"), False)
        )
        if not self.corridor:
            self.addParameter(
                QgsProcessingParameterBoolean(self.CROSSHATCH, self.tr("Crosshatch (second pass at 90°)"), False)
            )
            self.addParameter(
                QgsProcessingParameterBoolean(
                    self.DENSE_ENDS, self.tr("Dense line ends (less flown outside the area)"), True
                )
            )
        self._flight_params()

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        self._cameras = camera_names()
        self._plan_inputs()
        self.addParameter(
            QgsProcessingParameterFeatureSink(self.OUTPUT_STATIONS, self.tr("Camera stations"), TYPE_VECTOR_POINT)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink(self.OUTPUT_FOOTPRINTS, self.tr("Footprints"), TYPE_VECTOR_POLYGON)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink(self.OUTPUT_LINES, self.tr("Flight lines"), TYPE_VECTOR_LINE)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink(
                self.OUTPUT_AREA,
                self.tr("Survey area (as planned, in the output CRS)"),
                TYPE_VECTOR_POLYGON,
                optional=True,
            )
        )
        self.addParameter(
            QgsProcessingParameterString(self.GCPS, self.tr("Ground control points (auto or a count)"), optional=True)
        )
        self.addParameter(
            QgsProcessingParameterFeatureSink(
                self.OUTPUT_GCPS,
                self.tr("Ground control points and checkpoints"),
                TYPE_VECTOR_POINT,
                optional=True,
                createByDefault=False,
            )
        )
        self.addParameter(
            QgsProcessingParameterFolderDestination(
                self.OUTPUT_MISSION_DIR, self.tr("Mission files folder"), optional=True, createByDefault=False
            )
        )
        self.addParameter(
            QgsProcessingParameterEnum(
                self.MISSION_FORMATS,
                self.tr("Mission files"),
                options=tr_options(f.value for f in MISSION_FORMATS),
                allowMultiple=True,
                defaultValue=DEFAULT_FORMATS,
                optional=True,
            )
        )
        self.addParameter(
            QgsProcessingParameterCrs(
                self.OUTPUT_CRS, self.tr("Output CRS (blank: the plan's UTM zone)"), optional=True
            )
        )
        for key, desc in (
            (self.IMAGES, self.tr("Images")),
            (self.STRIPS, self.tr("Strips")),
            (self.FLIGHT_TIME_MIN, self.tr("Flight time (min)")),
            (self.GSD_CM_OUT, self.tr("Ground pixel size (cm)")),
            (self.AZIMUTH_DEG, self.tr("Azimuth (deg)")),
        ):
            self.addOutput(QgsProcessingOutputNumber(key, desc))

    def _flight_params(self) -> None:
        """The flight, terrain and mission settings of ``flightplan plan`` (advanced)."""
        adv: list[QgsProcessingParameterDefinition] = []
        adv.append(
            QgsProcessingParameterPoint(
                self.HOME, self.tr("Take-off point (blank: the first strip's start)"), optional=True
            )
        )
        adv.append(
            field_parameter(
                "endurance_min", optional=True, label=self.tr("Battery endurance (min; blank: the aircraft's)")
            )
        )
        for name in ("reserve", "max_speed_ms", "min_speed_ms", "turn_s", "turnaround_m", "outside_weight"):
            adv.append(field_parameter(name))
        adv.append(
            field_parameter(
                "position_error_m", optional=True, label=self.tr("Position error (m; blank: the aircraft's)")
            )
        )
        adv.append(
            QgsProcessingParameterString(
                self.WIND,
                self.tr("Wind (SPEED@FROM, as 8@270 or 8@W; blank: calm)"),
                optional=True,
            )
        )
        adv.append(
            QgsProcessingParameterEnum(
                self.AIRFRAME, self.tr("Airframe (in the wind)"), options=tr_options(AIRFRAMES), defaultValue=0
            )
        )
        adv.append(
            field_parameter("max_wind_ms", optional=True, label=self.tr("Aircraft's wind limit (m/s; blank: its own)"))
        )
        adv.append(
            field_parameter(
                "max_airspeed_ms", optional=True, label=self.tr("Top airspeed (m/s; blank: the top survey speed)")
            )
        )
        adv.append(QgsProcessingParameterRasterLayer(self.DEM, self.tr("Terrain model (DEM)"), optional=True))
        adv.append(
            QgsProcessingParameterEnum(
                self.TERRAIN, self.tr("With a DEM: terrain mode"), options=tr_options(TERRAIN_MODES), defaultValue=0
            )
        )
        adv.append(field_parameter("terrain_tolerance_m"))
        adv.append(field_parameter("max_climb_ms"))
        adv.append(
            QgsProcessingParameterEnum(
                self.ALT_FRAME,
                self.tr("Mission altitudes (.plan, WPL)"),
                options=tr_options(ALT_FRAMES),
                defaultValue=0,
            )
        )
        adv.append(
            QgsProcessingParameterEnum(
                self.FIRMWARE, self.tr("Autopilot (.plan)"), options=tr_options(FIRMWARES), defaultValue=0
            )
        )
        adv.append(QgsProcessingParameterBoolean(self.QGC_SURVEY, self.tr("QGroundControl survey item (.plan)"), False))
        adv.append(
            QgsProcessingParameterEnum(
                self.DRONE,
                self.tr("DJI aircraft (WPML; blank: the camera's own)"),
                options=tr_options(DRONES),
                optional=True,
                allowMultiple=False,
            )
        )
        for prm in adv:
            prm.setFlags(prm.flags() | ADVANCED)
            self.addParameter(prm)

    def _settings(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        feedback: QgsProcessingFeedback | None,
        area: SurveyArea,
        setup: ImagingSetup,
    ) -> PlanSettings:
        """PlanSettings from the dialog, as ``flightplan plan`` builds them from its options."""
        from flightplan_gis.plan import PlanSettings

        @overload
        def number(name: str, optional: Literal[False] = False) -> float: ...
        @overload
        def number(name: str, optional: Literal[True]) -> float | None: ...
        def number(name: str, optional: bool = False) -> float | None:
            """An optional number left blank is None; the others take their defaults (also when
            a script leaves them out)."""
            value = parameters.get(name, self.parameterDefinition(name).defaultValue())
            if optional and value in (None, ""):
                return None
            return self.parameterAsDouble(parameters, name, context)

        height, gsd = number(self.HEIGHT_M, True), number(self.GSD_CM, True)
        az = None if self.corridor else number(self.AZIMUTH, True)
        if gsd is not None:  # the ground pixel size, when given, sets the height (the dialog's rule)
            height = None
            if feedback is not None:
                feedback.pushInfo(
                    self.tr("Ground pixel size {gsd:g} cm given: the height follows from it").format(gsd=gsd)
                )
        no_fly = None
        nf_source = self.parameterAsSource(parameters, self.NO_FLY, context)
        if nf_source is not None:
            no_fly = area.project(source_to_wgs84(nf_source, context, feedback))
        home = None
        if parameters.get(self.HOME) not in (None, ""):
            pt = self.parameterAsPoint(parameters, self.HOME, context, WGS84)
            home = (pt.x(), pt.y())
        return PlanSettings(
            height_m=height,
            gsd_m=FIELDS["gsd_m"].value(gsd),
            azimuth_deg=az,
            no_fly=no_fly,
            stay_inside=self.parameterAsBool(parameters, self.STAY_INSIDE, context),
            # QGroundControl's survey item holds one trigger distance: its plans keep the lattice's
            dense_ends=not self.corridor
            and self.parameterAsBool(parameters, self.DENSE_ENDS, context)
            and not self.parameterAsBool(parameters, self.QGC_SURVEY, context),
            long_side=self._long_side(parameters, context),
            crosshatch=False if self.corridor else self.parameterAsBool(parameters, self.CROSSHATCH, context),
            corridor=getattr(self, "_corridor", None),
            home_lonlat=home,
            endurance_min=number(self.ENDURANCE_MIN, True),
            reserve=field_value("reserve", number(self.RESERVE_PCT)),
            max_speed_ms=number(self.MAX_SPEED_MS),
            min_speed_ms=number(self.MIN_SPEED_MS),
            turn_s=number(self.TURN_TIME_S),
            turnaround_m=number(self.TURNAROUND_M),
            outside_weight=number(self.OUTSIDE_WEIGHT),
            dem=self._dem(parameters, context, area, self._dem_margin(parameters, context, setup, height, gsd)),
            terrain=TERRAIN_MODES[self.parameterAsEnum(parameters, self.TERRAIN, context)],
            terrain_tolerance_m=number(self.TERRAIN_TOLERANCE_M),
            max_climb_ms=number(self.MAX_CLIMB_MS),
            position_error_m=number(self.POSITION_ERROR_M, True),
            wind=self._wind(parameters, context),
            airframe=AIRFRAMES[self.parameterAsEnum(parameters, self.AIRFRAME, context)],
            max_wind_ms=number(self.MAX_WIND_MS, True),
            max_airspeed_ms=number(self.MAX_AIRSPEED_MS, True),
        )

    def _ground_control(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        feedback: QgsProcessingFeedback,
        plan: FlightPlan,
    ) -> FlightPlan:
        """The plan with ground control placed (``flightplan plan --gcps``), its lines logged."""
        text = self.parameterAsString(parameters, self.GCPS, context) if parameters.get(self.GCPS) else ""
        if not text.strip():
            return plan
        from dataclasses import replace

        from flightplan_gis.errors import InputError
        from flightplan_gis.ground_control import Rules, parse_gcps, place, summary_lines

        count, path = parse_gcps(text)
        if path is not None:
            raise InputError(self.tr("ground control points: give auto or a count, got {text!r}").format(text=text))
        with cancellable(feedback):
            gc = place(plan, Rules(count))
        for line in summary_lines(gc):
            feedback.pushInfo(line)
        return replace(plan, ground_control=gc)

    def _wind(self, parameters: dict[str, Any], context: QgsProcessingContext) -> Wind | None:
        """The wind typed in the dialog (None: calm), read as the command line reads --wind."""
        from flightplan_gis.wind import parse_wind

        text = self.parameterAsString(parameters, self.WIND, context) if parameters.get(self.WIND) else ""
        return parse_wind(text) if text.strip() else None

    def _dem_margin(
        self,
        parameters: dict[str, Any],
        context: QgsProcessingContext,
        setup: ImagingSetup,
        height: float | None,
        gsd: float | None,
    ) -> float | None:
        """The library's DEM margin for this plan (terrain.margin_for), as the command line reads it."""
        if self.parameterAsRasterLayer(parameters, self.DEM, context) is None:
            return None
        from flightplan_gis.terrain import margin_for

        turnaround = self.parameterAsDouble(parameters, self.TURNAROUND_M, context)
        gsd_m = gsd / 100.0 if gsd is not None else None
        return margin_for(setup, height, gsd_m, turnaround)

    def _mission(self, parameters: dict[str, Any], context: QgsProcessingContext) -> MissionOptions:
        from flightplan_gis.export.common import MissionOptions

        drone = parameters.get(self.DRONE)
        return MissionOptions(
            drone=DRONES[self.parameterAsEnum(parameters, self.DRONE, context)] if drone not in (None, "") else None,
            firmware=FIRMWARES[self.parameterAsEnum(parameters, self.FIRMWARE, context)],
            qgc_survey=self.parameterAsBool(parameters, self.QGC_SURVEY, context),
            alt_frame=ALT_FRAMES[self.parameterAsEnum(parameters, self.ALT_FRAME, context)],
        )

    def _as_flown(self, plan: FlightPlan, files: list[Path], path: str, feedback: QgsProcessingFeedback) -> None:
        """Each mission written flown as its target flies it, its promise on the photos taken
        logged; a cancel says the files are written (they are, before they are flown)."""
        from flightplan_gis.errors import Cancelled
        from flightplan_gis.flown import as_flown_by_format
        from flightplan_gis.summary_text import as_flown_lines

        try:
            with cancellable(feedback):
                flown = as_flown_by_format(plan, files)
        except Cancelled:
            raise Cancelled(
                self.tr(
                    "cancelled during the missions as flown: the mission files are written in {folder}, "
                    "their photos as flown are not counted"
                ).format(folder=path)
            ) from None
        for line in as_flown_lines(flown):
            feedback.pushInfo(line)

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        from flightplan_gis.export import write_outputs
        from flightplan_gis.export.layers import layers as plan_layers
        from flightplan_gis.plan import plan_survey

        feedback.pushInfo(self.tr("Reading the survey area"))
        area = self._area(parameters, context, feedback)
        setup = self._setup(parameters, context)
        settings = self._settings(parameters, context, feedback, area, setup)
        feedback.setProgress(10)
        feedback.pushInfo(self.tr("Laying out strips and camera stations"))
        plan = plan_survey(
            area,
            setup,
            settings,
            progress=lambda stage, done, total: feedback.setProgress(10 + 30 * done / total),
            cancelled=feedback.isCanceled,
        )
        plan = self._ground_control(parameters, context, feedback, plan)
        for w in plan.warnings:
            feedback.pushWarning(in_dialog_words(w))
        feedback.setProgress(40)
        from flightplan_gis.summary_text import summary_lines

        for line in summary_lines(
            plan, warnings=False, shell=Shell.DIALOG
        ):  # the command line's summary, its warnings above
            feedback.pushInfo(line)
        crs = QgsCoordinateReferenceSystem(f"EPSG:{plan.area.utm_epsg}")
        wanted = self.parameterAsCrs(parameters, self.OUTPUT_CRS, context)
        xform = None
        if wanted.isValid() and wanted != crs:  # the library's UTM layers, turned by QGIS
            xform = QgsCoordinateTransform(crs, wanted, context.transformContext())
            crs = wanted
        layers = plan_layers(plan, "utm")
        sinks = Sinks(self, parameters, context, crs, feedback, xform)
        out: dict[str, Any] = {}
        out[self.OUTPUT_STATIONS] = sinks.write(self.OUTPUT_STATIONS, layers["camera_stations"], WKB_POINT_Z)
        feedback.setProgress(60)
        out[self.OUTPUT_FOOTPRINTS] = sinks.write(self.OUTPUT_FOOTPRINTS, layers["footprints"], WKB_POLYGON)
        feedback.setProgress(80)
        out[self.OUTPUT_LINES] = sinks.write(self.OUTPUT_LINES, layers["flight_lines"], WKB_LINESTRING_Z)
        if parameters.get(self.OUTPUT_AREA) not in (None, ""):
            out[self.OUTPUT_AREA] = sinks.write(self.OUTPUT_AREA, layers["survey_area"], WKB_MULTIPOLYGON)
        if "gcps" in layers and parameters.get(self.OUTPUT_GCPS) not in (None, ""):
            out[self.OUTPUT_GCPS] = sinks.write(self.OUTPUT_GCPS, layers["gcps"], WKB_POINT)
        from .styles import style_outputs

        style_outputs(context, out, plan.area.name)
        folder = parameters.get(self.OUTPUT_MISSION_DIR)
        if folder not in (None, ""):
            from flightplan_gis.export import mission_formats, mission_warnings, parse_formats

            path = self.parameterAsString(parameters, self.OUTPUT_MISSION_DIR, context)
            chosen = self.parameterAsEnums(parameters, self.MISSION_FORMATS, context)
            fmts = parse_formats(",".join(MISSION_FORMATS[i] for i in chosen) or "qgc,wpl,litchi,wpml,djifly")
            mission = self._mission(parameters, context)
            # the command line's rule: the default formats leave out what this plan cannot be
            # written to, with a note; a format chosen by hand that cannot carry it is an error
            defaults = parameters.get(self.MISSION_FORMATS) in (None, "", []) or sorted(chosen) == DEFAULT_FORMATS
            fmts, notes = mission_formats(plan, fmts, mission.drone, every=defaults)
            for note in notes:
                feedback.pushWarning(in_dialog_words(note[0].upper() + note[1:]))
            files = write_outputs(
                plan,
                path,
                fmts,
                mission=mission,
                cancelled=feedback.isCanceled,
            )
            feedback.pushInfo(self.tr("Wrote {files}").format(files=", ".join(f.name for f in files)))
            for said in mission_warnings(plan, fmts, mission):
                feedback.pushWarning(in_dialog_words(said))
            self._as_flown(plan, files, path, feedback)
            out[self.OUTPUT_MISSION_DIR] = path
        feedback.setProgress(100)
        s = plan.summary()  # the library's typed summary, as the CLI's --json prints it
        out.update(
            {
                self.IMAGES: s.images,
                self.STRIPS: s.strips,
                self.FLIGHT_TIME_MIN: s.flight_time_min,
                self.GSD_CM_OUT: s.gsd_cm,
                self.AZIMUTH_DEG: s.azimuth_deg,
            }
        )
        return out
