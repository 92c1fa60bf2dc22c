# Subdivision Schemes: development tasks.  `make help` lists them.
# Every interpreter and pin is overridable: make test PY=/opt/python3.11/bin/python3

PY    ?= python3.11
VENV  ?= .venv
VPY   := $(VENV)/bin/python
PIP_FLAGS ?= --disable-pip-version-check --quiet

# Compatibility venvs: the oldest supported Blender (4.2 LTS) and the newest bpy.
# bpy 4.2.x does not pin numpy (pip would take numpy 2.x); Blender 4.2 ships
# numpy 1.26.4, so pin it.  bpy 5.3.0 requires numpy>=2.2,<3 and Python 3.13.
VENV42     ?= .venv-bpy42
BPY42_REQS ?= bpy==4.2.23 numpy==1.26.4 pytest==9.2.0 hypothesis==6.177.1
VENV53     ?= .venv-bpy53
BPY53_REQS ?= bpy==5.3.0 pytest==9.2.0 hypothesis==6.177.1
# python3.13: PATH first, then pyenv; a candidate must really run 3.13 (a pyenv
# shim for a version that is not active is on PATH but fails).
ifndef PY313
PY313 := $(shell for c in $$(command -v python3.13) \
    $$(ls -d $$(pyenv root 2>/dev/null || echo /root/.pyenv)/versions/3.13*/bin/python3 2>/dev/null); do \
  "$$c" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 13))' >/dev/null 2>&1 && { echo "$$c"; break; }; \
  done)
endif

.PHONY: help venv test build demo test-blender-compat test-bpy42 test-bpy53 clean distclean

help:
	@echo "venv                 create $(VENV) (Python 3.11, bpy 5.0.1, pymeshlab, pytest)"
	@echo "test                 run the test suite in $(VENV)"
	@echo "build                build and validate dist/subdivision_schemes-<version>.zip and write"
	@echo "                     the repository index (dist/index.json, index.html) to serve dist/"
	@echo "demo                 run tools/demo.py: OBJs of every scheme and the visual report (out/demo/)"
	@echo "test-blender-compat  run the suite on bpy 4.2 LTS (numpy 1.26) and bpy 5.3 (numpy 2, Python 3.13)"
	@echo "clean                remove build output and caches (distclean: also the venvs)"

venv: $(VENV)/.installed

$(VENV)/.installed: requirements-dev.txt
	test -x $(VPY) || $(PY) -m venv $(VENV)
	$(VPY) -m pip install $(PIP_FLAGS) -r requirements-dev.txt
	touch $@

test: venv
	$(VPY) -m pytest -q tests

build: venv
	$(VPY) tools/build_extension.py

# DEMO_FLAGS: e.g. --engine WORKBENCH, --size 480, --no-report (tools/demo.py --help)
DEMO_FLAGS ?=
demo: venv
	$(VPY) tools/demo.py $(DEMO_FLAGS)

$(VENV42)/.installed: Makefile
	test -x $(VENV42)/bin/python || $(PY) -m venv $(VENV42)
	$(VENV42)/bin/python -m pip install $(PIP_FLAGS) $(BPY42_REQS)
	touch $@

$(VENV53)/.installed: Makefile
	@test -n "$(PY313)" || { echo "error: no Python 3.13 found (set PY313=...)" >&2; exit 1; }
	test -x $(VENV53)/bin/python || $(PY313) -m venv $(VENV53)
	$(VENV53)/bin/python -m pip install $(PIP_FLAGS) $(BPY53_REQS)
	touch $@

# Both versions always run (make -k); fails if either failed.
test-blender-compat:
	$(MAKE) -k test-bpy42 test-bpy53

VERSION_INFO := 'import sys, bpy, numpy; print("Python", sys.version.split()[0], "bpy", bpy.app.version_string, "numpy", numpy.__version__)'

test-bpy42: $(VENV42)/.installed
	$(VENV42)/bin/python -c $(VERSION_INFO)
	$(VENV42)/bin/python -m pytest -q -m "not slow" tests

test-bpy53: $(VENV53)/.installed
	$(VENV53)/bin/python -c $(VERSION_INFO)
	$(VENV53)/bin/python -m pytest -q -m "not slow" tests

clean:
	rm -rf dist build .pytest_cache tests/.pytest_cache
	find . -path ./.git -prune -o -path './.venv*' -prune -o -name __pycache__ -type d -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) $(VENV42) $(VENV53)
