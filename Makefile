# a1_softmix. `make reproduce` runs the main job, `make test` the tests; each sets up .venv itself.
PY     := .venv/bin/python
# `make reproduce SCALE=smoke` (scale=smoke too)
SCALE  ?= $(or $(scale),paper)
# `make reproduce SETTINGS=motor_physics` runs one physics setting alone (experiments/plan.py SETTINGS;
# default: all of them), then the report
SETTINGS ?= $(settings)
STAMP  := .venv/.installed
# pytest-xdist workers for `make test` (auto: one per core; JOBS=0 runs in this process).
# Tests are grouped by file so a module's fixture (a tiny training) is built once.
JOBS   ?= auto

.PHONY: install test test-slow bench reproduce clean

install: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	python3 -m venv .venv
	.venv/bin/pip install -q --upgrade pip
	.venv/bin/pip install -q -r requirements.txt
	.venv/bin/pip install -q --no-deps --no-build-isolation -e .
	touch $@

test: install             ## fast tests (a few minutes on 2 cores, one pytest worker per core)
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -n $(JOBS) --dist loadfile

test-slow: install        ## learning checks and long simulations
	OMP_NUM_THREADS=1 $(PY) -m pytest -q -m slow

bench: install            ## throughput benchmark -> results/bench.json (run on an idle machine)
	$(PY) -m a1_softmix.bench

reproduce: install        ## the whole paper pipeline; SCALE=smoke for a few-minute run into scratch/
	$(PY) -m experiments.reproduce scale=$(SCALE) $(if $(SETTINGS),settings=$(SETTINGS))

clean:
	rm -rf .venv runs scratch
