# The companion's two commands:
#   make book   build the HTML book into _build/html (notebooks executed through the cache)
#   make test   unit tests + doctests, nbval over every notebook, strict book build (forced execution),
#               and a headless-Chromium check of the built pages
# Both create the virtual environment .venv from requirements.txt when it is missing.
# Other targets: make env | notebooks | notebook NB=05_experiment | clean | distclean | help

SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.companion-installed
BUILD := _build
JB_STRICT := -W -n --keep-going
CELL_TIMEOUT := 600

# Numbers must not drift with the machine: one BLAS/OpenMP thread, no GUI backend.
export OMP_NUM_THREADS := 1
export OPENBLAS_NUM_THREADS := 1
export MKL_NUM_THREADS := 1
export NUMBA_NUM_THREADS := 1
export MPLBACKEND := Agg
export PYTHONHASHSEED := 0
export PYDEVD_DISABLE_FILE_VALIDATION := 1
# Publishing: the public repository URL for the launch and repository buttons (see README, "Publishing").
BOOK_REPOSITORY_URL ?=
export BOOK_REPOSITORY_URL

.PHONY: help env book test test-unit test-notebooks test-book test-browser notebooks notebook clean distclean pdf test-pdf

help:
	@sed -n '1,8p' Makefile | sed 's/^# \{0,1\}//'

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
	if $(BIN)/jupyter-book build . --config $(BUILD)/config/_config.yml $(JB_STRICT); then \
	  echo; echo "==== make book: built in $$(( $$(date +%s) - start )) s ===="; \
	else \
	  echo; echo "==== make book: FAILED after $$(( $$(date +%s) - start )) s (warnings are errors; see above) ===="; \
	  exit 1; \
	fi
	@if [ -x "$${CHROMIUM:-/usr/bin/chromium}" ] || command -v "$${CHROMIUM:-chromium}" >/dev/null; then \
	  $(MAKE) --no-print-directory pdf; \
	else echo "note: no Chromium, so no PDF (sudo apt-get install -y chromium poppler-utils, then make pdf)"; fi
	@echo "Open file://$(CURDIR)/$(BUILD)/html/index.html (the PDF: $(BUILD)/html/companion.pdf)"

# ---------------------------------------------------------------------------------------------------------
# The tests. Every step runs even when an earlier one fails, then a summary is printed; the exit status is
# non-zero when any step failed.
TEST_STEPS := test-unit test-notebooks test-book test-pdf test-browser

test: $(STAMP)
	@status=0; passed=0; failed=0; summary=""; \
	for step in $(TEST_STEPS); do \
	  start=$$(date +%s); \
	  if $(MAKE) --no-print-directory $$step; then result=PASS; passed=$$((passed+1)); \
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

test-notebooks: $(STAMP)
	@echo; echo "==== nbval: re-execute every notebook in book/ and compare with the stored outputs ===="
	@$(BIN)/python -m pytest -q -p no:cacheprovider --nbval --nbval-current-env \
	  --nbval-cell-timeout=$(CELL_TIMEOUT) --nbval-sanitize-with tests/nbval_sanitize.cfg book/

test-book: $(STAMP)
	@echo; echo "==== strict book build: clean $(BUILD), every notebook executed afresh, -W -n --keep-going ===="
	@rm -rf $(BUILD)
	@$(BIN)/python tools/book_config.py $(BUILD)/config/_config.yml --execute force
	@start=$$(date +%s); \
	$(BIN)/jupyter-book build . --config $(BUILD)/config/_config.yml $(JB_STRICT) && \
	echo "book built in $$(( $$(date +%s) - start )) s"

test-browser: $(STAMP)
	@echo; echo "==== headless Chromium over $(BUILD)/html: MathJax typeset, images load, links resolve, no network ===="
	@$(BIN)/python tests/browser/check_book.py $(BUILD)/html --screenshots $(BUILD)/screenshots

# ---------------------------------------------------------------------------------------------------------
# The whole book as one A4 PDF (PUB): a single-HTML build from the stored notebook outputs (the ones nbval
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
