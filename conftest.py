"""Test-session settings shared by every pytest run of the companion (unit tests, doctests, nbval).

Set before numpy, numba or matplotlib is imported anywhere, and inherited by the Jupyter kernels that
nbval starts, so that numbers do not depend on the machine's core count or display:
one BLAS/OpenMP thread and matplotlib's non-interactive Agg backend. The Makefile exports the same values;
setting them here too covers a plain ``pytest`` run by hand.
"""

import os

_DETERMINISTIC_ENV = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
    "MPLBACKEND": "Agg",
    "PYDEVD_DISABLE_FILE_VALIDATION": "1",
}

for _name, _value in _DETERMINISTIC_ENV.items():
    os.environ[_name] = _value


def pytest_report_header(config):
    return "companion env: " + ", ".join(f"{k}={v}" for k, v in _DETERMINISTIC_ENV.items())
