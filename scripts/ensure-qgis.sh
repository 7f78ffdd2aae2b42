#!/usr/bin/env bash
# What the plugin tests need to run where QGIS users run the plugin: QGIS's own executables
# (qgis_process.bin and the desktop qgis.bin, Debian's qgis package), its Python bindings and
# providers, and a virtual display for the desktop (xvfb, xauth).
# On Debian they are installed when missing (as root or with sudo); elsewhere this says which
# tests will be skipped (under CI=true, scripts/qgis-tests.sh then fails).
set -u
PACKAGES="qgis python3-qgis qgis-providers xvfb xauth"
have() {
    [ -x /usr/bin/qgis_process.bin ] && [ -x /usr/bin/qgis.bin ] && command -v xvfb-run >/dev/null 2>&1 &&
        command -v xauth >/dev/null 2>&1 &&
        QT_QPA_PLATFORM=offscreen /usr/bin/python3 -c "import qgis.core" >/dev/null 2>&1
}
have && exit 0
if [ -f /etc/debian_version ] && command -v apt-get >/dev/null 2>&1; then
    if [ "$(id -u)" = 0 ]; then SUDO=""; elif sudo -n true 2>/dev/null; then SUDO="sudo -n"; else SUDO=none; fi
    if [ "$SUDO" != none ]; then
        echo "Installing QGIS and a virtual display for the plugin tests ($PACKAGES)..."
        export DEBIAN_FRONTEND=noninteractive
        # shellcheck disable=SC2086  # PACKAGES is a list
        $SUDO apt-get update -qq </dev/null >/dev/null && \
        $SUDO apt-get install -y -qq --no-install-recommends $PACKAGES </dev/null >/dev/null && have && exit 0
        echo "ensure-qgis: apt-get could not install $PACKAGES; the QGIS plugin tests will be skipped" >&2
        exit 0
    fi
    echo "ensure-qgis: QGIS missing and no root/sudo to install $PACKAGES; the QGIS plugin tests will be skipped" >&2
    exit 0
fi
echo "ensure-qgis: not Debian: install QGIS (qgis_process, the desktop) and Xvfb to run the plugin tests; they will be skipped" >&2
exit 0
