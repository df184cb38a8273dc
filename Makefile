# Two commands do everything on a fresh clone with only python3 installed:
#   make demo   - create .venv, install pbrviz, render the built-in demo into out/
#   make test   - create .venv if needed, install, run the tests
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
export PBRVIZ_CACHE_DIR ?= $(CURDIR)/.cache
export POCL_CACHE_DIR ?= $(CURDIR)/.cache/pocl
# VTK renders offscreen through EGL (llvmpipe); no display is needed.
export PYVISTA_OFF_SCREEN := true
# test worker processes (pytest-xdist): one per core; each test file runs whole in one
# worker (--dist loadfile), so a module's fixtures are built once. TEST_JOBS=0 runs serially.
TEST_JOBS ?= auto
TEST_FLAGS := -q -p no:cacheprovider -n $(TEST_JOBS) --dist loadfile

.PHONY: demo test test-all venv clean xvfb chromium

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[test,web]"
	touch $(STAMP)

# the real-window GUI test needs Xvfb; install it only when missing
xvfb:
	@command -v Xvfb >/dev/null 2>&1 || { \
	  echo "installing xvfb (for the real-window GUI test)"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq xvfb >/dev/null) \
	  || echo "warning: could not install xvfb; the real-window test will be skipped"; }

# the web explorer's browser test needs Debian's chromium and its chromedriver; only when missing
chromium:
	@{ command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; } || { \
	  echo "installing chromium and chromium-driver (for the web explorer's browser test)"; \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null) \
	  || echo "warning: could not install chromium; the browser test will be skipped"; }

demo: $(STAMP)
	$(VENV)/bin/pbrviz demo --out out

test: $(STAMP) xvfb chromium
	$(PY) -m pytest $(TEST_FLAGS) -m "not slow"

test-all: $(STAMP) xvfb chromium
	$(PY) -m pytest $(TEST_FLAGS)

clean:
	rm -rf $(VENV) out .cache build *.egg-info
