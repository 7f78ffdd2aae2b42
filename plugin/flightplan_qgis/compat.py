"""The QGIS enums and Qt classes the plugin uses, in the spelling the running QGIS has.

QGIS 3.36 and later (and QGIS 4, on Qt6) keep their enums scoped on ``Qgis``
(``Qgis.ProcessingSourceType.VectorPolygon``); QGIS 3.22 has them on the classes, unscoped
(``QgsProcessing.TypeVectorPolygon``), and QGIS 4 has only the former. Each name here takes the
new spelling where it exists and the old one otherwise, so the rest of the plugin is written
once for both. Enums whose scoped spelling every supported QGIS has (``Qgis.MessageLevel``,
``QgsFeatureSink.Flag``, ``QgsBlockingNetworkRequest.ErrorCode``) are used as they are.

mypy reads QGIS 3.22's stubs only, which spell each enum member on its enum class
(``QgsProcessing.SourceType.TypeVectorPolygon``): the last branch, never run, gives it each
name in that spelling; at run time the first picks the running QGIS's.
"""

from typing import TYPE_CHECKING

from qgis.core import (
    Qgis,
    QgsProcessing,
    QgsProcessingAlgorithm,
    QgsProcessingFeatureSource,
    QgsProcessingParameterDefinition,
    QgsProcessingParameterFile,
    QgsProcessingParameterNumber,
    QgsUnitTypes,
    QgsWkbTypes,
)

__all__ = [
    "ADVANCED",
    "DISTANCE_METRES",
    "FIELD_DOUBLE",
    "FIELD_INT",
    "FIELD_STRING",
    "FOLDER",
    "NO_THREADING",
    "NUMBER_DOUBLE",
    "NUMBER_INTEGER",
    "QAction",
    "SKIP_GEOMETRY_CHECKS",
    "TYPE_VECTOR_ANY",
    "TYPE_VECTOR_LINE",
    "TYPE_VECTOR_POINT",
    "TYPE_VECTOR_POLYGON",
    "WKB_LINESTRING_Z",
    "WKB_MULTIPOLYGON",
    "WKB_NO_GEOMETRY",
    "WKB_POINT",
    "WKB_POINT_Z",
    "WKB_POLYGON",
]

