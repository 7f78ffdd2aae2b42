#!/usr/bin/env bash
# Make QGIS's Python bindings available for the plugin tests.
# On Debian, install python3-qgis and qgis-providers when they are missing (as root or with
# sudo); elsewhere say that the QGIS tests will be skipped (under CI=true they then fail).
set -u
PY=${SYSTEM_PYTHON:-/usr/bin/python3}
if [ -x "$PY" ] && QT_QPA_PLATFORM=offscreen "$PY" -c "import qgis.core" >/dev/null 2>&1; then
    exit 0
fi
if [ -f /etc/debian_version ] && command -v apt-get >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then SUDO=""; elif sudo -n true 2>/dev/null; then SUDO="sudo -n"; else SUDO=none; fi
    if [ "$SUDO" != none ]; then
        echo "Installing QGIS's Python bindings (python3-qgis qgis-providers) for the plugin tests..."
        export DEBIAN_FRONTEND=noninteractive
        $SUDO apt-get update -qq </dev/null >/dev/null && \
        $SUDO apt-get install -y -qq --no-install-recommends python3-qgis qgis-providers </dev/null >/dev/null \
            && exit 0
        echo "ensure-qgis: apt-get could not install python3-qgis; the QGIS plugin tests will be skipped" >&2
        exit 0
    fi
    echo "ensure-qgis: QGIS bindings missing and no root/sudo to install python3-qgis; the QGIS plugin tests will be skipped" >&2
    exit 0
fi
echo "ensure-qgis: not Debian: install QGIS with its Python bindings to run the plugin tests; they will be skipped" >&2
exit 0
