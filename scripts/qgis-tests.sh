#!/usr/bin/env bash
# Run the QGIS plugin tests in QGIS's own Python (/usr/bin/python3), never in the project's
# venv: a clean environment with the system's packages, plus a private folder holding only
# the test runner (pytest) and the plugin's missing dependencies (shapely 2; defusedxml for
# the photo check), fetched by the venv's pip. Without QGIS's bindings the tests are skipped with the reason; under
# CI=true that is a failure.
set -u
PY=${SYSTEM_PYTHON:-/usr/bin/python3}
VENV_PY=${VENV_PY:-.venv/bin/python}
DEPS=build/qgis-test-deps
mkdir -p build
if ! env -i PATH=/usr/bin:/bin QT_QPA_PLATFORM=offscreen "$PY" -I -c "import qgis.core" >/dev/null 2>&1; then
    msg="QGIS plugin tests skipped: $PY cannot import qgis.core (install python3-qgis; make test does on Debian)"
    if [ "${CI:-}" = "true" ]; then echo "CI=true: $msg" >&2; exit 1; fi
    echo "$msg" >&2
    exit 0
fi
REQS="pytest pluggy iniconfig packaging pygments shapely>=2,<3 defusedxml>=0.7"
if [ "$(cat "$DEPS/.ok" 2>/dev/null)" != "$REQS" ]; then
    rm -rf "$DEPS"
    # shellcheck disable=SC2086  # REQS is a list of requirements
    if ! "$VENV_PY" -m pip install --quiet --disable-pip-version-check --only-binary :all: --no-deps --target "$DEPS" \
            $REQS >build/qgis-test-deps.log 2>&1; then
        cat build/qgis-test-deps.log >&2
        echo "qgis-tests: pip could not fetch pytest and shapely for QGIS's Python (see above)" >&2
        exit 1
    fi
    echo "$REQS" >"$DEPS/.ok"
fi
echo "QGIS plugin tests in $PY (system packages + $DEPS)"
exec env -i PATH=/usr/bin:/bin HOME="${HOME:-/tmp}" QT_QPA_PLATFORM=offscreen ${CI:+CI=$CI} \
    PYTHONPATH="$PWD/$DEPS:$PWD" PYTHONDONTWRITEBYTECODE=1 \
    "$PY" -m pytest -q -p no:cacheprovider tests/test_qgis_plugin.py
