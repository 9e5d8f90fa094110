# insalign_ros developer entry points. ROS 2 Jazzy comes from PyPI wheels into .venv
# (see the shared note ros_wheels.md); insalign_interfaces is built with Debian cmake/gcc
# and installed into the same prefix.
#
#   make setup        create or update .venv (idempotent; a no-op when nothing changed)
#   make test         default test suite (slow tests deselected), on 2 cores (pytest-xdist)
#   make test-slow    only the tests marked slow
#   make demo         python -m insalign_ros.tools.demo
#   make bench        one table of speed figures against their goals (bench/table.py)
#   make bench-all    every bench/bench_*.py
#   make colcon-check colcon build of both packages in build/colcon_ws (separate colcon venv)
#   make clean        remove build/ and the stamps (keeps .venv: others use it)
#   make distclean    clean + remove .venv

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := setup
.DELETE_ON_ERROR:

PYTHON ?= python3
VENV := $(CURDIR)/.venv
VPY := $(VENV)/bin/python
BUILD := $(CURDIR)/build

# The wheels' bootstrapper re-executes python with LD_LIBRARY_PATH pointing at its own venv
# and marks that in the environment; values inherited from another venv must not leak in.
unexport _ROS_WHEELS_BOOTSTRAP_COMPLETE LD_LIBRARY_PATH

# pip reports every missing local index directory of this machine's pip config; drop those
# lines but keep pip's exit status (pipefail).
PIP_INSTALL := $(VPY) -m pip install -q --disable-pip-version-check
PIP_QUIET := 2>&1 | { grep -v -e 'is ignored: it is neither a file nor a directory' || true; }
FIX_CMAKE := $(VPY) $(CURDIR)/tools/fix_wheel_cmake_exports.py

REQUIREMENTS := requirements/ros.txt requirements/python.txt
IFACE_SRCS := $(shell find insalign_interfaces -type f -not -name '*~' | sort)
# A new top-level package (its __init__.py) needs a new editable install too.
PKG_FILES := setup.py setup.cfg package.xml resource/insalign_ros \
	$(wildcard */__init__.py config/*.yaml config/*.json launch/*.launch.py bags/paper_*.mcap \
	bags/README.md bags/*/*)

STAMP_REQ := $(VENV)/.stamp-requirements
STAMP_IFACE := $(VENV)/.stamp-interfaces
STAMP_PKG := $(VENV)/.stamp-editable

# Test environment: loopback discovery only, ament index = the venv, and a ROS domain of
# our own (1..100, from the pid; Fast DDS fails above ~230) unless the caller chose one.
ifeq ($(strip $(ROS_DOMAIN_ID)),)
ROS_DOMAIN_ID := $(shell echo $$(( $$$$ % 100 + 1 )))
endif
RUN_ENV := ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST AMENT_PREFIX_PATH=$(VENV) \
	ROS_DOMAIN_ID=$(ROS_DOMAIN_ID)
PYTEST_ARGS ?=
# The default suite runs in two pytest-xdist workers (this machine has two cores), each with
# its own ROS domain (ROS_DOMAIN_ID, then the next id), the ROS graph tests together in one,
# every other module whole (test/parallel.py). `make test XDIST=` runs it in one process.
XDIST ?= -n 2 --dist loadgroup
# The suite starts many Python processes (workers, nodes, commands): with the bytecode
# cached in __pycache__ (as an installed package has it) none of them compiles insalign_ros
# and the rewritten test modules again. This machine's sessions export
# PYTHONDONTWRITEBYTECODE=1 (no cache: every worker compiled them, 3 s of its 6-s collection).
TEST_ENV := $(RUN_ENV) PYTHONDONTWRITEBYTECODE=
BENCH_ARGS ?=

.PHONY: setup setup-unlocked test test-slow demo bench bench-all colcon-check clean distclean

# Several developers share one work tree and .venv: one setup at a time (flock).
setup:
	@mkdir -p $(BUILD)
	@flock $(BUILD)/.setup.lock $(MAKE) --no-print-directory setup-unlocked

setup-unlocked: $(STAMP_REQ) $(STAMP_IFACE) $(STAMP_PKG)

$(VPY):
	@echo '==> creating $(VENV) with $(PYTHON)'
	$(PYTHON) -m venv $(VENV)

$(STAMP_REQ): $(REQUIREMENTS) tools/fix_wheel_cmake_exports.py | $(VPY)
	@$(VPY) -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))' || \
		{ echo 'error: $(VPY) is not Python 3.11 (the ROS wheels are cp311)' >&2; exit 1; }
	@echo '==> pip install -r $(REQUIREMENTS)'
	$(PIP_INSTALL) $(addprefix -r ,$(REQUIREMENTS)) $(PIP_QUIET)
	$(FIX_CMAKE)
	@touch $@

$(STAMP_IFACE): $(STAMP_REQ) $(IFACE_SRCS)
	@echo '==> building insalign_interfaces into $(VENV) (log: build/insalign_interfaces.log)'
	$(FIX_CMAKE)
	@mkdir -p $(BUILD)
	@{ cmake -S insalign_interfaces -B $(BUILD)/insalign_interfaces \
		-DCMAKE_PREFIX_PATH=$(VENV) -DCMAKE_INSTALL_PREFIX=$(VENV) \
		-DPython3_EXECUTABLE=$(VPY) -DBUILD_TESTING=OFF \
	  && cmake --build $(BUILD)/insalign_interfaces -j2 \
	  && cmake --install $(BUILD)/insalign_interfaces; } > $(BUILD)/insalign_interfaces.log 2>&1 \
	  || { tail -n 40 $(BUILD)/insalign_interfaces.log; \
	       echo 'error: insalign_interfaces build failed, see build/insalign_interfaces.log' >&2; \
	       exit 1; }
	@touch $@

