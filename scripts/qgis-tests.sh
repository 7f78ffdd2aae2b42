#!/usr/bin/env bash
# The QGIS plugin tests, inside QGIS's own executables, never in the project's venv:
#  1. tests/test_qgis_apps.py (-m qgis): fresh profiles, the plugin from its ZIP, 'Install
#     dependencies' with pip and with pip hidden, plans in qgis_process.bin and the desktop
#     qgis.bin under Xvfb, held against the command line's numbers;
#  2. tests/test_qgis_plugin.py run by pytest *inside* qgis_process.bin (python -m
#     tests.qgis.apps suite), in a fresh profile where the plugin came from its ZIP.
# Without QGIS's executables they are skipped with the reason; under CI=true that is a failure.
set -u
VENV_PY=${VENV_PY:-.venv/bin/python}
missing=$("$VENV_PY" -c "from tests.qgis.apps import missing_tools; print(', '.join(missing_tools()))")
if [ -n "$missing" ]; then
    msg="QGIS plugin tests skipped: missing $missing (make test installs them on Debian)"
    if [ "${CI:-}" = "true" ]; then echo "CI=true: $msg" >&2; exit 1; fi
    echo "$msg" >&2
    exit 0
fi
echo "== The plugin in QGIS's executables: fresh profiles, qgis_process.bin and the desktop under Xvfb"
"$VENV_PY" -m pytest -q -m qgis tests/test_qgis_apps.py || exit 1
echo "== The plugin's tests inside qgis_process.bin"
exec "$VENV_PY" -m tests.qgis.apps suite tests/test_qgis_plugin.py
