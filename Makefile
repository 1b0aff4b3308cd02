# Bootstrap a virtual environment from this repository's own files, then test.
PYTHON ?= python3
VENV ?= .venv
TORCH_VERSION ?= 2.13.0
# The CPU build by default (softland's networks are small; the CUDA build is several GB): the index's
# own +cpu wheel, else PyTorch's CPU index, else whatever torch==$(TORCH_VERSION) the index has.
# For CUDA: make TORCH=torch==2.13.0
TORCH_CPU := torch==$(TORCH_VERSION)+cpu
TORCH ?= $(TORCH_CPU)
TORCH_CPU_INDEX ?= https://download.pytorch.org/whl/cpu
PY := $(VENV)/bin/python
# Each target installs the extras it needs, no more (pyproject.toml): test the whole dev set,
# train only numba's compiled step, reproduce the study's solver and plots besides.
STAMP := $(VENV)/.installed-dev
TRAIN_STAMP := $(VENV)/.installed-fast
STUDY_STAMP := $(VENV)/.installed-study

.PHONY: test test-cache lint docs train reproduce bench clean

$(VENV)/.torch: Makefile
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	if [ "$(TORCH)" = "$(TORCH_CPU)" ]; then \
		$(PY) -m pip install -q "$(TORCH)" || $(PY) -m pip install -q --index-url $(TORCH_CPU_INDEX) "$(TORCH)" \
		|| $(PY) -m pip install -q "torch==$(TORCH_VERSION)"; \
	else $(PY) -m pip install -q "$(TORCH)"; fi
	touch $@

$(STAMP): pyproject.toml $(VENV)/.torch
	$(PY) -m pip install -q -e ".[dev]"
	touch $@

$(TRAIN_STAMP): pyproject.toml $(VENV)/.torch
	$(PY) -m pip install -q -e ".[fast]"
	touch $@

$(STUDY_STAMP): pyproject.toml $(VENV)/.torch
	$(PY) -m pip install -q -e ".[fast,optimal,plots]"
	touch $@

lint: $(STAMP)
	$(VENV)/bin/ruff check softland tests docs/api.py

# the API reference (pdoc, every module): docs/api/index.html; make test builds it, so CI sees it build
docs: $(STAMP)
	$(PY) docs/api.py docs/api

test: lint docs
	$(PY) -m pytest -n 2 --dist loadgroup  # two workers, one per core; the quick study stays on one

# the plans and fuel bounds the suite flies, solved from nothing and shipped in tests/data/cache (tests/conftest.py)
test-cache: $(STAMP)
	SOFTLAND_TEST_CACHE=rebuild $(PY) -m pytest -n 2 --dist loadgroup -q

train: $(TRAIN_STAMP)
	$(PY) -m softland.train --algo sac

reproduce: $(STUDY_STAMP)
	$(PY) -m softland.experiments experiments/paper.yaml

bench: $(STAMP)
	$(PY) -m softland.bench sim
	$(PY) -m softland.bench update

clean:
	rm -rf $(VENV)
