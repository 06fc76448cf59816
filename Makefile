# One-command setup: `make run` serves the web UI, `make test` runs every test
# (C, Python, browser), `make bench` runs the benchmarks.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
GCS := $(VENV)/bin/gcs
BUILD := build/firmware

.PHONY: setup venv aot bytecode firmware run test test-c test-py bench clean

setup: venv aot bytecode firmware

venv: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	# MAVProxy (a third-party peer in the tests) without its GUI dependencies
	$(PY) -m pip install --quiet --no-deps 'MAVProxy>=1.8,<2'
	touch $@

# numba kernels compiled ahead of time (gcs.kernels): a cold `gcs plan` skips numba
AOT_SOURCES := gcs/kernels.py gcs/aot.py gcs/planning/tsp_kernels.py gcs/planning/route_kernels.py \
  gcs/flatness_kernel.py gcs/flatness_flags.py gcs/model/rotor_maps.py
aot: build/.aot-built

build/.aot-built: $(VENV)/.installed $(AOT_SOURCES)
	$(PY) -m gcs.aot
	mkdir -p build && touch $@

# the package's bytecode, compiled once: with PYTHONDONTWRITEBYTECODE=1 (set on some
# machines) every command compiled its ~100 ms of modules again; a source edited since
# makes Python compile that module as before (the stale .pyc is not used)
PY_SOURCES := $(shell find gcs -name '*.py')
bytecode: build/.bytecode

build/.bytecode: $(VENV)/.installed $(PY_SOURCES)
	$(PY) -m compileall -q gcs >/dev/null
	mkdir -p build && touch $@

firmware: venv
	cmake -S firmware -B $(BUILD) -DCMAKE_BUILD_TYPE=Release >/dev/null
	cmake --build $(BUILD) -j 2
	@if command -v arm-none-eabi-gcc >/dev/null 2>&1; then \
	  cmake -S firmware -B build/firmware-m4 -DCMAKE_BUILD_TYPE=Release \
	    -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/firmware/cmake/arm-none-eabi.cmake >/dev/null && \
	  cmake --build build/firmware-m4 -j 2 && arm-none-eabi-size build/firmware-m4/fc_m4.elf; \
	else echo "arm-none-eabi-gcc not found: Cortex-M4 build skipped"; fi

run: setup
	$(GCS) serve

test: setup test-c test-py

test-c: firmware
	$(PY) -m gcs.vectors build/vectors >/dev/null
	FC_VECTORS=$(CURDIR)/build/vectors ctest --test-dir $(BUILD) --output-on-failure

test-py: venv
	$(PY) -m pytest -q

bench: setup
	$(GCS) bench all

clean:
	rm -rf build $(VENV) .pytest_cache
