"""*Georeferencing budget* (``flightplan:georef_budget``): what GNSS/IMU must give."""

from qgis.core import (
    QgsProcessingOutputNumber,
    QgsProcessingParameterFileDestination,
    QgsProcessingParameterNumber,
)

from .base import BaseAlgorithm, camera_names, camera_parameter, focal_parameter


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
