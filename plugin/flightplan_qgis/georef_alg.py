"""*Georeferencing budget* (``flightplan:georef_budget``): what GNSS/IMU must give."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from qgis.core import QgsProcessingOutputNumber, QgsProcessingParameterFileDestination, QgsProcessingParameterNumber

from .base import BaseAlgorithm, camera_names, camera_parameter, focal_parameter
from .compat import NUMBER_DOUBLE

if TYPE_CHECKING:
    from qgis.core import QgsProcessingContext, QgsProcessingFeedback


class GeorefBudgetAlgorithm(BaseAlgorithm):
    # the parameters' and outputs' names (saved models and scripts keep them)
    GNSS_H_M = "GNSS_H_M"
    GNSS_V_M = "GNSS_V_M"
    HORIZONTAL_M = "HORIZONTAL_M"
    POSITION_M = "POSITION_M"
    ROLL_PITCH_DEG = "ROLL_PITCH_DEG"
    SPEED_MS = "SPEED_MS"
    SYNC_M = "SYNC_M"
    SYNC_MS = "SYNC_MS"
    TILT_M = "TILT_M"
    VERTICAL_M = "VERTICAL_M"
    YAW_DEG = "YAW_DEG"
    YAW_M = "YAW_M"

    def name(self) -> str:
        return "georef_budget"

    def displayName(self) -> str:
        return self.tr("Direct georeferencing budget")

    def shortHelpString(self) -> str:
        return self.tr(
            "Ground error of each direct georeferencing term (GNSS position, roll/pitch, yaw at the image "
            "corner, time synchronisation) and combined, horizontal and vertical, in metres (1 sigma)."
        )

    def initAlgorithm(self, config: dict[str, Any] | None = None) -> None:
        self._cameras = camera_names()
        for key, desc, default in (
            (self.HEIGHT_M, self.tr("Flying height above ground (m)"), 50.0),
            (self.SPEED_MS, self.tr("Ground speed (m/s)"), 5.0),
            (self.GNSS_H_M, self.tr("GNSS horizontal sigma (m)"), 0.02),
            (self.GNSS_V_M, self.tr("GNSS vertical sigma (m)"), 0.03),
            (self.ROLL_PITCH_DEG, self.tr("Roll/pitch sigma (deg)"), 0.05),
            (self.YAW_DEG, self.tr("Yaw sigma (deg)"), 0.1),
            (self.SYNC_MS, self.tr("Time synchronisation error (ms)"), 1.0),
        ):
            self.addParameter(QgsProcessingParameterNumber(key, desc, NUMBER_DOUBLE, default, minValue=0.0))
        self.addParameter(camera_parameter(self.CAMERA, self.tr("Camera (for the footprint)"), self._cameras))
        self.addParameter(focal_parameter())
        self.addParameter(
            QgsProcessingParameterFileDestination(
                self.OUTPUT_HTML,
                self.tr("Budget (HTML)"),
                self.tr("HTML files (*.html)"),
                optional=True,
                createByDefault=False,
            )
        )
        for key in (self.POSITION_M, self.TILT_M, self.YAW_M, self.SYNC_M, self.HORIZONTAL_M, self.VERTICAL_M):
            self.addOutput(QgsProcessingOutputNumber(key, self.tr(key.lower())))

    def _process(
        self, parameters: dict[str, Any], context: QgsProcessingContext, feedback: QgsProcessingFeedback
    ) -> dict[str, Any]:
        from flightplan_gis import georef
        from flightplan_gis.camera import CameraDatabase
        from flightplan_gis.imaging import ImagingSetup

        v = {
            k: self.parameterAsDouble(parameters, k, context)
            for k in (
                self.HEIGHT_M,
                self.SPEED_MS,
                self.GNSS_H_M,
                self.GNSS_V_M,
                self.ROLL_PITCH_DEG,
                self.YAW_DEG,
                self.SYNC_MS,
            )
        }
        cam = CameraDatabase.load().get(self.parameterAsEnumString(parameters, self.CAMERA, context))
        focal = self.parameterAsDouble(parameters, self.FOCAL_MM, context)
        setup = ImagingSetup(cam, cam.resolve_focal(focal if focal > 0 else None))
        corner = float(setup.at(v[self.HEIGHT_M]).footprint_diagonal_half_m)
        b = georef.budget(
            v[self.HEIGHT_M],
            v[self.SPEED_MS],
            v[self.GNSS_H_M],
            v[self.GNSS_V_M],
            v[self.ROLL_PITCH_DEG],
            v[self.YAW_DEG],
            v[self.SYNC_MS] / 1000.0,
            corner,
        )
        out: dict[str, Any] = {
            self.POSITION_M: b.position_m,
            self.TILT_M: b.tilt_m,
            self.YAW_M: b.yaw_m,
            self.SYNC_M: b.sync_m,
            self.HORIZONTAL_M: b.horizontal_m,
            self.VERTICAL_M: b.vertical_m,
        }
        for k, val in out.items():
            feedback.pushInfo(self.tr("{term}: {metres:.4f} m").format(term=k.lower(), metres=val))
        path = parameters.get(self.OUTPUT_HTML)
        if path not in (None, ""):
            from flightplan_gis.atomic import atomic_write_text

            path = self.parameterAsFileOutput(parameters, self.OUTPUT_HTML, context)
            rows = "".join(f"<tr><td>{k.lower()}</td><td>{val:.4f}</td></tr>" for k, val in out.items())
            atomic_write_text(
                path,
                "<html><body><h1>"
                + self.tr("Direct georeferencing budget (1 sigma, m)")
                + f"</h1><table border=1>{rows}</table></body></html>",
            )
            out[self.OUTPUT_HTML] = path
        return out
