# The two commands of the README: `make run` and `make test`. Both build .venv first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install run test test-fast lint bench results docs clean

# Rebuilt only when pyproject.toml changes (or .venv is missing).
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: install
	MUJOCO_GL=egl $(PY) scripts/run_cycle.py

test: lint
	MUJOCO_GL=egl $(PY) -m pytest -q -n 2

# The suite without the long end-to-end runs (`@pytest.mark.slow`): under 2 minutes, for the
# edit-test loop; `make test` runs everything.
test-fast: install
	MUJOCO_GL=egl $(PY) -m pytest -q -n 2 -m "not slow"

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	$(VENV)/bin/lint-imports

bench: install
	for b in benchmarks/bench_*.py; do $(PY) $$b || exit 1; done

# The saved runs behind the results pages (docs/runs/<study>/: each run's summary and
# figures, not its trajectories), then the pages. Minutes; run after a change to a study.
# docs/runs/gait_study* (optimize_gait.py: the six runs of the five-bound study, 2.5-5 min
# each on the 2-core machine with no other job, 8-9 min under a load of about 6; then
# `optimize_gait.py library --out gaits docs/runs/gait_study*` for the shipped library) and
# docs/runs/atlas (atlas.py run, about 40 min, then `atlas.py info --json STORE >
# summary.json`) are not remade here: rerun the commands their pages record and copy
# summary.json and the figures in by hand.
RESULTS := runs/results
results: install
	rm -rf $(RESULTS) && mkdir -p $(RESULTS)
	MUJOCO_GL=egl $(PY) scripts/crossval.py --out $(RESULTS)/crossval --periods 10 || test $$? = 1
	MUJOCO_GL=egl $(PY) scripts/crossval.py --out $(RESULTS)/crossval_precise --periods 10 --contact preset=precise || test $$? = 1
	MUJOCO_GL=egl $(PY) scripts/run_cycle.py --out $(RESULTS)/section_v --quiet
	$(PY) scripts/bifurcation.py --param h --num 200 --lyapunov --out $(RESULTS)/dynamics_h
	$(PY) scripts/bifurcation.py --param omega --num 200 --lyapunov --out $(RESULTS)/dynamics_omega
	for d in $(RESULTS)/*/; do n=$$(basename $$d); rm -rf docs/runs/$$n && mkdir -p docs/runs/$$n && \
	  cp $$d/*.json $$d/*.png docs/runs/$$n/; done
	$(MAKE) docs

# The results pages from the saved runs, then the site (into site/).
docs: install
	MUJOCO_GL=egl $(PY) scripts/report.py docs/runs/* --out docs/results --force
	$(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) build dist site *.egg-info
