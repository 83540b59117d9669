# handgrasp_ros: `make demo` runs the main job, `make test` runs the tests.
# Both create .venv on first use (Python 3.12 preferred) and reuse it afterwards.

SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Prefer python3.12 (the ROS 2 Jazzy wheels target it), also under pyenv; else python3.
PYTHON ?= $(shell for p in python3.12 $$(ls -d $$HOME/.pyenv/versions/3.12*/bin/python3.12 /usr/local/bin/python3.12 2>/dev/null) python3; do \
	if $$p -c 'import sys; sys.exit(sys.version_info < (3, 10))' >/dev/null 2>&1; then echo $$p; break; fi; done)

.PHONY: venv demo test lint bench urdf clean

venv: $(STAMP)

$(STAMP): requirements.txt requirements-nodeps.txt requirements-ray.txt setup.py handgrasp_ros/contacts/_geometry.c handgrasp_ros/grasp/_nnls.c
	@test -n "$(PYTHON)" || { echo "error: no Python >= 3.10 found (install python3.12 or python3)"; exit 1; }
	@test -x $(PY) || { echo "creating $(VENV) with $(PYTHON)"; $(PYTHON) -m venv $(VENV); }
	$(PY) -m pip install --quiet --upgrade pip==25.3 setuptools==80.9.0 wheel==0.45.1
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -r requirements-nodeps.txt
# optional engine of handgrasp study (--engine ray), installed so the tests run it too
	$(PY) -m pip install --quiet -r requirements-ray.txt
	$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	@touch $(STAMP)

demo: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m handgrasp_ros.tools.demo

test: $(STAMP)
# two workers or more (pytest-xdist), a test file each at a time: the integration tests mostly
# wait on other processes and DDS, so a second file runs beside them; the slowest are listed
	PYTHONPATH=$(CURDIR) $(PY) -m pytest tests -q -p no:cacheprovider -n auto --dist loadfile --durations=15

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m bench.run

urdf: $(STAMP)
	PYTHONPATH=$(CURDIR) $(PY) -m handgrasp_ros.hand.urdf config/raptor_hand.yaml -o urdf/raptor_hand.urdf

clean:
	rm -rf $(VENV) build install log out