# --use-pep517: without a pyproject.toml and with wheel installed, pip would otherwise fall
# back to `setup.py develop`, which honours setup.cfg's [develop] script_dir and puts the
# console scripts in .venv/lib/insalign_ros instead of .venv/bin.
# Editable wheels carry no data_files, so install_data copies setup.py's data_files (ament
# index marker, package.xml, config/, bags/) into .venv/share; this stamp depends on them.
$(STAMP_PKG): $(STAMP_REQ) $(PKG_FILES)
	@echo '==> pip install -e . (+ data_files into .venv/share)'
	$(PIP_INSTALL) --no-build-isolation --use-pep517 --no-deps -e . $(PIP_QUIET)
	$(VPY) -W ignore setup.py -q install_data -d $(VENV)
	@touch $@

test: setup
	$(TEST_ENV) $(VPY) -m pytest $(XDIST) $(PYTEST_ARGS)

# pytest exits 5 when no test is marked slow yet: that is not a failure here.
test-slow: setup
	$(TEST_ENV) $(VPY) -m pytest -m slow $(PYTEST_ARGS) || { rc=$$?; [ $$rc -eq 5 ] || exit $$rc; }

demo: setup
	$(RUN_ENV) $(VPY) -m insalign_ros.tools.demo

# One table, each line against its goal (bench/table.py); bench-all runs every bench/bench_*.py.
bench: setup
	$(RUN_ENV) $(VPY) bench/table.py $(BENCH_ARGS)

bench-all: setup
	@shopt -s nullglob; files=(bench/bench_*.py); \
	if [ $${#files[@]} -eq 0 ]; then echo 'bench: no bench/bench_*.py'; exit 0; fi; \
	for f in "$${files[@]}"; do echo "==> $$f"; $(RUN_ENV) $(VPY) "$$f"; done

# colcon lives in its own venv (build/colcon-venv) so that its pytest plugins and pins do
# not change the shared .venv. The interfaces are built against the .venv prefix and its
# python; insalign_ros (ament_python) is built by colcon's python, so this checks the
# colcon layout (lib/insalign_ros/<scripts>, share/), not a runnable install of the nodes.
COLCON_VENV := $(BUILD)/colcon-venv
COLCON_WS := $(BUILD)/colcon_ws
COLCON_STAMP := $(COLCON_VENV)/.stamp-requirements

$(COLCON_STAMP): requirements/colcon.txt
	@echo '==> colcon into $(COLCON_VENV)'
	@test -x $(COLCON_VENV)/bin/python || $(PYTHON) -m venv $(COLCON_VENV)
	$(COLCON_VENV)/bin/python -m pip install -q --disable-pip-version-check \
		-r requirements/colcon.txt $(PIP_QUIET)
	@touch $@

# colcon does not look inside a package folder, so insalign_interfaces (nested in this
# package's folder) is given as a base path of its own.
colcon-check: setup $(COLCON_STAMP)
	rm -rf $(COLCON_WS) && mkdir -p $(COLCON_WS)
	cd $(COLCON_WS) && AMENT_PREFIX_PATH=$(VENV) CMAKE_PREFIX_PATH=$(VENV) \
		$(COLCON_VENV)/bin/colcon build --base-paths $(CURDIR) $(CURDIR)/insalign_interfaces \
		--cmake-args -DPython3_EXECUTABLE=$(VPY) -DBUILD_TESTING=OFF
	@for f in lib/insalign_ros/insalign lib/insalign_ros/imu_sim \
		lib/insalign_ros/fine_alignment share/insalign_ros/package.xml \
		share/insalign_ros/launch/fine_alignment.launch.py \
		share/insalign_ros/config/foxglove_layout.json \
		share/ament_index/resource_index/packages/insalign_ros; do \
		test -e $(COLCON_WS)/install/insalign_ros/$$f || { echo "missing install/insalign_ros/$$f" >&2; exit 1; }; done
	@test -f $(COLCON_WS)/install/insalign_interfaces/share/insalign_interfaces/srv/SetHeading.srv
	@# Source the workspace on top of the venv and use the colcon-built interfaces.
	cd $(COLCON_WS) && export AMENT_PREFIX_PATH=$(VENV) ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
		&& set +u && source install/setup.bash && set -u && $(VPY) -c \
		'from ament_index_python.packages import get_package_share_directory as share; \
		from insalign_interfaces import msg; from rclpy.serialization import serialize_message as s; \
		assert "/colcon_ws/install/" in msg.__file__, msg.__file__; \
		assert "/colcon_ws/install/" in share("insalign_interfaces"); \
		assert len(s(msg.AlignmentStatus())) > 0; \
		print("colcon-check: ok, insalign_interfaces from", share("insalign_interfaces"))'

clean:
	rm -rf $(BUILD) log install *.egg-info
	rm -f $(STAMP_REQ) $(STAMP_IFACE) $(STAMP_PKG)

distclean: clean
	rm -rf $(VENV)
