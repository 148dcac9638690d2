PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
PIP := $(VPY) -m pip
UV_INSTALL := $(VENV)/bin/uv pip install -q --python $(VPY) --compile-bytecode
STAMP := $(VENV)/.stamp-install
TF2_MSGS_STAMP := $(VENV)/.stamp-tf2-msgs
WARM_STAMP := $(VENV)/.stamp-kernels
BYTECODE_STAMP := $(VENV)/.stamp-bytecode
TF2_BUILD := build/tf2_msgs
PYTEST_ARGS ?=
# pytest-xdist workers for make test (each graph test in a ROS domain of its worker's own): one
# more than this machine's 2 cores, since the graph and CLI tests wait on DDS, on lockstep
# round trips and on discovery (fresh clone: pytest 767 s on 2 workers, 649 s on 3)
TEST_WORKERS ?= 3
XDIST := -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder
# The project's main job: the default scenario end to end.
RUN_CMD ?= rm -rf runs/make-run && $(VENV)/bin/phobos-elevator launch classical-ascent --bag runs/make-run/bag && $(VENV)/bin/phobos-elevator plot runs/make-run/bag --out runs/make-run/figures

.PHONY: venv install run lint test test-fast launch-check validation bench clean

venv: $(VPY)

$(VPY):
	$(PYTHON) -m venv $(VENV)

# the kernels' compilation and the tf2_msgs build side by side (two cores), once the package is in
install:
	@$(MAKE) --no-print-directory -j 2 --output-sync=target $(WARM_STAMP) $(TF2_MSGS_STAMP)

# Where PYTHONDONTWRITEBYTECODE is set (as on this project's machines) Python writes no
# bytecode, and every process would compile the package's sources again as it imports them
# (about 0.3 s of CPU each): compiled here, after a change only the files that changed.
SOURCES := $(shell find phobos_elevator_ros validation -name '*.py')
$(BYTECODE_STAMP): $(STAMP) $(SOURCES)
	$(VPY) -m compileall -q phobos_elevator_ros validation
	touch $@

# The editable wheel gives bin/phobos-elevator only; tools/ament_install.py then adds the
# ament index entry, share/phobos_elevator_ros/ and the nodes in lib/phobos_elevator_ros/.
$(STAMP): $(VPY) requirements-tools.txt requirements.txt requirements-dev.txt setup.py setup.cfg \
		package.xml tools/ament_install.py resource config launch
	$(PIP) install -q --disable-pip-version-check -r requirements-tools.txt
	$(UV_INSTALL) -r requirements-dev.txt
	$(PIP) install -q --disable-pip-version-check -e .
	$(VPY) tools/ament_install.py
	touch $@

# core.warm_up compiles the kernels into Numba's cache once, for every process after it.
$(WARM_STAMP): $(BYTECODE_STAMP)
	$(VPY) -m phobos_elevator_ros.core.warm_up
	touch $@

# tf2_msgs/msg/TFMessage (for /tf) has no wheel: generated from its definition
# (tools/tf2_msgs) with the ROS code generators of PyPI (requirements-tf.txt) and the system's
# C compiler, installed into the venv's prefix as the message wheels are (about a minute).
$(TF2_MSGS_STAMP): $(STAMP) requirements-tf.txt tools/tf2_msgs/CMakeLists.txt \
		tools/tf2_msgs/package.xml tools/tf2_msgs/msg/TFMessage.msg
	$(UV_INSTALL) -r requirements-tf.txt
	rm -rf $(TF2_BUILD) && mkdir -p $(TF2_BUILD)
	AMENT_PREFIX_PATH=$(abspath $(VENV)) CMAKE_PREFIX_PATH=$(abspath $(VENV)) \
		$(VENV)/bin/cmake -S tools/tf2_msgs -B $(TF2_BUILD) -DBUILD_TESTING=OFF \
		-DCMAKE_INSTALL_PREFIX=$(abspath $(VENV)) -DPython3_EXECUTABLE=$(abspath $(VPY)) \
		-DCMAKE_BUILD_TYPE=Release > $(TF2_BUILD)/make.log
	$(VENV)/bin/cmake --build $(TF2_BUILD) -j 2 >> $(TF2_BUILD)/make.log
	$(VENV)/bin/cmake --install $(TF2_BUILD) >> $(TF2_BUILD)/make.log
	touch $@

run: install
	$(RUN_CMD)

# ruff with the rules of ament_flake8 and ament_pep257 (ruff.toml)
lint: install
	$(VENV)/bin/ruff check .

# The real ros2 CLI and ros2 launch (the team's shared ros2-tools folder, when there is one)
# for test_graph_ros2_tools, installed before the suite starts; without it those tests skip.
ROS2_TOOLS ?= $(firstword $(wildcard ../shared/ros2-tools /work/shared/ros2-tools))
TOOLS_STAMP := $(VENV)/.stamp-ros2-tools

$(TOOLS_STAMP): $(STAMP)
	@if [ -x "$(ROS2_TOOLS)/install" ]; then "$(ROS2_TOOLS)/install" $(VENV); \
	else echo "no ros2-tools folder: the tests with the real ros2 tools will skip"; fi
	touch $@

# the linter first (seconds), then the whole suite on TEST_WORKERS processes (the 25 slowest
# tests listed at the end, where the suite's time goes)
test: lint $(TOOLS_STAMP)
	$(VPY) -m pytest -q $(XDIST) --durations=25 test $(PYTEST_ARGS)

# the core and unit tiers without their slow tests (test/conftest.py: tiers): no DDS, no builds
test-fast: install
	$(VPY) -m pytest -q $(XDIST) test -m "(core or unit) and not slow" \
		$(PYTEST_ARGS)

# every built-in scenario whole through the real `ros2 launch`, against the core's run
# (test/test_graph_launch_all.py, marker launch_all: about 10 minutes on 2 cores, not in CI)
launch-check: install $(TOOLS_STAMP)
	$(VPY) -m pytest -q -rP -n $(TEST_WORKERS) --dist load -m launch_all \
		test/test_graph_launch_all.py $(PYTEST_ARGS)

# docs/validation.md from runs of the core (phobos_elevator_ros/validation), then the same
# document required of a generic CPU (test_validation: Numba generic, NumPy's baseline kernels)
validation: install
	$(VPY) -m validation
	PHOBOS_GENERIC_CPU=1 $(VPY) -m pytest -q -p no:cacheprovider test/test_validation.py \
		-k test_the_document_holds_on_a_generic_cpu

bench: install
	@if [ -d bench ]; then $(VPY) -m bench; else echo "No benchmarks yet (bench/ does not exist)."; fi

clean:
	rm -rf $(VENV) build install log .pytest_cache .hypothesis *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
