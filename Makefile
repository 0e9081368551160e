# Two commands do all set-up on a fresh machine with Python 3.11, 3.12 or 3.13:
#   make reproduce   runs the main job (creates .venv when missing)
#   make test        runs the test suite (creates .venv when missing; installs Debian's chromium for the
#                    browser test and Debian's octave for the export test when they are missing and this runs
#                    as root with apt-get)
# The interpreter for a new venv is the first of python3.11, python3.12, python3.13, python3 that runs and
# reports 3.11-3.13 (tools/find-python, which also looks at installed pyenv versions); PYTHON=... overrides it.
# VENV=... chooses another venv folder (CI uses .venv for 3.11 and .venv-3.12 for 3.12).
#
# Every package the two commands install (runtime, test, lint and type tools, and the build backend) has the
# exact version of requirements/lock.txt, for every supported Python (one universal lock with markers), and
# pip itself is PIP_VERSION: the same result on any fresh machine. pyproject.toml keeps compatible ranges for
# installing the package into one's own environment.
#   make lock        refreshes the lock to the newest versions the ranges allow (uv UV_VERSION); commit it
#   make drift       installs the newest versions (no lock) into .venv-latest and runs lint and test-fast
#                    there; it reports, it never fails (.ci/run calls it last)
#   make test-fast   the suite without the tests marked slow, notebook or browser (the edit-run loop)
PYTHON ?=
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= results
LOCK   := requirements/lock.txt
PIP_VERSION := 26.3.1
UV_VERSION  := 0.13.15

.PHONY: reproduce test test-fast lint lint-only venv browser octave python-check clean lock drift mutation

$(BIN)/.installed: pyproject.toml $(LOCK) | python-check
	@if [ ! -x $(BIN)/python ]; then \
	    py=$$(sh tools/find-python $(PYTHON)) || exit 1; \
	    echo "creating $(VENV) with $$py ($$($$py -c 'import platform; print(platform.python_version())'))"; \
	    $$py -m venv $(VENV) || exit 1; \
	fi
	$(BIN)/python -m pip install --quiet --disable-pip-version-check pip==$(PIP_VERSION)
	$(BIN)/python -m pip install --quiet -c $(LOCK) setuptools wheel
	$(BIN)/python -m pip install --quiet --no-build-isolation -c $(LOCK) -e '.[test]'
	touch $@

lock: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet uv==$(UV_VERSION)
	$(BIN)/python -m uv pip compile pyproject.toml --extra test --extra dev --universal --python-version 3.11 \
	    --upgrade --quiet -o $(LOCK)
	@echo "$(LOCK) refreshed: run make test, then commit it"

drift:
	@sh tools/drift $(LOCK) $(PYTHON)

# An existing venv made with another Python than an explicit PYTHON= is refused, not silently reused.
python-check:
	@if [ -n "$(PYTHON)" ] && [ -x $(BIN)/python ]; then \
	    want=$$(sh tools/find-python $(PYTHON)) || exit 1; \
	    v() { "$$1" -c 'import sys; print("%d.%d" % sys.version_info[:2])'; }; \
	    if [ "$$(v $$want)" != "$$(v $(BIN)/python)" ]; then \
	        echo "$(VENV) uses Python $$(v $(BIN)/python), not $$(v $$want) of PYTHON=$(PYTHON): remove it (make clean VENV=$(VENV)) or choose another VENV=..."; \
	        exit 1; \
	    fi; \
	fi

venv: $(BIN)/.installed

reproduce: $(BIN)/.installed
	$(BIN)/antenna-drake reproduce --out $(OUT) --force

lint: $(BIN)/.installed lint-only

lint-only:
	$(BIN)/python -m ruff check antenna_drake tests benchmarks
	$(BIN)/python -m mypy

# Debian's chromium for tests/test_browser_animation.py (Playwright drives it; no browser is downloaded).
browser:
	@if [ -x /usr/bin/chromium ] || command -v chromium >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing Debian's chromium for the browser test (apt-get)"; \
	    export DEBIAN_FRONTEND=noninteractive; \
	    apt-get install -y -qq chromium >/dev/null 2>&1 || \
	        { apt-get update -qq && apt-get install -y -qq chromium >/dev/null; } || \
	        echo "could not install chromium: the browser test will fail (ANTENNA_DRAKE_SKIP_BROWSER_TEST=1 skips it)"; \
	else \
	    echo "chromium is missing and cannot be installed here (needs root and apt-get): the browser test will fail (ANTENNA_DRAKE_SKIP_BROWSER_TEST=1 skips it)"; \
	fi

# Debian's Octave and its control package for tests/test_loop_export.py (the exported loop read by Octave);
# skipped, not failed, where it cannot be installed (about 1.5 min once with apt-get).
octave:
	@if command -v octave-cli >/dev/null 2>&1; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing Debian's octave and octave-control for the Octave export test (apt-get)"; \
	    export DEBIAN_FRONTEND=noninteractive; \
	    apt-get install -y -qq --no-install-recommends octave octave-control >/dev/null 2>&1 || \
	        { apt-get update -qq && apt-get install -y -qq --no-install-recommends octave octave-control >/dev/null; } || \
	        echo "could not install octave: the Octave export test is skipped"; \
	else \
	    echo "octave-cli is missing and cannot be installed here (needs root and apt-get): the Octave export test is skipped"; \
	fi

test: lint browser octave
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

test-fast: lint
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m "not slow and not notebook and not browser"

# Mutation testing (mutmut, locked) of MUTATE="module.py ..." against TESTS="tests/test_x.py ..." in a scratch
# copy of the checkout; prints the score per module (tools/mutation.py). Not part of make test.
mutation: $(BIN)/.installed
	$(BIN)/python -m pip install --quiet -c $(LOCK) mutmut
	MUTATE="$(MUTATE)" TESTS="$(TESTS)" $(BIN)/python tools/mutation.py

clean:
	rm -rf $(VENV) .pytest_cache
