# flightplan_gis: the two commands of the quick start build what they need themselves.
#   make demo   plan the bundled football field and write every output into out/
#   make test   the whole test suite, the QGIS plugin tests inside real QGIS included
#   make demo-check  the guide's photo check: a flight simulated from a plan, checked
#
#   make lint   ruff (lint and format) and mypy, as make test runs them
#   make check  the fast tests (about a minute): all but the slow ones and QGIS's
#   make docs   docs/guide/cli.md from the parser, and the guide's pages into build/docs/
#
# The environment is .venv/: a clean venv with the project's dependencies only (the system's
# packages are not seen). `make demo` installs the package alone (every output format needs
# no extra); test, check, lint and docs add the dev extra (every extra, the test and lint
# tools). The plugin's tests never run in it: scripts/qgis-tests.sh runs them inside QGIS's
# own executables. After `make demo`, the command line is .venv/bin/flightplan (or
# `source .venv/bin/activate`, then flightplan).

SYSTEM_PYTHON ?= $(shell command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip install --quiet --disable-pip-version-check
STAMP := $(VENV)/.installed
DEMO_STAMP := $(VENV)/.installed-demo
PHOTOS_STAMP := $(VENV)/.installed-photos
CAMERA ?= Canon EOS 6D

.PHONY: venv venv-demo demo demo-check test check lint docs test-long bench plugin plugin-picture clean qgis-deps samples

# the development venv: the package with its dev extra (the demo's packages are in it too)
venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(SYSTEM_PYTHON) -m venv $(VENV)
	$(PIP) -e '.[dev]'
	@touch $@ $(DEMO_STAMP) $(PHOTOS_STAMP)

# the demo's venv: the package alone
venv-demo: $(DEMO_STAMP)

$(DEMO_STAMP): pyproject.toml
	@test -x $(PY) || $(SYSTEM_PYTHON) -m venv $(VENV)
	$(PIP) -e .
	@touch $@

# the photo check's demo: the package and its photos extra (Pillow, matplotlib)
$(PHOTOS_STAMP): pyproject.toml
	@test -x $(PY) || $(SYSTEM_PYTHON) -m venv $(VENV)
	$(PIP) -e '.[photos]'
	@touch $@ $(DEMO_STAMP)

demo: venv-demo
	@echo "== The WADE_flight2014 options table: football field 100 m x 60 m, $(CAMERA), 24 mm, one photo every 2 s"
	$(VENV)/bin/flightplan options --size 100x60 --camera "$(CAMERA)" --focal 24 --epoch 2 --min-height 20
	@echo
	@echo "== The plan of the football field sample at 20 m"
	$(VENV)/bin/flightplan plan sample_areas/football_field.kml --camera "$(CAMERA)" --focal 24 --epoch 2 \
		--height 20 --out out --format all
	@echo
	@ls -l out

demo-check: $(PHOTOS_STAMP)
	@echo "== Plan the paddock at 80 m with a Mavic 3 Enterprise"
	$(VENV)/bin/flightplan plan sample_areas/paddock_with_dam.geojson --camera "DJI Mavic 3 Enterprise" --height 80 \
		--out out/check-demo/plan --format gpkg
	@echo
	@echo "== Its photos, simulated: strips 2-3 missing, 6-7 flown 15 m high, 10 tilted 20 degrees"
	$(PY) scripts/simulate_photos.py out/check-demo/plan/paddock_with_dam.gpkg out/check-demo/photos \
		--leave-out 2,3 --too-high 6,7 --tilted 10 --within 70
	@echo
	@echo "== The check, with a reflight over the gaps"
	$(VENV)/bin/flightplan check out/check-demo/photos --area sample_areas/paddock_with_dam.geojson \
		--plan out/check-demo/plan/paddock_with_dam.gpkg --out out/check-demo/check --reflight

qgis-deps:
	@bash scripts/ensure-qgis.sh

test: venv qgis-deps lint
	$(PY) -m pytest -q
	@bash scripts/qgis-tests.sh

check: venv
	$(PY) -m pytest -q -m "not slow and not qgis"

# the plugin is checked strict (plugin/mypy.ini) against QGIS's own stubs: qgis and PyQt5 alone are
# linked into build/mypy-stubs/ (the system's numpy and the rest beside them would clash with the
# venv's; QGIS_SITE= names another folder holding them); without QGIS that check is skipped with
# the reason, under CI=true it fails
lint: venv
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	@site=$${QGIS_SITE:-/usr/lib/python3/dist-packages}; \
	if [ -f $$site/qgis/_core.pyi ] && [ -d $$site/PyQt5 ]; then \
		mkdir -p build/mypy-stubs && ln -sfn $$site/qgis build/mypy-stubs/qgis && \
		ln -sfn $$site/PyQt5 build/mypy-stubs/PyQt5 && \
		echo "$(VENV)/bin/mypy --config-file plugin/mypy.ini" && $(VENV)/bin/mypy --config-file plugin/mypy.ini; \
	else \
		msg="QGIS plugin type check skipped: no QGIS stubs in $$site/qgis (python3-qgis; make test installs it on Debian)"; \
		if [ "$${CI:-}" = "true" ]; then echo "CI=true: $$msg" >&2; exit 1; fi; \
		echo "$$msg" >&2; \
	fi

test-long: venv
	HYPOTHESIS_PROFILE=long $(PY) -m pytest -q tests/test_properties.py

docs: venv
	$(PY) scripts/build_docs.py build/docs

bench: venv
	$(PY) bench/bench_scale.py

plugin: venv
	$(PY) scripts/build_plugin.py dist/flightplan_qgis.zip

plugin-picture: venv qgis-deps
	$(PY) scripts/render_plugin_picture.py docs/plugin_result.png

samples: venv
	$(PY) sample_areas/make_samples.py

clean:
	rm -rf out dist .pytest_cache
