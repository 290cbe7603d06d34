# Every target creates the environment first when it is missing (or older than pyproject.toml).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: env train test test-fast demo data repro bench bench-physics regenerate docs clean

# Python keeps the bytecode of each module it imports (where PYTHONDONTWRITEBYTECODE is set, as on
# this project's machines, every process would compile torch, MLflow and Lightning again, 12 s a
# start): the environment is installed uncompiled, and a module is compiled the first time it is used.
unexport PYTHONDONTWRITEBYTECODE

env: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python tools/venv_install.py $(BIN)/python -e '.[dev]'  # uv where it installs (10 s), else pip (2 min)
	touch $(STAMP)

# The main job: the FE dataset (built first when missing), then the surrogate, tracked in MLflow
# (mlflow.db) and saved to models/tpu95a, reports/tpu95a. What each part takes: docs/results.md.
train: $(STAMP)
	$(BIN)/python train.py +experiment=tpu95a

# Lint and format check first (ruff, configured in pyproject.toml), then the whole suite.
test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/python -m pytest -q

# The loop while editing: everything but the tests marked slow, on two workers (pytest-xdist).
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow" -n 2

demo: $(STAMP)
	$(BIN)/surrogate solve --a 0.8 --h 10 --force 3 --a1 37.5 --a2 37.5 --e2 1 --plot reports/demo_grasp.png

# The FE dataset of the tpu95a experiment, through its DVC stage (resumes if interrupted).
data: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/dvc repro generate

# All DVC stages: generate, train, then evaluate.
repro: $(STAMP)
	PATH=$(CURDIR)/$(BIN):$$PATH $(BIN)/dvc repro

# The speed and accuracy benchmarks behind docs/results.md (fresh_train.py: a clean clone's make train).
bench: $(STAMP)
	$(BIN)/python benchmarks/fe.py
	$(BIN)/python benchmarks/profile_fe.py
	$(BIN)/python benchmarks/pareto.py
	$(BIN)/python benchmarks/generate.py
	$(BIN)/python benchmarks/speedup.py
	$(BIN)/python benchmarks/design_selection.py
	$(BIN)/python benchmarks/feasibility.py
	$(BIN)/python benchmarks/capacity_data.py
	$(BIN)/python benchmarks/fit_steps.py
	$(BIN)/python benchmarks/selection_seeds.py
	$(BIN)/python benchmarks/recipe_regret.py
	$(BIN)/python benchmarks/fit_denormals.py
	$(MAKE) docs

# The physics checks behind docs/physics.md (the 3D strip takes most of the time; design_choices.py and
# metrics_by_box.py need the trained model), then the pages. `make docs` alone redraws docs/physics.md, docs/results.md
# and the README's headline table from reports/ and reports/benchmarks/*.json.
bench-physics: $(STAMP)
	$(BIN)/python benchmarks/continuum.py
	$(BIN)/python benchmarks/strip.py --rigid
	$(BIN)/python benchmarks/frame_models.py
	$(BIN)/python benchmarks/design_box.py
	$(BIN)/python benchmarks/design_choices.py
	$(BIN)/python benchmarks/metrics_by_box.py
	$(BIN)/python benchmarks/fold_search.py
	$(BIN)/python benchmarks/fe.py
	$(MAKE) docs

# After a change of the FE's results (simulate.FE_REVISION): every dataset, model and figure again,
# in the order they depend on each other, about 2.5 h on 2 cores (the datasets 5 min, the FE optima
# of the regret 30 min, the active job and its curve 70 min). First the datasets this FE refuses
# are removed (tools/stale_datasets.py lists them; each job would stop at them).
regenerate: $(STAMP)
	$(BIN)/python tools/stale_datasets.py --remove
	$(BIN)/python train.py +experiment=tpu95a
	$(BIN)/python -m surrogate.evaluate +experiment=tpu95a
	$(BIN)/python -m surrogate.evaluate +experiment=tpu95a evaluate.split=val
	$(BIN)/python -m surrogate.active +experiment=tpu95a_active
	$(MAKE) bench-physics
	$(MAKE) bench
	$(BIN)/python benchmarks/active_curve.py
	$(BIN)/python benchmarks/search_settings.py
	$(BIN)/python benchmarks/fresh_train.py --against 2276616
	$(MAKE) docs

docs: $(STAMP)
	$(BIN)/python -m surrogate.report

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis
