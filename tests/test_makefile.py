"""`make test` is only as good as its steps: each must run the command the README says it runs.

A step whose recipe went missing makes `make` print "Nothing to be done" and count it as passed (this
happened once, when an edit swallowed three recipes), so the dry run of each step is checked here.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

STRICT = ["PYTHONWARNINGS=error::RuntimeWarning", "jupyter-book build", "-W -n --keep-going",
          "tools/check_outputs.py --fresh _build/jupyter_execute"]
STEPS = {
    "test-unit": ["pytest", "--doctest-modules dqlib"],
    "test-notebooks": ["--nbval", "--nbval-sanitize-with tests/nbval_sanitize.cfg", "book/"],
    "test-book": [*STRICT, "--execute force"],
    "test-outputs": ["tools/compare_outputs.py _build/outputs figures"],
    "test-other-blas": ["OPENBLAS_CORETYPE=Prescott", *STRICT, "tools/compare_outputs.py _build/outputs figures"],
    "test-pdf": ["--custom-builder singlehtml", "tools/build_pdf.py", "tests/test_pdf.py",
                 "tests/test_equation_numbers.py"],
    "test-browser": ["tests/browser/check_book.py"],
    "test-tree": ["git status --porcelain --untracked-files=no"],
    "book": STRICT,
    "figures": [*STRICT, "--execute force", "tools/compare_outputs.py --refresh _build/outputs figures"],
    "notebooks": ["tools/execute_notebooks.py"],
}


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
@pytest.mark.parametrize("step", sorted(STEPS))
def test_each_make_step_runs_its_command(step):
    # -n prints the recipe without running it; the environment stamp is assumed up to date (-o).
    out = subprocess.run(["make", "-n", "-o", ".venv/.companion-installed", step], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    for fragment in STEPS[step]:
        assert fragment in out, f"`make {step}` does not run {fragment!r}; its recipe is:\n{out}"


def test_make_test_runs_every_step():
    text = (ROOT / "Makefile").read_text()
    line = next(l for l in text.splitlines() if l.startswith("TEST_STEPS :="))
    assert line.split(":=")[1].split() == ["test-unit", "test-notebooks", "test-book", "test-outputs",
                                           "test-other-blas", "test-pdf", "test-browser", "test-tree"]


def test_sub_makes_never_rebuild_the_environment():
    # make does not pass -o down: every recursive call must take the stamp as up to date itself.
    text = (ROOT / "Makefile").read_text()
    calls = [l for l in text.splitlines() if "$(MAKE)" in l]
    assert calls and all("-o $(STAMP)" in l for l in calls), calls


def test_ci_runs_the_readmes_test_command():
    assert "make test" in (ROOT / "README.md").read_text()
    commands = [l.strip() for l in (ROOT / ".ci" / "run").read_text().splitlines()
                if l.strip() and not l.lstrip().startswith("#")]
    assert commands[-1] == "make test"
