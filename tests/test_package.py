"""The package's top level: what ``import dqlib`` exports, and that it stays light.

``import dqlib`` loads NumPy, SciPy and the compiled kernels only; the submodules with heavy dependencies
(jsonschema, SymPy, Matplotlib) load on first attribute access (``dqlib.__getattr__``).
"""

import subprocess
import sys
from pathlib import Path

import pytest

import dqlib

ROOT = Path(__file__).resolve().parent.parent
HEAVY = ("matplotlib", "sympy", "jsonschema", "cvxpy", "IPython")


def _loaded_after(code):
    probe = f"import sys; {code}; print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_import_dqlib_loads_no_heavy_dependency():
    assert _loaded_after("import dqlib") == set()


@pytest.mark.parametrize("name, heavy", [("ledger", "jsonschema"), ("symbolic", "sympy")])
def test_lazy_submodules_load_on_first_access(name, heavy):
    assert heavy in _loaded_after(f"import dqlib; dqlib.{name}")


def test_the_merged_modules_are_exported():
    import dqlib.interop
    import dqlib.ledger
    import dqlib.output

    assert dqlib.output is sys.modules["dqlib.output"] and dqlib.fmt is dqlib.output.fmt
    assert dqlib.output_dir is dqlib.output.output_dir
    assert dqlib.DQRoboticsArm is dqlib.interop.DQRoboticsArm
    assert dqlib.to_serial_manipulator is dqlib.interop.to_serial_manipulator
    assert dqlib.ledger.record_claims is sys.modules["dqlib.ledger"].record_claims
    assert {"ledger", "symbolic", "plotting", "robot_plot", "output", "interop"} <= set(dir(dqlib))
    with pytest.raises(AttributeError, match="no attribute 'no_such_name'"):
        dqlib.no_such_name
