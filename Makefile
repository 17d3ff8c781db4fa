# The workspace's front door. `make demo` and `make test` set everything up on first use.
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
WS := $(CURDIR)
ENV := source $(WS)/scripts/env.sh
SETUP_STAMP := .venv/.lfd_setup_stamp
BUILD_STAMP := install/.lfd_build_stamp
# With --symlink-install, Python edits need no rebuild: only package metadata and interfaces do.
BUILD_INPUTS := $(shell find src -name package.xml -o -name setup.py -o -name setup.cfg -o -name CMakeLists.txt \
                  -o -name '*.msg' -o -name '*.srv' -o -name '*.action' | sort) colcon.meta

.PHONY: setup build test test-fast lint demo bench clean help

help:
	@echo "make demo   - the adaptive pipeline in simulation (sets up on first use)"
	@echo "make test   - ruff (lint, format) and the whole test suite (sets up on first use)"
	@echo "make lint   - only ruff check and ruff format --check"
	@echo "make setup  - only create .venv;  make build - only colcon build;  make clean"

setup: $(SETUP_STAMP)
$(SETUP_STAMP): requirements.txt requirements-ros.txt requirements-assets.txt constraints.txt scripts/setup_env.sh
	bash scripts/setup_env.sh
	touch $(SETUP_STAMP)

build: $(BUILD_STAMP)
$(BUILD_STAMP): $(SETUP_STAMP) $(BUILD_INPUTS)
	$(ENV) && colcon build --symlink-install --event-handlers console_cohesion- summary+ \
	  --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE=$$(which python)
	$(ENV) && python scripts/warm_numba_cache.py
	touch $(BUILD_STAMP)

test: $(BUILD_STAMP)
	$(ENV) && ruff check . && ruff format --check . && python -m pytest

lint: $(SETUP_STAMP)
	$(ENV) && ruff check . && ruff format --check .

demo: $(BUILD_STAMP)
	$(ENV) && python scripts/demo.py $(DEMO_ARGS)

bench: $(BUILD_STAMP)
	$(ENV) && for b in bench/bench_*.py; do echo "== $$b"; python $$b; done

clean:
	rm -rf build install log
