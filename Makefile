# The companion's two commands:
#   make book   build the HTML book into _build/html (notebooks executed through the cache)
#   make test   unit tests + doctests, nbval over every notebook (reverse order, each alone), strict book build
#               (forced execution), its figures and ledger against the committed ones, a headless-Chromium
#               check of the built pages, and a check that no tracked file was modified
# Both create the virtual environment .venv from requirements.txt when it is missing; neither writes a tracked
# file (outputs go to _build/outputs). make figures refreshes the committed figures/ from a strict build.
# Other targets: make env | figures | notebooks | notebook NB=05_experiment | clean | distclean | help

SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.companion-installed
BUILD := _build
JB_STRICT := -W -n --keep-going
CELL_TIMEOUT := 600
# Warnings are errors in the kernels the book build starts (nbval's get it from conftest.py): overflow, invalid
# value and divide by zero raise instead of printing to stderr. Printed NaNs and stderr are refused afterwards.
JB_ENV := PYTHONWARNINGS=error::RuntimeWarning
CHECK_BUILT := $(BIN)/python tools/check_outputs.py --fresh $(BUILD)/jupyter_execute
OUTPUTS := $(BUILD)/outputs

# Numbers must not drift with the machine: one BLAS/OpenMP thread, no GUI backend. numba's batched closed-loop
# kernels may use two threads: each run is computed whole by one thread, so results do not depend on the count
# (tests/test_closedloop.py checks 1 against 2 bit for bit).
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
export NUMBA_NUM_THREADS := 2
export MPLBACKEND := Agg
export PYTHONHASHSEED := 0
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# Publishing: the public repository URL for the launch and repository buttons (see README, "Publishing").
BOOK_REPOSITORY_URL ?=
export BOOK_REPOSITORY_URL

.PHONY: help env book figures test test-unit test-notebooks test-book test-outputs test-other-blas test-browser test-tree \
	notebooks notebook clean distclean pdf test-pdf

help:
	@sed -n '1,10p' Makefile | sed 's/^# \{0,1\}//'

# ---------------------------------------------------------------------------------------------------------
# Environment: .venv from requirements.txt (every pin exact), then dqlib itself, editable, without deps.
$(STAMP): requirements.txt requirements-nodeps.txt pyproject.toml
	@if [ ! -x $(BIN)/python ]; then \
	  echo ">>> creating $(VENV) with $(PYTHON)"; \
	  $(PYTHON) -m venv $(VENV) || exit 1; \
	fi
	@start=$$(date +%s); \
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r requirements.txt && \
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps -r requirements-nodeps.txt && \
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps -e . && \
	echo ">>> environment ready in $$(( $$(date +%s) - start )) s ($$(du -sh $(VENV) | cut -f1) in $(VENV))"
	@touch $(STAMP)

env: $(STAMP)

# ---------------------------------------------------------------------------------------------------------
# The book. The execution cache (_build/.jupyter_cache) is kept between `make book` runs; the HTML and the
# doctrees are not, so every warning of every page is seen on every build.
book: $(STAMP)
	@rm -rf $(BUILD)/html $(BUILD)/.doctrees $(BUILD)/jupyter_execute
	@$(BIN)/python tools/book_config.py $(BUILD)/config/_config.yml
	@start=$$(date +%s); \
	if $(JB_ENV) $(BIN)/jupyter-book build . --config $(BUILD)/config/_config.yml $(JB_STRICT) && $(CHECK_BUILT); then \
	  echo; echo "==== make book: built in $$(( $$(date +%s) - start )) s ===="; \
	else \
	  echo; echo "==== make book: FAILED after $$(( $$(date +%s) - start )) s (warnings are errors; see above) ===="; \
	  exit 1; \
	fi
	@if [ -x "$${CHROMIUM:-/usr/bin/chromium}" ] || command -v "$${CHROMIUM:-chromium}" >/dev/null; then \
	  $(MAKE) --no-print-directory -o $(STAMP) pdf; \
	else echo "note: no Chromium, so no PDF (sudo apt-get install -y chromium poppler-utils, then make pdf)"; fi
	@echo "Open file://$(CURDIR)/$(BUILD)/html/index.html (the PDF: $(BUILD)/html/companion.pdf)"