if not TYPE_CHECKING:  # the running QGIS's spellings
    # the layer types of a feature source or sink
    if hasattr(Qgis, "ProcessingSourceType"):  # QGIS >= 3.36
        TYPE_VECTOR_ANY = Qgis.ProcessingSourceType.Vector
        TYPE_VECTOR_LINE = Qgis.ProcessingSourceType.VectorLine
        TYPE_VECTOR_POINT = Qgis.ProcessingSourceType.VectorPoint
        TYPE_VECTOR_POLYGON = Qgis.ProcessingSourceType.VectorPolygon
    else:
        TYPE_VECTOR_ANY = QgsProcessing.TypeVector
        TYPE_VECTOR_LINE = QgsProcessing.TypeVectorLine
        TYPE_VECTOR_POINT = QgsProcessing.TypeVectorPoint
        TYPE_VECTOR_POLYGON = QgsProcessing.TypeVectorPolygon

    # a number parameter's type
    if hasattr(Qgis, "ProcessingNumberParameterType"):  # QGIS >= 3.36
        NUMBER_DOUBLE = Qgis.ProcessingNumberParameterType.Double
        NUMBER_INTEGER = Qgis.ProcessingNumberParameterType.Integer
    else:
        NUMBER_DOUBLE = QgsProcessingParameterNumber.Double
        NUMBER_INTEGER = QgsProcessingParameterNumber.Integer

    # a parameter shown under "Advanced parameters"
    if hasattr(Qgis, "ProcessingParameterFlag"):  # QGIS >= 3.36
        ADVANCED = Qgis.ProcessingParameterFlag.Advanced
    else:
        ADVANCED = QgsProcessingParameterDefinition.FlagAdvanced

    # a file parameter that takes a folder
    if hasattr(Qgis, "ProcessingFileParameterBehavior"):  # QGIS >= 3.36
        FOLDER = Qgis.ProcessingFileParameterBehavior.Folder
    else:
        FOLDER = QgsProcessingParameterFile.Folder

    # an algorithm run on QGIS's main thread
    if hasattr(Qgis, "ProcessingAlgorithmFlag"):  # QGIS >= 3.36
        NO_THREADING = Qgis.ProcessingAlgorithmFlag.NoThreading
    else:
        NO_THREADING = QgsProcessingAlgorithm.FlagNoThreading

    # a feature source read without QGIS's own geometry validity check
    if hasattr(Qgis, "ProcessingFeatureSourceFlag"):  # QGIS >= 3.36
        SKIP_GEOMETRY_CHECKS = Qgis.ProcessingFeatureSourceFlag.SkipGeometryValidityChecks
    else:
        SKIP_GEOMETRY_CHECKS = QgsProcessingFeatureSource.FlagSkipGeometryValidityChecks

    # the geometry types of the outputs
    if hasattr(Qgis, "WkbType"):  # QGIS >= 3.30
        WKB_LINESTRING_Z = Qgis.WkbType.LineStringZ
        WKB_MULTIPOLYGON = Qgis.WkbType.MultiPolygon
        WKB_NO_GEOMETRY = Qgis.WkbType.NoGeometry
        WKB_POINT = Qgis.WkbType.Point
        WKB_POINT_Z = Qgis.WkbType.PointZ
        WKB_POLYGON = Qgis.WkbType.Polygon
    else:
        WKB_LINESTRING_Z = QgsWkbTypes.LineStringZ
        WKB_MULTIPOLYGON = QgsWkbTypes.MultiPolygon
        WKB_NO_GEOMETRY = QgsWkbTypes.NoGeometry
        WKB_POINT = QgsWkbTypes.Point
        WKB_POINT_Z = QgsWkbTypes.PointZ
        WKB_POLYGON = QgsWkbTypes.Polygon

    # the metre, for a CRS's map units
    if hasattr(Qgis, "DistanceUnit"):  # QGIS >= 3.30
        DISTANCE_METRES = Qgis.DistanceUnit.Meters
    else:
        DISTANCE_METRES = QgsUnitTypes.DistanceMeters

    # an attribute field's type: QgsField takes a QMetaType.Type from QGIS 3.38 (Qt6 has no QVariant.Type)
    if Qgis.versionInt() >= 33800:
        from qgis.PyQt.QtCore import QMetaType

        FIELD_DOUBLE = QMetaType.Type.Double
        FIELD_INT = QMetaType.Type.Int
        FIELD_STRING = QMetaType.Type.QString
    else:
        from qgis.PyQt.QtCore import QVariant

        FIELD_DOUBLE = QVariant.Double
        FIELD_INT = QVariant.Int
        FIELD_STRING = QVariant.String

    # QAction moved from QtWidgets to QtGui in Qt6
    try:
        from qgis.PyQt.QtGui import QAction
    except ImportError:  # Qt5
        from qgis.PyQt.QtWidgets import QAction
else:  # what mypy sees: QGIS 3.22's stubs (Qt5), each name of the type it stands for there
    from qgis.PyQt.QtCore import QVariant
    from qgis.PyQt.QtWidgets import QAction

    TYPE_VECTOR_ANY = QgsProcessing.SourceType.TypeVector
    TYPE_VECTOR_LINE = QgsProcessing.SourceType.TypeVectorLine
    TYPE_VECTOR_POINT = QgsProcessing.SourceType.TypeVectorPoint
    TYPE_VECTOR_POLYGON = QgsProcessing.SourceType.TypeVectorPolygon
    NUMBER_DOUBLE = QgsProcessingParameterNumber.Type.Double
    NUMBER_INTEGER = QgsProcessingParameterNumber.Type.Integer
    ADVANCED = QgsProcessingParameterDefinition.Flag.FlagAdvanced
    FOLDER = QgsProcessingParameterFile.Behavior.Folder
    NO_THREADING = QgsProcessingAlgorithm.Flag.FlagNoThreading
    SKIP_GEOMETRY_CHECKS = QgsProcessingFeatureSource.Flag.FlagSkipGeometryValidityChecks
    WKB_LINESTRING_Z = QgsWkbTypes.Type.LineStringZ
    WKB_MULTIPOLYGON = QgsWkbTypes.Type.MultiPolygon
    WKB_NO_GEOMETRY = QgsWkbTypes.Type.NoGeometry
    WKB_POINT = QgsWkbTypes.Type.Point
    WKB_POINT_Z = QgsWkbTypes.Type.PointZ
    WKB_POLYGON = QgsWkbTypes.Type.Polygon
    DISTANCE_METRES = QgsUnitTypes.DistanceUnit.DistanceMeters
    FIELD_DOUBLE = QVariant.Type.Double
    FIELD_INT = QVariant.Type.Int
    FIELD_STRING = QVariant.Type.String
