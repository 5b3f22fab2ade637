# The README's two commands: `make demo` (the main job) and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# The franka-sim protocol server (the Franka network protocol over MuJoCo) pins numpy 1.26 and
# mujoco<3.3: it gets a venv of its own and runs as a separate process, as a robot would.
FS_VENV  := .venv-franka-sim
FS_STAMP := $(FS_VENV)/.installed

.PHONY: demo test lint bench clean lock franka-sim

# Every version comes from requirements.lock (`make lock` rewrites it); the project itself is
# installed without resolving anything, against the lock's own setuptools. The lock pins pip,
# setuptools and the CPU build of torch (its wheel lies on this machine's disk; a plain `torch`
# pulls CUDA). pip stays quiet (make test's output is pytest's); one line per step says what
# the first run is doing, torch (the largest wheel) a step of its own.
$(STAMP): pyproject.toml requirements.lock
	@echo "make: setting up $(VENV), once (2-6 min); step 1/6: the virtual environment"
	@$(PYTHON) -m venv $(VENV)
	@echo "make: step 2/6: pip and setuptools at the lock's versions"
	@$(PY) -m pip install --quiet $$(grep -E '^(pip|setuptools)==' requirements.lock)
	@echo "make: step 3/6: torch, CPU build (the largest wheel)"
	@$(PY) -m pip install --quiet --no-deps $$(grep -E '^torch==' requirements.lock)
	@echo "make: step 4/6: the other $$(($$(grep -c '==' requirements.lock) - 3)) pinned packages (the longest step: 1.5-4 min)"
	@$(PY) -m pip install --quiet -r requirements.lock
	@echo "make: step 5/6: crux itself (editable), then pip check"
	@$(PY) -m pip install --quiet --no-deps --no-build-isolation -e .
	@$(PY) -m pip check
	@echo "make: step 6/6: Graphviz and Chromium from Debian if missing"
	@command -v dot >/dev/null || (apt-get update -qq && apt-get install -y -qq graphviz >/dev/null)
	@# Viewer tests drive Debian's chromium through Playwright (never `playwright install`).
	@test -x /usr/bin/chromium || (apt-get update -qq && apt-get install -y -qq chromium >/dev/null)
	@touch $(STAMP)
	@echo "make: $(VENV) ready"

$(FS_STAMP): requirements-franka-sim.lock
	$(PYTHON) -m venv $(FS_VENV)
	$(FS_VENV)/bin/python -m pip install --quiet --no-deps -r requirements-franka-sim.lock
	$(FS_VENV)/bin/python -m pip check
	touch $(FS_STAMP)

# The franka-sim server in the foreground on loopback, for `--cell cells/franka_sim.yaml`
# (ports 1337 and 1338; Ctrl-C stops it). The model is the cell's FR3 (sim/franka_sim_model.py);
# -P keeps tests/support (where tests/support/franka_sim.py is) off the path of `import franka_sim`.
franka-sim: $(STAMP) $(FS_STAMP)
	$(PY) -m sim.franka_sim_model $(FS_VENV)/fr3.xml
	FR3_MJCF=$(FS_VENV)/fr3.xml $(FS_VENV)/bin/python -P tests/support/franka_sim_serve.py

# Re-resolve every dependency (after a change to pyproject.toml, or to take newer releases):
# a throw-away venv gets the CPU torch and the project with all its extras, and its exact
# versions become requirements.lock. Review the diff, run `make clean test`, commit both.
lock:
	rm -rf .lock-venv
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet --upgrade pip
	.lock-venv/bin/python -m pip install --quiet torch==2.13.0
	.lock-venv/bin/python -m pip install --quiet '.[dev,sam3,ray,lerobot,sim]'
	{ echo "# Every version \`make\` installs. Written by \`make lock\` on $$(date -u +%F); do not edit."; \
	  .lock-venv/bin/python -m pip freeze --all --exclude crux; } > requirements.lock.tmp
	mv requirements.lock.tmp requirements.lock
	rm -rf .lock-venv build

# The Lego task tree end to end in sim with the shipped policy (policies/lego_stack) doing the
# insert, perceiving with the classical adapter (no ground truth); writes
# runs/<time>-lego_stack/ with report.md, video-000.mp4 and trace.sqlite.
demo: $(STAMP)
	MUJOCO_GL=egl $(VENV)/bin/crux eval trees/lego_stack.yaml --task lego_stack \
		--trials 1 --seed 0 --video --trace

test: $(STAMP) $(FS_STAMP)
	# The live 1 kHz loops first, on their own (the live_loop marker, tests/conftest.py); then the rest on
	# two pytest-xdist workers, one per core (tests/conftest.py keeps each file on one worker).
	MUJOCO_GL=egl $(PY) -m pytest -q -m live_loop
	MUJOCO_GL=egl $(PY) -m pytest -q -n 2 --dist loadgroup -m "not live_loop"

# Style, then the type gate: mypy over crux/ behaviours/ skills/ sim/ ([tool.mypy] in
# pyproject.toml) at zero errors.
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	MUJOCO_GL=egl $(PY) bench/tick_overhead.py

clean:
	rm -rf $(VENV) $(FS_VENV)
