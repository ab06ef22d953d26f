"""Test-session settings shared by every pytest run of the companion (unit tests, doctests, nbval).

Set before numpy, numba or matplotlib is imported anywhere, and inherited by the Jupyter kernels that
nbval starts, so that numbers do not depend on the machine's core count or display:
one BLAS/OpenMP thread and matplotlib's non-interactive Agg backend. The Makefile exports the same values;
setting them here too covers a plain ``pytest`` run by hand. ``DQLIB_OUTPUT_DIR`` points to a temporary
directory for the session, so nothing a test writes through :mod:`dqlib.output` lands in the checkout.

Three more rules for nbval runs (``pytest --nbval book/``), each a hook below:

* warnings are errors in the kernels: ``PYTHONWARNINGS=error::RuntimeWarning`` (overflow, invalid value,
  divide by zero, SciPy's LinAlgWarning) is inherited by every kernel, so such a warning fails its cell; a
  cell that writes to stderr or prints a NaN fails too, whatever its stored output says;
* outputs are compared by what they print, not byte for byte: nbval's sanitized strings compare through
  ``tools/printed_numbers.py`` (same text, numbers to their printed precision; see tests/nbval_sanitize.cfg);
* every notebook runs alone: in reverse file order, each in a fresh kernel with its own empty
  ``DQLIB_OUTPUT_DIR``, so nothing one notebook writes is visible to another and no page can lean on the
  alphabetical order (the strict book build runs them alphabetically, so both orders are exercised).
"""

import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

_DETERMINISTIC_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "2",   # batched loops only; a run is computed by one thread (results independent of it)
    "MPLBACKEND": "Agg",
    "PYDEVD_DISABLE_FILE_VALIDATION": "1",
}
#: Inherited by kernels and subprocesses only (this process parsed its warning options already).
KERNEL_WARNINGS = "error::RuntimeWarning"

for _name, _value in _DETERMINISTIC_ENV.items():
    os.environ[_name] = _value
os.environ["PYTHONWARNINGS"] = KERNEL_WARNINGS

sys.path.insert(0, str(Path(__file__).resolve().parent / "tools"))
import check_outputs  # noqa: E402
import printed_numbers  # noqa: E402


def pytest_report_header(config):
    return "companion env: " + ", ".join(f"{k}={v}" for k, v in _DETERMINISTIC_ENV.items())


def _nbval_active(config):
    return bool(getattr(config.option, "nbval", False) or getattr(config.option, "nbval_lax", False))


def pytest_configure(config):
    # Whatever a test writes through dqlib.output goes to a temporary directory, never into the checkout.
    config._dqlib_output_root = tempfile.mkdtemp(prefix="dqlib-test-outputs-")
    os.environ["DQLIB_OUTPUT_DIR"] = os.path.join(config._dqlib_output_root, "session")
    if not _nbval_active(config):
        return
    from nbval.plugin import IPyNbCell

    if getattr(IPyNbCell.sanitize, "compares_printed_numbers", False):
        return
    regex_sanitize = IPyNbCell.sanitize

    def sanitize(self, text):
        text = regex_sanitize(self, text)
        return printed_numbers.Printed(text) if isinstance(text, str) else text

    sanitize.compares_printed_numbers = True
    IPyNbCell.sanitize = sanitize


def pytest_unconfigure(config):
    root = getattr(config, "_dqlib_output_root", None)
    if root:
        shutil.rmtree(root, ignore_errors=True)


def _notebook_of(item):
    from nbval.plugin import IPyNbFile

    return item.parent if isinstance(item.parent, IPyNbFile) else None


def pytest_collection_modifyitems(session, config, items):
    if not _nbval_active(config):
        return
    others, notebooks = [], {}
    for item in items:
        nb = _notebook_of(item)
        (notebooks.setdefault(nb, []) if nb is not None else others).append(item)
    items[:] = others + [cell for nb in reversed(list(notebooks)) for cell in notebooks[nb]]


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    # Runs before nbval starts the notebook's kernel (the parent's setup): give it its own empty output dir.
    nb = _notebook_of(item)
    if nb is None or getattr(nb, "_dqlib_output_dir", None):
        return
    nb._dqlib_output_dir = tempfile.mkdtemp(prefix=Path(str(nb.fspath)).stem + "-",
                                            dir=item.config._dqlib_output_root)
    os.environ["DQLIB_OUTPUT_DIR"] = nb._dqlib_output_dir


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    result = yield
    nb = _notebook_of(item)
    if nb is not None:
        found = check_outputs.output_problems(getattr(item, "test_outputs", None) or [], fresh=True,
                                              round_off=check_outputs.checks_round_off(nb.fspath))
        if found:
            raise AssertionError(f"{item.nodeid}: " + "; ".join(found))
    return result
