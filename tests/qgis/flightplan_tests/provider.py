"""The harness's provider and its one algorithm."""

import os
import sys

from qgis.core import (
    QgsProcessingAlgorithm,
    QgsProcessingOutputNumber,
    QgsProcessingParameterString,
    QgsProcessingProvider,
)


class PytestAlgorithm(QgsProcessingAlgorithm):
    def name(self):
        return "pytest"

    def displayName(self):
        return "Run pytest in this QGIS process"

    def createInstance(self):
        return PytestAlgorithm()

    def flags(self):
        return super().flags() | QgsProcessingAlgorithm.FlagNoThreading

    def initAlgorithm(self, config=None):
        self.addParameter(QgsProcessingParameterString("ARGS", "pytest arguments, separated by '|'"))
        self.addParameter(QgsProcessingParameterString("ROOT", "the project's folder (pytest's rootdir)"))
        self.addOutput(QgsProcessingOutputNumber("EXIT", "pytest's exit code"))

    def processAlgorithm(self, parameters, context, feedback):
        import pytest

        root = self.parameterAsString(parameters, "ROOT", context)
        args = [a for a in self.parameterAsString(parameters, "ARGS", context).split("|") if a]
        os.chdir(root)
        if root not in sys.path:  # after the plugin's own lib/: the tests' helpers, never the tree's library
            sys.path.append(root)
        sys.stdout.flush()
        code = pytest.main(["--rootdir", root, "-p", "no:cacheprovider"] + args)
        sys.stdout.flush()
        return {"EXIT": int(code)}


class Provider(QgsProcessingProvider):
    def id(self):
        return "flightplan_tests"

    def name(self):
        return "flightplan tests"

    def loadAlgorithms(self):
        self.addAlgorithm(PytestAlgorithm())
