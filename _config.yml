# Jupyter Book 1.x configuration for the companion to
# Figueredo, Adorno, Ishihara and Borges, "Robust kinematic control of manipulator robots using dual
# quaternion representation", ICRA 2013.
#
# `make book` builds with this file as it is (notebooks executed through the cache in _build/.jupyter_cache).
# `make test` builds with a derived copy (tools/book_config.py --execute force) so every notebook is executed
# afresh in CI. Both builds are strict (-W -n --keep-going on a clean _build).

title: "Robust kinematic control with dual quaternions: a reproducible companion"
author: "The companion's contributors"
copyright: "2025"
logo: ""

# The book's root is the repository root (so `figures/` and `dqlib/` are reachable); build only what _toc.yml
# lists, and never scan the virtual environment or build folders.
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv
  - .git
  - "**.ipynb_checkpoints"
  - .jupyter_cache
  - .pytest_cache
  - .hypothesis
  - README.md
  - benchmarks
  - tests
  - tools
  - dqlib
  - "*.egg-info"

execute:
  execute_notebooks: cache   # `make test` switches this to `force` (see tools/book_config.py)
  cache: ""                   # default: _build/.jupyter_cache, wiped with _build
  timeout: 600                # seconds per cell; the heaviest cells (robot-in-the-loop sweeps) take well under this
  run_in_temp: false          # notebooks run with the working directory book/ (they write ../figures/)
  allow_errors: false
  stderr_output: show

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - html_image
    - substitution
    - tasklist
  # Jupyter Book 1.0.4 copies only myst_enable_extensions, myst_url_schemes and myst_substitutions from
  # `parse:`; every other MyST option must go under `sphinx: config:` (below), or it is silently ignored.

bibtex_bibfiles:
  - references.bib

html:
  # The repository, issues and edit buttons link to the repository URL below. tools/book_config.py turns the
  # issues and edit buttons on only when that URL is a real one (not the placeholder), so a build never shows
  # a button that leads nowhere.
  use_repository_button: true
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  baseurl: ""
  extra_footer: >-
    Built with Jupyter Book from stored, executed notebooks; every number on these pages is re-checked by
    <code>make test</code>.

# The launch button (Binder) and the repository, issues and edit buttons need the public repository's address.
# There is no public repository yet: the URL below is a PLACEHOLDER. A publisher sets the real one either by
# editing `url:` here or, without editing, with `make book BOOK_REPOSITORY_URL=https://github.com/OWNER/REPO`
# (tools/book_config.py substitutes it). See README.md, "Publishing".
repository:
  url: https://github.com/PLACEHOLDER-OWNER/PLACEHOLDER-REPOSITORY
  path_to_book: ""
  branch: main

# Binder only: it builds the repository's own environment (requirements.txt, runtime.txt, postBuild), so a
# launched notebook imports dqlib. There is no Colab button: Colab would open a notebook without the package
# (dqlib is not published on PyPI), and its first cell would fail.
launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: "https://mybinder.org"
  thebe: false

sphinx:
  extra_extensions:
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
    - sphinx.ext.viewcode      # "[source]" links from the API reference to dqlib's highlighted source
    - sphinx_proof             # numbered Definition 1, Theorems 1-2, Corollary 1, Remark 1 boxes ({prf:ref})
    - sphinx-mathjax-offline   # bundles MathJax 3 into _static/mathjax: math renders with no network
  local_extensions:
    sphinx_pyrefs: tools/      # links docstring references to re-exported dqlib names (tools/sphinx_pyrefs.py)
    sphinx_book_assets: tools/ # MathJax on every page: titles with math appear in every page's navigation
  config:
    # Strictness: a notebook that raises fails the build (the default only warns and carries on).
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    nb_merge_streams: true
    # Markdown that a cell displays (IPython.display.Markdown, e.g. the report's ledger tables) is parsed as
    # MyST, so tables render; the default, plain CommonMark, has no tables.
    nb_render_markdown_format: myst
    # MyST options that Jupyter Book ignores under `parse:` (see there): anchors for headings down to ###, so
    # [text](#a-heading) links resolve; and $$...$$ inside a paragraph is display math, as in the notebooks.
    myst_heading_anchors: 3
    myst_dmath_double_inline: true
    # Download buttons give the notebook file (.ipynb) rather than showing its JSON: _static/download-ipynb.js
    html_js_files: ["download-ipynb.js"]
    # Print styles (A4, article only, wrapped code): for readers printing a page and for the whole-book PDF
    # (make pdf, tools/build_pdf.py).
    html_css_files: ["print.css"]
    # Citations (sphinxcontrib-bibtex, loaded by Jupyter Book): author-year in the text.
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    # MathJax: sphinx-mathjax-offline sets mathjax_path to its bundled copy (_static/mathjax/tex-chtml.js);
    # no CDN URL anywhere (tests/browser/check_book.py checks every page, and fails on TeX errors).
    # Book-wide macros (listed on book/notation.md): \dq{x} is the paper's underlined dual quaternion,
    # \vecop its vec operator of eq. (1).
    mathjax3_config:
      tex:
        macros:
          dq: ["\\underline{\\boldsymbol{#1}}", 1]
          vecop: "\\operatorname{vec}"
    # API reference (book/api.md): numpydoc docstrings through napoleon. Types are shown as text, not as
    # cross-references, because -n (nitpicky) would otherwise fail on `ndarray`, `array_like`, ... for which
    # no offline inventory exists (intersphinx would need the network).
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_use_ivar: true
    autodoc_typehints: none
    autodoc_member_order: bysource
    autodoc_default_options:
      members: true
      undoc-members: true
      show-inheritance: false
    # -n stays on for every cross-reference of the book ({ref}, {eq}, {numref}, {doc}, {cite}, and references
    # to dqlib's own objects). Ignored, narrowly: Python types written as text in docstrings ("numpy.ndarray,
    # shape (..., 8)") and targets outside dqlib (no offline inventory for numpy/scipy).
    nitpick_ignore_regex:
      - ["py:class", "(?!dqlib\\.).*"]
      - ["py:(func|meth|mod|data|obj)", "(numpy|scipy|matplotlib|cvxpy)(\\..*)?"]
