# Two-command workflow: `make demo` (main job) and `make test` (whole suite).
# Both create .venv on first use and install everything from requirements*.txt.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= results

.PHONY: demo test bench install clean

$(STAMP): requirements.txt requirements-test.txt setup.py
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python 3.11+ required, found " + sys.version' 
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements-test.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	# wheels of the runtime dependencies for test/install (pip install of the package into a fresh
	# venv inside the private network namespace, where no index is reachable)
	$(BIN)/python -m pip download --quiet -d $(VENV)/wheelhouse -r requirements.txt setuptools wheel
	$(BIN)/python -m awoisv_ros.sim.fast_rhs   # compile the truth plant's kernel into numba's disk cache once
	touch $(STAMP)

install: $(STAMP)

# Main job: the one-command HIL run of Case 3 (every node its own process, sim time, all traffic
# kept on this machine, no root and no vcan needed), then the report from its bag.
demo: $(STAMP)
	$(BIN)/awoisv-hil --scenario case3 --out $(OUT)/hil

# The linter first (ruff.toml), then the suite; pytest exit code 5 (nothing collected) counts as
# a failure, not a pass.
test: $(STAMP)
	$(BIN)/ruff check .
	tools/in_private_netns.sh $(BIN)/python -m pytest -q test; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; exit $$rc

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run --out $(OUT)/bench

clean:
	rm -rf $(VENV) build install log $(OUT)
