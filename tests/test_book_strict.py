"""The strict book build fails on what must not reach a reader.

Each test builds a tiny book in a temporary folder with the same command and configuration as ``make test``
(``jupyter-book build`` with the Makefile's ``JB_STRICT`` flags, and ``_config.yml`` derived by
``tools/book_config.py --execute force``), then checks the exit status. A good tiny book must build; a notebook
that raises, a broken cross-reference, a missing citation, a missing image, a RuntimeWarning, a printed NaN and
output on stderr must each fail the build (the last two through ``tools/check_outputs.py --fresh``, which the
Makefile runs on what the build executed).
"""

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
import book_config  # noqa: E402

JUPYTER_BOOK = Path(sys.executable).with_name("jupyter-book")
BIB = textwrap.dedent(
    """\
    @article{tiny2020,
      author  = {Doe, Jane},
      title   = {A tiny reference},
      journal = {Journal of Tiny Books},
      year    = {2020}
    }
    """
)


def make_variable(name):
    match = re.search(rf"^{name}\s*:=\s*(.+)$", (ROOT / "Makefile").read_text(), flags=re.MULTILINE)
    assert match, f"Makefile must define {name}"
    return match.group(1).split()


def strict_flags():
    """The strict flags exactly as the Makefile passes them."""
    return make_variable("JB_STRICT")


def strict_env():
    """The environment the Makefile gives the build (JB_ENV: NAME=value words)."""
    return dict(word.split("=", 1) for word in make_variable("JB_ENV"))


def notebook(source):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# A notebook page"), nbformat.v4.new_code_cell(source)]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    return nbformat.writes(nb)


def build_tiny_book(tmp_path, intro_md, page_nb=None):
    """Write a two-page book and build it as `make test` does; return (exit code, output)."""
    config = book_config.derived_config(execute="force")
    config["title"] = "Tiny book"
    config["exclude_patterns"] = ["_build"]
    (tmp_path / "_config.yml").write_text(yaml.safe_dump(config, sort_keys=False), encoding="utf8")
    toc = {"format": "jb-book", "root": "intro"}
    if page_nb is not None:
        toc["chapters"] = [{"file": "page"}]
        (tmp_path / "page.ipynb").write_text(page_nb, encoding="utf8")
    (tmp_path / "_toc.yml").write_text(yaml.safe_dump(toc), encoding="utf8")
    (tmp_path / "references.bib").write_text(BIB, encoding="utf8")
    (tmp_path / "intro.md").write_text(intro_md, encoding="utf8")
    env = {**{k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}, **strict_env()}  # the Makefile's, not conftest's
    result = subprocess.run(
        [str(JUPYTER_BOOK), "build", str(tmp_path), *strict_flags()],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=env,
    )
    if result.returncode != 0:
        return result.returncode, result.stdout + result.stderr
    check = subprocess.run([sys.executable, str(ROOT / "tools" / "check_outputs.py"), "--fresh",
                            str(tmp_path / "_build" / "jupyter_execute")], capture_output=True, text=True)
    return check.returncode, result.stdout + result.stderr + check.stdout + check.stderr


GOOD_INTRO = textwrap.dedent(
    """\
    # Tiny book

    (sec-tiny)=
    ## A section

    Math $x^2$, a reference to {ref}`sec-tiny`, an equation

    $$ y = 2 x $$ (eq-tiny)

    referenced as {eq}`eq-tiny`, and a citation {cite:p}`tiny2020`.

    ```{bibliography}
    ```
    """
)


def test_good_tiny_book_builds(tmp_path):
    code, output = build_tiny_book(tmp_path, GOOD_INTRO, notebook("print(1 + 1)"))
    assert code == 0, output
    assert (tmp_path / "_build" / "html" / "page.html").exists()


def test_notebook_that_raises_fails_the_build(tmp_path):
    code, output = build_tiny_book(tmp_path, GOOD_INTRO, notebook("raise RuntimeError('tiny failure')"))
    assert code != 0
    assert "tiny failure" in output


def test_broken_cross_reference_fails_the_build(tmp_path):
    intro = GOOD_INTRO.replace("{ref}`sec-tiny`", "{ref}`sec-no-such-label`")
    code, output = build_tiny_book(tmp_path, intro)
    assert code != 0
    assert "sec-no-such-label" in output


def test_missing_citation_fails_the_build(tmp_path):
    intro = GOOD_INTRO.replace("{cite:p}`tiny2020`", "{cite:p}`nosuchkey2020`")
    code, output = build_tiny_book(tmp_path, intro)
    assert code != 0
    assert "nosuchkey2020" in output


@pytest.mark.parametrize("label", ["eq-missing"])
def test_missing_equation_label_fails_the_build(tmp_path, label):
    intro = GOOD_INTRO.replace("{eq}`eq-tiny`", "{eq}`%s`" % label)
    code, output = build_tiny_book(tmp_path, intro)
    assert code != 0
    assert label in output


def test_missing_image_fails_the_build(tmp_path):
    intro = GOOD_INTRO + "\n![a picture](no-such-picture.png)\n"
    code, output = build_tiny_book(tmp_path, intro)
    assert code != 0
    assert "no-such-picture.png" in output


@pytest.mark.parametrize("source, message", [
    ("import numpy as np\nnp.float64(1e308) * 10", "overflow"),                  # RuntimeWarning -> error
    ("import numpy as np\nnp.log(np.zeros(1))", "divide by zero"),
    ("import numpy as np\nprint(np.sqrt(-np.ones(1)))", "invalid value"),
    ("print(float('nan'))", "prints a NaN"),
    ("import sys\nprint('solver chatter', file=sys.stderr)", "writes to stderr"),
    ("import warnings\nwarnings.warn('careful', RuntimeWarning)", "careful"),
])
def test_warnings_nan_and_stderr_fail_the_build(tmp_path, source, message):
    code, output = build_tiny_book(tmp_path, GOOD_INTRO, notebook(source))
    assert code != 0
    assert message in output
