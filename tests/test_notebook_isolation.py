"""The nbval step runs every notebook alone, in reverse order, with warnings as errors (conftest.py's hooks).

``make test-notebooks`` is the isolation run of the book itself (no extra execution: nbval executes each
notebook once anyway, now in reverse order, each in a fresh kernel with its own empty ``DQLIB_OUTPUT_DIR``).
These tests check the hooks on tiny notebooks in a temporary folder, with nbval run exactly as the Makefile
runs it, and the companion's conftest.py loaded as a plugin:

* notebooks run in reverse file order, and what one writes to its output directory the next cannot see;
* a RuntimeWarning, a printed NaN and output on stderr each fail nbval, even when the stored output agrees;
* a stored ``[0. 0. 1.]`` passes against a fresh ``[-0.  0.  1.]`` (numbers compared to their printed precision).
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest

ROOT = Path(__file__).resolve().parent.parent


def write_notebook(path, cells):
    """``cells``: list of (source, stored stdout or None, stored stderr or None)."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    for count, (source, stdout, stderr) in enumerate(cells, start=1):
        cell = nbformat.v4.new_code_cell(source, execution_count=count)
        for name, text in (("stdout", stdout), ("stderr", stderr)):
            if text is not None:
                cell.outputs.append(nbformat.v4.new_output("stream", name=name, text=text))
        nb.cells.append(cell)
    nbformat.write(nb, str(path))


def run_nbval(folder, log):
    """Run nbval over ``folder`` as `make test-notebooks` does; return {notebook: passed?} and the output."""
    env = {k: v for k, v in os.environ.items() if k not in ("DQLIB_OUTPUT_DIR", "PYTHONWARNINGS")}
    env.update(PYTHONPATH=str(ROOT), ORDER_LOG=str(log))
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "conftest", "-p", "no:cacheprovider", "-rA", "-q", "--nbval",
         "--nbval-current-env", "--nbval-sanitize-with", str(ROOT / "tests" / "nbval_sanitize.cfg"),
         "--rootdir", str(folder), str(folder)],
        capture_output=True, text=True, timeout=600, cwd=folder, env=env)
    outcome = {}
    for status, name in re.findall(r"^(PASSED|FAILED|ERROR) (\S+?\.ipynb)::", result.stdout, flags=re.MULTILINE):
        outcome[name] = outcome.get(name, True) and status == "PASSED"
    return outcome, result.stdout + result.stderr


LOG = "import os\n_ = open(os.environ['ORDER_LOG'], 'a').write({name!r} + '\\n')"


@pytest.fixture(scope="module")
def nbval_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("tiny-notebooks")
    log = folder / "order.log"
    cells = {
        # 01 reads what 02 wrote: it runs after 02 (reverse order) and must find its own directory empty.
        "01_reader": [(LOG.format(name="01"), None, None),
                      ("from dqlib.output import output_dir\nassert not list(output_dir().iterdir())", None, None)],
        "02_writer": [(LOG.format(name="02"), None, None),
                      ("from dqlib.output import output_dir\n_ = (output_dir() / 'left.txt').write_text('x')", None, None)],
        "03_warning": [("import numpy as np\nnp.float64(1e308) * 10\nprint('ok')", "ok\n", None)],
        "04_nan": [("print(float('nan'))", "nan\n", None)],
        "05_stderr": [("import sys\nprint('chatter', file=sys.stderr)", None, "chatter\n")],
        "06_negative_zero": [("import numpy as np\nprint(np.array([-1e-17, 0.0, 1.0]))", "[0. 0. 1.]\n", None)],
    }
    for name, nb_cells in cells.items():
        write_notebook(folder / f"{name}.ipynb", nb_cells)
    outcome, output = run_nbval(folder, log)
    return outcome, output, log.read_text().split() if log.exists() else []


def test_notebooks_run_in_reverse_order_each_alone(nbval_run):
    outcome, output, order = nbval_run
    assert order == ["02", "01"], output
    assert outcome["01_reader.ipynb"] and outcome["02_writer.ipynb"], output


@pytest.mark.parametrize("name", ["03_warning", "04_nan", "05_stderr"])
def test_warnings_nan_and_stderr_fail_nbval(nbval_run, name):
    outcome, output, _ = nbval_run
    assert outcome[f"{name}.ipynb"] is False, output


def test_a_widened_negative_zero_column_passes(nbval_run):
    outcome, output, _ = nbval_run
    assert outcome["06_negative_zero.ipynb"], output
