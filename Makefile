# The two commands of the README: `make run` and `make test`. Both build .venv first.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install run test test-fast lint bench results docs browser katex clean

# Rebuilt only when pyproject.toml changes (or .venv is missing).
$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

install: $(STAMP)

run: install
	MUJOCO_GL=egl $(PY) scripts/run_cycle.py

test: lint browser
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
	$(PY) benchmarks/make_page.py

# The saved runs behind the results pages (docs/runs/<study>/: each run's summary and
# figures, not its trajectories), then the pages. Minutes; run after a change to a study.
# docs/runs/gait_study* (optimize_gait.py: the six runs of the five-bound study, 2.5-5 min
# each on the 2-core machine with no other job, 8-9 min under a load of about 6; then
# `optimize_gait.py library --out gaits docs/runs/gait_study*` for the shipped library) and
# docs/runs/atlas (atlas.py run, 8.4 min on 2 local workers at a load of 2.5-6, then `atlas.py info --json STORE >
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

# Headless Chromium for tests/test_site.py (the built site in a browser): installed from
# Debian when missing and apt-get is usable (as root); otherwise that test fails in one line,
# or skips with PD_MUJOCO_NO_BROWSER=1.
browser:
	@command -v chromium >/dev/null || command -v chromium-browser >/dev/null || \
	  { if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	      { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } || \
	        echo "make browser: apt-get could not install chromium: tests/test_site.py will fail"; \
	    else echo "make browser: no chromium and no apt-get as root: tests/test_site.py will fail (PD_MUJOCO_NO_BROWSER=1 skips it)"; fi; }

# The KaTeX the site typesets its math with, vendored into docs/assets/katex from npm
# (woff2 fonts only; katex.min.css trimmed to them). Rerun to change its version.
KATEX := 0.19.1
katex:
	rm -rf build/katex && mkdir -p build/katex docs/assets/katex/fonts
	cd build/katex && npm pack --silent katex@$(KATEX) && tar xzf katex-$(KATEX).tgz
	cp build/katex/package/dist/katex.min.js build/katex/package/dist/contrib/auto-render.min.js \
	  build/katex/package/LICENSE docs/assets/katex/
	cp build/katex/package/dist/fonts/*.woff2 docs/assets/katex/fonts/
	sed -E 's/,url\(fonts\/[^)]+\.woff\) format\("woff"\),url\(fonts\/[^)]+\.ttf\) format\("truetype"\)//g' \
	  build/katex/package/dist/katex.min.css > docs/assets/katex/katex.min.css

clean:
	rm -rf $(VENV) build dist site *.egg-info
