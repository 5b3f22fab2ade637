# The README's two commands: `make demo` (the main job) and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# CPU build of torch: the wheel lies on this machine's disk; a plain `torch` pulls CUDA.
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[dev,sam3,ray]'
	@command -v dot >/dev/null || (apt-get update -qq && apt-get install -y -qq graphviz >/dev/null)
	# Viewer tests drive Debian's chromium through Playwright (never `playwright install`).
	@test -x /usr/bin/chromium || (apt-get update -qq && apt-get install -y -qq chromium >/dev/null)
	touch $(STAMP)

# The Lego task tree end to end in sim with the shipped policy (policies/lego_stack) doing the
# insert, perceiving with the classical adapter (no ground truth); writes
# runs/<time>-lego_stack/ with report.md, video-000.mp4 and trace.sqlite.
demo: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/crux eval trees/lego_stack.yaml --task lego_stack \
		--trials 1 --seed 0 --video --trace

test: $(STAMP)
	MUJOCO_GL=egl $(PY) -m pytest -q

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(STAMP)
	MUJOCO_GL=egl $(PY) bench/tick_overhead.py

clean:
	rm -rf $(VENV)
