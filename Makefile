# flightplan_gis: the two commands of the quick start build what they need themselves.
#   make demo   plan the bundled football field and write every output into out/
#   make test   the whole test suite, the QGIS plugin tests inside real QGIS included
#
# The environment is .venv/, made from the system's Python with its site packages visible,
# so that QGIS's Python bindings (Debian's python3-qgis) and the project's dependencies meet.

SYSTEM_PYTHON ?= $(shell test -x /usr/bin/python3 && echo /usr/bin/python3 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
CAMERA ?= Canon EOS 6D

.PHONY: venv demo test test-long bench plugin clean qgis-deps samples

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -x $(PY) || $(SYSTEM_PYTHON) -m venv --system-site-packages $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e '.[test]'
	@touch $@

demo: venv
	@echo "== The WADE_flight2014 options table: football field 100 m x 60 m, $(CAMERA), 24 mm, one photo every 2 s"
	$(VENV)/bin/flightplan options --size 100x60 --camera "$(CAMERA)" --focal 24 --epoch 2 --min-height 20
	@echo
	@echo "== The plan of the football field sample at 20 m"
	$(VENV)/bin/flightplan plan sample_areas/football_field.kml --camera "$(CAMERA)" --focal 24 --epoch 2 \
		--height 20 --out out --format all
	@echo
	@ls -l out

qgis-deps:
	@bash scripts/ensure-qgis.sh

test: venv qgis-deps
	$(PY) -m pytest -q
	@bash scripts/qgis-tests.sh

test-long: venv
	HYPOTHESIS_PROFILE=long $(PY) -m pytest -q tests/test_properties.py

bench: venv
	$(PY) bench/bench_scale.py

plugin: venv
	$(PY) scripts/build_plugin.py dist/flightplan_qgis.zip

samples: venv
	$(PY) sample_areas/make_samples.py

clean:
	rm -rf out dist .pytest_cache