# ---------------------------------------------------------------------------------------------------------
# The tests. Every step runs even when an earlier one fails, then a summary is printed; the exit status is
# non-zero when any step failed. The steps run as sub-makes with the environment stamp taken as up to date
# (-o: `test` itself depends on it, and make does not pass -o down).
TEST_STEPS := test-unit test-notebooks test-book test-outputs test-other-blas test-pdf test-browser test-tree

test: $(STAMP)
	@status=0; passed=0; failed=0; summary=""; \
	export TREE_BEFORE="$$($(TREE_STATE))"; \
	for step in $(TEST_STEPS); do \
	  start=$$(date +%s); \
	  if $(MAKE) --no-print-directory -o $(STAMP) $$step; then result=PASS; passed=$$((passed+1)); \
	  else result=FAIL; failed=$$((failed+1)); status=1; fi; \
	  summary="$$summary$$(printf '\n  %-16s %s  (%d s)' $$step $$result $$(( $$(date +%s) - start )))"; \
	done; \
	echo; echo "==== make test summary ===="; echo "$$summary" | sed '/^$$/d'; \
	echo "steps: $$passed passed, $$failed failed"; \
	exit $$status

test-unit: $(STAMP)
	@echo; echo "==== unit tests (pytest tests) and docstring examples (pytest --doctest-modules dqlib) ===="
	@$(BIN)/python -m pytest -q -p no:cacheprovider tests && \
	$(BIN)/python -m pytest -q -p no:cacheprovider --doctest-modules dqlib

# conftest.py runs the notebooks in reverse order, each in a fresh kernel with its own empty DQLIB_OUTPUT_DIR
# (none can read what another wrote), turns RuntimeWarnings into errors, and compares printed numbers to their
# printed precision (tools/printed_numbers.py).
test-notebooks: $(STAMP)
	@echo; echo "==== nbval: re-execute every notebook in book/ alone, in reverse order, and compare with the stored outputs ===="
	@$(BIN)/python -m pytest -q -p no:cacheprovider --nbval --nbval-current-env \
	  --nbval-cell-timeout=$(CELL_TIMEOUT) --nbval-sanitize-with tests/nbval_sanitize.cfg book/

test-book: $(STAMP)
	@echo; echo "==== strict book build: clean $(BUILD), every notebook executed afresh, -W -n --keep-going ===="
	@rm -rf $(BUILD)
	@$(BIN)/python tools/book_config.py $(BUILD)/config/_config.yml --execute force
	@start=$$(date +%s); \
	$(JB_ENV) $(BIN)/jupyter-book build . --config $(BUILD)/config/_config.yml $(JB_STRICT) && $(CHECK_BUILT) && \
	echo "book built in $$(( $$(date +%s) - start )) s"

# What the strict build drew and recorded, against the committed copies, by what they show (RMS tolerance for
# figures, 6 significant digits for the ledger); `make figures` refreshes the committed copies.
test-outputs: $(STAMP)
	@echo; echo "==== outputs of the strict build ($(OUTPUTS)) against the committed figures/ ===="
	@$(BIN)/python tools/compare_outputs.py $(OUTPUTS) figures

# The strict build again with OpenBLAS's kernels for another CPU (OPENBLAS_CORETYPE=Prescott: SSE3, other blocking),
# compared with the committed figures and ledger: BLAS round-off changes in the last digits wherever NumPy, SciPy or
# the LMI solver use it, as on a reader's machine, and what is stored must not depend on it.
test-other-blas: $(STAMP)
	@echo; echo "==== the strict build with another CPU's BLAS kernels (OPENBLAS_CORETYPE=Prescott), against figures/ ===="
	@OPENBLAS_CORETYPE=Prescott $(MAKE) --no-print-directory -o $(STAMP) test-book test-outputs

