# Two commands for a newcomer: `make demo` and `make test`. Each creates .venv and installs the
# project into it when it is missing or older than pyproject.toml.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test test-vehicles bench lint typecheck check clean install browser

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "quicknav-mav needs Python 3.11 or newer; set PYTHON=python3.11"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[plot,test,dev]'
	# MAVProxy for the interoperability tests (wp load of our .waypoints), without its map and
	# video stack (vtk, opencv, wxPython): the wp module and headless mode need none of it.
	$(PY) -m pip install --quiet --no-deps 'MAVProxy==1.8.75' 'pynmeagps>=1.0' 'defusedxml>=0.7.1'
	touch $(STAMP)

demo: $(STAMP)
	$(PY) -m tools.demo

test: $(STAMP) browser
	$(PY) -m pytest -n 2

# The protocol, daemon and CLI tests again with the mock autopilot playing ArduPlane / PX4 fixed
# wing, then ArduRover, instead of ArduCopter / PX4 multicopter (tests that name a vehicle keep it).
test-vehicles: $(STAMP)
	$(PY) -m pytest -n 2 tests/mavlink tests/daemon tests/cli --mock-vehicle plane
	$(PY) -m pytest -n 2 tests/mavlink tests/daemon tests/cli --mock-vehicle rover

bench: $(STAMP)
	$(PY) -m benchmarks

lint: $(STAMP)
	$(VENV)/bin/ruff check quicknav_mav tests benchmarks tools
	$(VENV)/bin/lint-imports

typecheck: $(STAMP)
	$(VENV)/bin/mypy

check: lint typecheck test

# Headless Chromium for the HTML report's browser test (tests/cli/test_html_report.py), from the
# system's packages: Debian/Ubuntu `chromium`, as root or through sudo without a password. `make
# test` asks for it; where it cannot be installed, that one test says so and the rest still run.
browser:
	@command -v chromium >/dev/null || command -v chromium-browser >/dev/null || command -v google-chrome >/dev/null || \
	  { if [ "$$(id -u)" = 0 ]; then SUDO=; else SUDO="sudo -n"; fi; \
	    { $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q chromium; } || \
	    echo "make browser: could not install chromium (apt as root needed); the HTML report's browser test will fail"; }

# The quicknav-mav command on your PATH for good: a link to the one in .venv (PREFIX/bin).
PREFIX ?= $(HOME)/.local
install: $(STAMP)
	mkdir -p $(PREFIX)/bin
	ln -sf $(abspath $(VENV))/bin/quicknav-mav $(PREFIX)/bin/quicknav-mav
	@echo "$(PREFIX)/bin/quicknav-mav -> $(abspath $(VENV))/bin/quicknav-mav; is $(PREFIX)/bin on your PATH?"

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis out
