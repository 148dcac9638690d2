PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
PIP := $(VPY) -m pip
STAMP := $(VENV)/.stamp-install
PYTEST_ARGS ?=
# The project's main job: the default scenario end to end.
RUN_CMD ?= rm -rf runs/make-run && $(VENV)/bin/phobos-elevator launch classical-ascent --bag runs/make-run/bag && $(VENV)/bin/phobos-elevator plot runs/make-run/bag --out runs/make-run/figures

.PHONY: venv install run test bench validation clean

venv: $(VPY)

$(VPY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

install: $(STAMP)

$(STAMP): $(VPY) requirements.txt requirements-dev.txt setup.py setup.cfg package.xml
	$(PIP) install -q --disable-pip-version-check -r requirements-dev.txt
	$(PIP) install -q --disable-pip-version-check -e .
	touch $@

run: install
	$(RUN_CMD)

test: install
	$(VPY) -m pytest -q test $(PYTEST_ARGS)

validation: install
	$(VPY) -m phobos_elevator_ros.validation

bench: install
	@if [ -d bench ]; then $(VPY) -m bench; else echo "No benchmarks yet (bench/ does not exist)."; fi

clean:
	rm -rf $(VENV) build install log .pytest_cache .hypothesis *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