# Tracked files as `make test` found them (TREE_BEFORE, set by `test`: your own uncommitted edits are not the
# tests' doing) or, run alone, a clean tree; a fresh clone, as in CI, must stay clean.
TREE_STATE := git status --porcelain --untracked-files=no; git diff HEAD | sha1sum
test-tree:
	@echo; echo "==== no tracked file modified by the build or the tests ===="
	@if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then echo "not a git checkout: skipped"; \
	elif [ "$$($(TREE_STATE))" != "$${TREE_BEFORE-$$(printf '' | sha1sum)}" ]; then \
	  git status --porcelain --untracked-files=no; echo "tracked files were modified by the build or the tests"; exit 1; \
	else echo "git status: as before the tests ($$(git status --porcelain --untracked-files=no | wc -l) files edited by you)"; fi

# The committed figures and ledger: exactly the outputs of a strict build (the only target that writes them).
figures: $(STAMP)
	@$(MAKE) --no-print-directory -o $(STAMP) test-book
	@$(BIN)/python tools/compare_outputs.py --refresh $(OUTPUTS) figures

test-browser: $(STAMP)
	@echo; echo "==== headless Chromium over $(BUILD)/html: MathJax typeset, images load, links resolve, no network ===="
	@$(BIN)/python tests/browser/check_book.py $(BUILD)/html --screenshots $(BUILD)/screenshots

# ---------------------------------------------------------------------------------------------------------
# The whole book as one A4 PDF: a single-HTML build from the stored notebook outputs (the ones nbval
# checks), printed by headless Debian Chromium through Playwright (tools/build_pdf.py, offline). The PDF is
# copied next to the HTML book, whose intro links to it. `make book` ends with this target.
PDF := $(BUILD)/pdf/companion.pdf

pdf: $(STAMP)
	@rm -rf $(BUILD)/singlehtml $(BUILD)/pdf
	@mkdir -p $(BUILD)
	@$(BIN)/python tools/book_config.py $(BUILD)/config/_config_pdf.yml --execute off
	@start=$$(date +%s); \
	$(BIN)/jupyter-book build . --config $(BUILD)/config/_config_pdf.yml --builder custom \
	  --custom-builder singlehtml $(JB_STRICT) > $(BUILD)/singlehtml.log 2>&1 \
	  || { cat $(BUILD)/singlehtml.log; echo "==== make pdf: single-HTML build FAILED ===="; exit 1; }; \
	$(BIN)/python tools/build_pdf.py $(BUILD)/singlehtml --out $(PDF) --copy-to $(BUILD)/html && \
	echo "==== make pdf: built in $$(( $$(date +%s) - start )) s ===="

test-pdf: pdf
	@echo; echo "==== the PDF (page count, box titles, equations, no clipped code) and the pages' equation numbers ===="
	@BOOK_BUILT_REQUIRED=1 $(BIN)/python -m pytest -q -p no:cacheprovider tests/test_pdf.py tests/test_equation_numbers.py

# ---------------------------------------------------------------------------------------------------------
# Re-execute the stored notebooks in place (top to bottom, one fresh kernel each), as nbval will compare them.
notebooks: $(STAMP)
	@$(BIN)/python tools/execute_notebooks.py --timeout $(CELL_TIMEOUT)

notebook: $(STAMP)
	@test -n "$(NB)" || { echo "usage: make notebook NB=05_experiment"; exit 2; }
	@$(BIN)/python tools/execute_notebooks.py --timeout $(CELL_TIMEOUT) "book/$(notdir $(basename $(NB))).ipynb"

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV) *.egg-info .pytest_cache .hypothesis
