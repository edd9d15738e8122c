# Reproduce the paper's figures:   make figures      (first run creates .venv)
# Run the tests:                   make test
# One figure, with overrides:      make fig03 ARGS="params.sigma0=1e7 figure.axes.kp.num=600"
SHELL := /bin/bash
VENV  ?= .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.installed
ARGS  ?=

FIGURES := fig03 fig04 fig05 fig06 fig07 fig08 fig09 fig10 fig11 fig12 fig13 fig14 fig15 fig16 fig18 fig19 fig20 fig21 fig22 fig23 fig24 fig25 fig27 fig28 fig29
SOURCES := $(shell find src pipeline -name '*.py' 2>/dev/null)
CONF    := conf/config.yaml conf/params/default.yaml $(wildcard conf/cluster/*.yaml conf/solver/*.yaml) \
           $(wildcard conf/identification/*.yaml data/measurements/*.csv)
CONF    += $(wildcard conf/uncertainty/*.yaml)

.PHONY: all figures clear-pending test bench survey report stores clean distclean venv atlas $(FIGURES)

all: figures

venv: $(STAMP)
$(STAMP): pyproject.toml requirements.lock
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip==26.3
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

# Every figure that needs work, in one process (pipeline.figures: one interpreter, imports and dask
# cluster for all of them): under `make figures` a figure's file target that is out of date only adds
# its name to a list (COLLECT, a target-specific variable its prerequisites inherit); the listed ones
# are then built together. Up to date: no Python starts at all.
PENDING := outputs/.figures-pending
PNGS    := $(FIGURES:%=outputs/figures/%.png)
ifeq ($(strip $(ARGS)),)
figures: COLLECT := 1
figures: clear-pending $(PNGS) | $(STAMP)
	@if [ -s $(PENDING) ]; then $(PY) -m pipeline.figures $$(cat $(PENDING)) && rm -f $(PENDING); fi
clear-pending:
	@rm -f $(PENDING)
else
figures: | $(STAMP)
	$(PY) -m pipeline.figures $(FIGURES) $(ARGS)
endif

# Without ARGS a figure is a file target: up to date means no Python starts at all.
# With ARGS the stages run (the compute stage reuses a matching cached store).
ifeq ($(strip $(ARGS)),)
$(FIGURES): fig%: outputs/figures/fig%.png
outputs/figures/fig%.png: conf/figure/fig%.yaml $(CONF) $(SOURCES) | $(STAMP)
	$(if $(COLLECT),@mkdir -p outputs && echo fig$* >> $(PENDING),$(PY) -m pipeline.figures fig$*)
else
$(FIGURES): | $(STAMP)
	$(PY) -m pipeline.compute figure=$@ $(ARGS)
	$(PY) -m pipeline.plot figure=$@ $(ARGS)
endif

# The design atlas (Fig. 26): 1.35e8 grid points, a few minutes here. Not part of `make figures`, which has
# a time budget of its own (README, "Design atlas"); `make atlas ARGS=cluster.address=tcp://…` runs it elsewhere.
ifeq ($(strip $(ARGS)),)
atlas: outputs/figures/fig26.png
else
atlas: | $(STAMP)
	$(PY) -m pipeline.compute figure=fig26 $(ARGS)
	$(PY) -m pipeline.plot figure=fig26 $(ARGS)
endif

# The suite on both cores (pytest-xdist; each test file whole on one worker, in its order; the workers share
# numba's cache, each kernel compiled by one process: fistage.compilelock). TEST_WORKERS=0 runs it in one process.
TEST_WORKERS ?= 2
test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile

bench: $(STAMP)
	$(PY) -m pipeline.bench --readme README.md $(ARGS)

# Every special point of the Hopf curves on the paper's linear planes (Figs. 3–7, 9–11), continued from
# coarse seed grids; the stores are cached, the table also goes to outputs/survey/hopf.json.
survey: $(STAMP)
	$(PY) -m pipeline.survey $(ARGS)

# The catalog of stored datasets (ARGS=--prune deletes the stale ones, after listing them).
stores: $(STAMP)
	$(PY) -m pipeline.stores $(ARGS)

clean:
	rm -rf outputs/data outputs/figures outputs/bench outputs/hydra outputs/report

distclean: clean
	rm -rf $(VENV)

report: figures
	$(PY) -m pipeline.report --readme README.md

# A robust design over the uncertainty set (pipeline.design): writes outputs/design/design.json and
# conf/params/designed.yaml (then params=designed runs any figure at the design).
.PHONY: design
design: $(STAMP)
	$(PY) -m pipeline.design $(ARGS)
